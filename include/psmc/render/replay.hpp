#pragma once
// The data of a rendered video (docs/render.md): a run's log as written by `psmc run` or
// `psmc paper` (NAME.csv: t, q_d and q per joint; NAME_force.csv for interaction runs), its
// health from metrics.json, and the frame clock that samples it. No GL here.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace psmc::render {

/// One run's log, row by row (rows may be every k-th sample: `log_every`).
struct RunLog {
  std::string name;        ///< run name (NAME.csv)
  int k = 0;               ///< joints
  std::vector<double> t;   ///< [n] sample times [s], increasing
  Eigen::MatrixXd q;       ///< [k × n] link positions [rad]
  Eigen::MatrixXd q_d;     ///< [k × n] reference [rad] (the ghost arm)
  std::vector<double> force_t;  ///< [m] times of the force log [s] (empty: no interaction log)
  Eigen::MatrixXd force;   ///< [items × m] contact or push force magnitude |F| [N] (NAME_force.csv)
  std::string controller;  ///< metrics.json "controller" ("" when absent)
  std::string status;      ///< metrics.json "status": ok, faulted, diverged ("" when absent)
  std::optional<double> fault_time_s, divergence_time_s;  ///< metrics.json, when set
};

/// Reads DIR/NAME.csv, DIR/NAME_force.csv (when there) and the run's entry of DIR/metrics.json
/// (when there). Throws InputError naming the file, the column or the row on a bad log.
RunLog read_run_log(const std::string& dir, const std::string& name);

/// The run names listed in DIR/metrics.json's "runs" (in file order). Throws InputError when
/// DIR or its metrics.json is missing.
std::vector<std::string> run_names(const std::string& dir);

/// The state one frame shows: q, q_d [k] and each item's |F| [N], linearly interpolated
/// between the log rows around t (clamped to the log's ends).
struct FrameState {
  double t = 0.0;
  Eigen::VectorXd q, q_d;
  Eigen::VectorXd force;
};

/// Frame i of a video at `fps` frames per second of video, `speed` seconds of run per second
/// of video, starting at the log's first time: t_i = t_0 + i speed / fps.
double frame_time(const RunLog& log, long i, double fps, double speed);
/// Frames of the whole run: round((t_end − t_0) / speed · fps), at least 1, so that the video
/// lasts (t_end − t_0) / speed seconds (frame i shows [t_i, t_i + speed / fps)).
long frame_count(const RunLog& log, double fps, double speed);
/// The log interpolated at t into `s` (sized by the call).
void sample_log(const RunLog& log, double t, FrameState& s);

}  // namespace psmc::render
