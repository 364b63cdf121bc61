#pragma once
// A batch of experiments (docs/paper.md, docs/interaction.md): shipped scenarios with overrides,
// read and checked before the first run, then run in order, each run's log written as it ends
// and every run's metrics in one metrics.json. `psmc paper` runs two batches, the paper's nine
// runs (experiments/paper.hpp) and the 21 interaction runs (experiments/interaction_report.hpp).
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "psmc/experiments/scenario.hpp"

namespace psmc {

/// One run of a batch: a shipped scenario file with overrides.
struct ExperimentRun {
  std::string name;        ///< run name, e.g. "step_psmc_lambda0.5" (DIR/NAME.csv, key in metrics.json)
  std::string experiment;  ///< the experiment it belongs to: "step", "sine", "wall", "push", "clamp"
  std::string scenario;    ///< file name in the scenarios directory, e.g. "step.yaml"
  std::string label;       ///< controller label for reports, e.g. "PD", "PSMC λ=0.1", "Tomei"
  std::vector<std::string> overrides;  ///< handed to io::load_scenario; "name=NAME" first
  /// The run exists to show an unstable loop (the clamp on the torque loop of eq. 31): the guard's
  /// verdict is not enforced for it, and reports say so.
  bool unstable_on_purpose = false;
};

/// A run of a batch with its scenario as loaded and, once run, its result.
struct ExperimentOutcome {
  ExperimentRun run;
  Scenario scenario;
  ScenarioResult result;
};

/// How a batch is guarded and stopped.
struct BatchOptions {
  /// false: every run's loop is checked before the first run (require_stable_loop), and an
  /// unstable one stops the batch with UnstableLoopError (except a run marked
  /// unstable_on_purpose); true: the check is skipped.
  bool allow_unstable = false;
  /// Handed to every run (SimOptions::stop); a run stopped by it throws InterruptedError, its
  /// files unwritten.
  const std::atomic<bool>* stop = nullptr;
  /// Prefix of the progress lines on stderr, e.g. "interaction " → "[interaction 3/12] wall_psmc …".
  std::string progress;
};

/// Reads every run's scenario (scenarios_dir()/run.scenario with run.overrides) and checks its
/// loop (BatchOptions::allow_unstable): throws before anything has run or been written.
std::vector<ExperimentOutcome> load_batch(const std::vector<ExperimentRun>& runs, const BatchOptions& opt = {});

/// Runs the loaded batch in order. After each run: DIR/NAME.csv (the log), then after_run(outcome)
/// for further files; progress on stderr. At the end DIR/metrics.json with every run. Every file
/// is written atomically; DIR must exist. Throws InterruptedError naming the run and the time when
/// opt.stop ends a run early.
void run_batch(std::vector<ExperimentOutcome>& batch, const std::string& dir, const BatchOptions& opt = {},
               const std::function<void(const ExperimentOutcome&)>& after_run = {});

}  // namespace psmc
