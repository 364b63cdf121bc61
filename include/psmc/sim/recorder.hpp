#pragma once
// What a run leaves behind, sample by sample: the loop hands every sample to its recorders
// (docs/simulator.md, "Recorders"). Three are built in: the log in memory (LogRecorder), the log
// streamed to a function as each row is computed (LogStreamRecorder, e.g. a CSV file of a long
// run), and the per-sample trace the metrics and plots need (TraceRecorder). A caller adds its
// own through SimOptions::recorders.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "psmc/fwd.hpp"
#include "psmc/control/controller.hpp"
#include "psmc/model/model.hpp"

namespace psmc {

/// The run a recorder is about to see: k joints sampled at period T, samples n = 0..N.
struct RunLayout {
  int k = 0;
  double T = 0.0;       ///< sample period [s]
  long last_sample = 0; ///< N = round(duration / T); fewer are recorded when the run is interrupted
};

/// One sample as the loop hands it to its recorders: references into the loop's buffers, valid
/// during Recorder::record only.
struct SampleRecord {
  long n;                     ///< sample index
  double t;                   ///< t_n = n T [s]
  const Eigen::VectorXd& x;   ///< [4k] plant state [q; θ; q̇; θ̇] at t_n
  const Reference& reference; ///< q_d, q̇_d of sample n
  const Command& command;     ///< τ_m(n) as commanded, and the controller's other outputs
  const Eigen::VectorXd& tau_m_applied;  ///< [k] τ_m(n) as the actuator applies it at x (apply_motor_limits)
  std::uint32_t faults;       ///< controller fault bits latched after the update of sample n
  bool diverged;              ///< the plant state has diverged at this sample or before (RunHealth)
};

/// Receives every sample of a run, in order, from the loop (Simulator::run).
class Recorder {
 public:
  virtual ~Recorder() = default;
  /// Before sample 0; may allocate.
  virtual void begin(const RunLayout& run) { (void)run; }
  /// Sample n. Called from the loop: an exception it throws ends the run (and propagates).
  virtual void record(const SampleRecord& sample) = 0;
};

/// Every controller sample of a run (n = 0..N, t_n = n T): the signals the metrics need.
struct SampleTrace {
  double T = 1e-3;             ///< sample period [s]
  Eigen::MatrixXd q_d;         ///< [(N+1)×k] reference q_d(t_n) [rad]
  Eigen::MatrixXd q;           ///< [(N+1)×k] link position q(t_n) of the plant [rad]
  Eigen::MatrixXd dq;          ///< [(N+1)×k] link velocity q̇(t_n) of the plant [rad/s]
  Eigen::MatrixXd tau_m;       ///< [(N+1)×k] applied motor torque τ_m(n) at t_n (the actuator limits) [N m]
  Eigen::MatrixXd tau_m_cmd;   ///< [(N+1)×k] commanded motor torque τ_m(n), held on [t_n, t_{n+1}) [N m]
  std::vector<int> nr_iterations;  ///< [N+1] Newton–Raphson steps of each sample
  long samples() const { return static_cast<long>(q.rows()); }
  int k() const { return static_cast<int>(q.cols()); }
  void resize(long n_samples, int k);
};

/// Signals per joint in a log row: qd q dq theta dtheta qbar p tau_r tau_t tau_m tau_m_cmd.
inline constexpr int kLogSignals = 11;

/// Logged rows, row-major [rows × (1 + 11k)]: t, then per joint i
/// qd q dq theta dtheta qbar p tau_r tau_t tau_m tau_m_cmd (log_columns()); tau_m is the applied,
/// tau_m_cmd the commanded motor torque.
struct SimLog {
  int k = 0;
  long rows = 0;
  std::vector<double> values;  ///< [rows·cols]
  int cols() const { return 1 + kLogSignals * k; }
  double at(long row, int col) const { return values[static_cast<std::size_t>(row * cols() + col)]; }
  /// Column index of signal s (0 = qd … 9 = tau_m, 10 = tau_m_cmd) of joint j (0-based).
  static int column(int j, int s) { return 1 + kLogSignals * j + s; }
};

/// Column names: "t", then qd{i} q{i} dq{i} theta{i} dtheta{i} qbar{i} p{i} tau_r{i} tau_t{i} tau_m{i}
/// tau_m_cmd{i}, i = 1..k.
std::vector<std::string> log_columns(int k);

/// The log row of a sample into row [1 + 11k], in log_columns order; τ_t of the plant state
/// (eq. 5) through tau_t [k] (scratch). Outputs the controller does not have (q̄, p, τ_r of
/// Tomei's) are 0. No allocation.
void log_row(const Model& model, const SampleRecord& sample, VecMut tau_t, double* row);

/// Log rows every `every` samples (sample 0 always) into log(), allocated at begin().
class LogRecorder final : public Recorder {
 public:
  LogRecorder(const Model& model, int every);
  void begin(const RunLayout& run) override;
  void record(const SampleRecord& sample) override;
  SimLog& log() { return log_; }

 private:
  const Model* model_;
  int every_;
  SimLog log_;
  Eigen::VectorXd tau_t_;  ///< [k] scratch
};

/// Log rows every `every` samples (sample 0 always) handed to `sink(row, cols)` as soon as each
/// is computed: memory independent of the run length.
class LogStreamRecorder final : public Recorder {
 public:
  using Sink = std::function<void(const double* row, int cols)>;
  LogStreamRecorder(const Model& model, int every, Sink sink);
  void record(const SampleRecord& sample) override;

 private:
  const Model* model_;
  int every_;
  Sink sink_;
  Eigen::VectorXd tau_t_;    ///< [k] scratch
  std::vector<double> row_;  ///< [1 + 11k]
};

/// Every sample's q_d, q, q̇, τ_m and Newton–Raphson steps into trace() ([N+1] rows, allocated at
/// begin(); ~130 bytes per sample for k = 4).
class TraceRecorder final : public Recorder {
 public:
  void begin(const RunLayout& run) override;
  void record(const SampleRecord& sample) override;
  SampleTrace& trace() { return trace_; }

 private:
  SampleTrace trace_;
};

}  // namespace psmc
