#pragma once
// Studies (docs/studies.md): a scenario run over a grid of key values and, optionally, a Monte
// Carlo set of plant perturbations per grid point (`plant_model:`, docs/scenarios.md), the runs
// spread over threads (oneTBB), one row per run in DIR/results.csv, resumable. The study file's
// reader is here too (load_study); errors name the file, the key and what was expected.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "psmc/experiments/scenario.hpp"

namespace psmc {

/// One grid axis: a dotted scenario key (any key `--set` takes) and its values, each kept as
/// one-line YAML text (the `--set KEY=VALUE` value of the runs on it).
struct StudyAxis {
  std::string key;
  std::vector<std::string> values;
};

/// How a perturbation factor f is drawn (docs/studies.md): uniform f ∈ [1 − r, 1 + r], or normal
/// f = 1 + r z with z ~ N(0, 1) (r the standard deviation).
enum class Distribution { uniform, normal };

/// A plant parameter perturbed per joint (per link): the plant's value is the nominal times f_j.
struct StudyPerturbation {
  std::string key;        ///< a plant_model key: K_t, D_t, B, D_m, Gamma, link_mass, link_com, link_inertia, ...
  double relative = 0.0;  ///< r ≥ 0 (a fraction: 0.2 = ±20 %)
  Distribution distribution = Distribution::uniform;
};

/// A parsed, validated study file (docs/studies.md).
struct Study {
  std::string name;      ///< the study's name
  std::string file;      ///< the study file
  std::string scenario;  ///< the scenario file, resolved against the study file's directory
  std::vector<std::string> sets;  ///< `set:` overrides applied to every run before the grid's (key=value)
  std::vector<StudyAxis> grid;    ///< the axes, in file order (the first varies slowest)
  bool monte_carlo = false;       ///< a monte_carlo section was given
  int draws = 1;                  ///< runs per grid point (1 without monte_carlo)
  std::uint64_t seed = 0;         ///< the study seed of the per-run seeds (run_seed)
  std::vector<StudyPerturbation> perturbations;  ///< in file order

  long points() const;  ///< grid points: the product of the axes' sizes (1 without a grid)
  long runs() const { return points() * draws; }
};

/// The study file's keys and the plant_model keys a Monte Carlo section may perturb.
const std::vector<std::string>& study_keys();
const std::vector<std::string>& perturbable_keys();

/// Reads a study file (YAML). `extra_sets` (the CLI's --set) are appended to its `set:` list.
/// Throws InputError naming the file, the key and what was expected.
Study load_study(const std::string& path, const std::vector<std::string>& extra_sets = {});
/// The same from text; `name` is the file in messages, `base_dir` resolves `scenario:`.
Study parse_study(const std::string& yaml_text, const std::string& name, const std::string& base_dir);

/// SplitMix64's output function (Steele, Lea and Flood 2014): a bijection of 64-bit words.
std::uint64_t splitmix64(std::uint64_t x);
/// The seed of run `run`: splitmix64(seed ^ run). It depends on nothing but the two.
std::uint64_t run_seed(std::uint64_t seed, long run);

/// What one run of a study is: its place in the grid and its perturbation.
struct StudyRun {
  long run = 0;   ///< 0-based run index: point · draws + draw
  long point = 0; ///< grid point (row-major over the axes, the first axis slowest)
  int draw = 0;   ///< Monte Carlo draw within the point
  std::vector<std::string> axis_values;  ///< [axes] YAML text of each axis' value
  /// [perturbations × k] factors f (row i: perturbation i, column j: joint/link j + 1); empty
  /// without monte_carlo.
  Eigen::MatrixXd factors;
  /// The scenario overrides of the run, in order: the study's sets, the axes, then one
  /// plant_model.KEY={scale: [f_1, ..., f_k]} per perturbation (17 significant digits, exact).
  std::vector<std::string> overrides;
};

/// Run `run` of the study for a robot of k joints (deterministic: a function of the study and the
/// index only, so of neither the thread count nor the order).
StudyRun study_run(const Study& study, long run, int k);

/// Progress of run_study, reported after every finished run.
struct StudyProgress {
  long done = 0;       ///< runs finished (reused included)
  long total = 0;      ///< runs of the study
  long reused = 0;     ///< runs kept from an earlier sweep into the same directory
  long not_ok = 0;     ///< finished runs whose status is not ok
  double elapsed_s = 0.0;
};

struct StudyOptions {
  int threads = 0;     ///< worker threads; 0: every core (oneTBB's default)
  bool force = false;  ///< a directory holding another study's results is cleared instead of refused
  const std::atomic<bool>* stop = nullptr;  ///< set (SIGINT): no new run starts, running ones stop
  std::function<void(const StudyProgress&)> progress;  ///< called under a lock after every run
};

struct StudySummary {
  long runs = 0, reused = 0;
  long ok = 0, faulted = 0, diverged = 0, refused = 0, invalid = 0;
  bool interrupted = false;  ///< stopped by StudyOptions::stop (finished runs are recorded; no results.csv)
  double wall_time_s = 0.0;  ///< the whole sweep [s]
  double sim_time_s = 0.0;   ///< sum of the runs' simulation loops [s] (this sweep's runs)
  double task_time_s = 0.0;  ///< sum of the runs' whole tasks: read, guard, simulation, row [s]
};

class ScaledModelCheck;

/// A study prepared for its runs (plan_study), once per sweep and per process: every grid point's
/// scenario read and validated (the robot files parsed, the nominal and plant robots checked), its
/// nominal loop guarded (docs/stability.md), and for a Monte Carlo study the sampled model checks
/// of its plant kept (ScaledModelCheck, shared by the points with the same plant). A run is then
/// study_row(plan, run): the point's scenario copied, the run's perturbation applied to its plant
/// by the `plant_model:` reader itself, nothing read from disk.
struct StudyPlan {
  struct Point {
    Scenario scenario;   ///< the point's scenario (the study's sets and the axes applied)
    bool stable = true;  ///< the loop guard's verdict on the nominal loop
    std::shared_ptr<const ScaledModelCheck> plant_check;  ///< Monte Carlo only: the point's plant's samples
    /// Monte Carlo with automatic RK4 sub-steps only: each perturbed plant's sub-steps, decided
    /// against the point's plant's poses (ScaledSubsteps, sim/plant.hpp)
    std::shared_ptr<const ScaledSubsteps> plant_substeps;
  };
  Study study;
  int k = 0;                  ///< joints of every point's robot
  std::string header;         ///< results.csv's first line (no line break)
  std::string resolved;       ///< the resolved study as JSON (study.json's "study")
  std::string scenario_text;  ///< the scenario file's text (each run's document)
  std::vector<Point> points;
  std::vector<std::string> interactions;  ///< the interaction items' names (two columns each)
};

/// Reads and checks every grid point (on `threads` threads, 0: every core). InputError names the
/// study file and the point, as run_study does.
StudyPlan plan_study(const Study& study, int threads = 0);

/// The scenario of run `run` (what `psmc run SCENARIO --set ...` with the run's overrides reads,
/// field for field): the point's scenario, for a Monte Carlo study with the perturbed plant and
/// its rest state. Throws InputError for a perturbed plant that is not a valid model.
Scenario study_scenario(const StudyPlan& plan, long run);
Scenario study_scenario(const StudyPlan& plan, const StudyRun& r);

/// One run's row of results.csv (no line break) and what the sweep counts of it.
struct StudyRow {
  std::string row;
  std::string status;        ///< ok, faulted, diverged, refused or invalid
  std::string message;       ///< why a run is invalid
  double sim_time_s = 0.0;   ///< the simulation loop [s]
  double task_time_s = 0.0;  ///< the whole run: perturbation, checks, simulation, row [s]
  bool interrupted = false;  ///< stopped by `stop`: no row, run it again
};

/// Run `run` of the plan: a function of the plan and the index only (the row is the same on any
/// thread, process or machine).
StudyRow study_row(const StudyPlan& plan, long run, const std::atomic<bool>* stop = nullptr);
/// study_row of each of `runs`, in order, computed together: the runs that go in SIMD lanes share
/// batches (run_scenarios), each row the same as study_row's. task_time_s and sim_time_s are the
/// batch's shares. psmc sweep calls it on kLaneWidth runs at a time.
std::vector<StudyRow> study_rows(const StudyPlan& plan, const std::vector<long>& runs,
                                 const std::atomic<bool>* stop = nullptr);

/// The study's output directory (run_study's rules): created, resumed (same study: the rows
/// recorded in DIR/runs are returned, "" for the runs to do) or refused (InputError) / cleared
/// with `force`.
std::vector<std::string> open_study_directory(const StudyPlan& plan, const std::string& dir, bool force);
/// Records one finished run in DIR/runs (atomically), for a resume.
void record_study_row(const std::string& dir, long run, const std::string& row);
/// With every row present: DIR/results.csv and DIR/study.json (the counts from the rows, the
/// timings of `timing` and `threads`). Returns the summary with the counts.
StudySummary write_study_results(const StudyPlan& plan, const std::string& dir, const std::vector<std::string>& rows,
                                 StudySummary timing, int threads);

/// Runs the study into DIR (created if missing): DIR/runs/NNNNN.csv per finished run (atomic),
/// then DIR/results.csv (header + every run's row in run order) and DIR/study.json (the resolved
/// study, the counts and the timings). Runs already recorded in DIR by the same study are kept; a
/// DIR with another study's (or other) files is refused (InputError) unless opt.force. Every grid
/// point's scenario is read and checked before the first run (InputError names the point).
StudySummary run_study(const Study& study, const std::string& dir, const StudyOptions& opt = {});
/// The same with the study already planned (a plan is reused by as many sweeps as wanted).
StudySummary run_study(const StudyPlan& plan, const std::string& dir, const StudyOptions& opt = {});

}  // namespace psmc
