// A batch of experiments: read and checked first, then run in order with their files.
#include "psmc/experiments/batch.hpp"

#include <cstdio>

#include "psmc/errors.hpp"
#include "psmc/experiments/loop_guard.hpp"
#include "psmc/experiments/report.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "psmc/io/text_format.hpp"

namespace psmc {

std::vector<ExperimentOutcome> load_batch(const std::vector<ExperimentRun>& runs, const BatchOptions& opt) {
  std::vector<ExperimentOutcome> out;
  out.reserve(runs.size());
  // every scenario read and its loop checked before the first run
  for (const ExperimentRun& r : runs) {
    out.push_back({r, io::load_scenario(io::scenarios_dir() + "/" + r.scenario, r.overrides), {}});
    out.back().scenario.sim.stop = opt.stop;
    if (!opt.allow_unstable && !r.unstable_on_purpose) require_stable_loop(out.back().scenario);
  }
  return out;
}

void run_batch(std::vector<ExperimentOutcome>& batch, const std::string& dir, const BatchOptions& opt,
               const std::function<void(const ExperimentOutcome&)>& after_run) {
  const std::size_t n = batch.size();
  for (std::size_t i = 0; i < n; ++i) {
    ExperimentOutcome& o = batch[i];
    std::fprintf(stderr, "[%s%zu/%zu] %-22s ", opt.progress.c_str(), i + 1, n, o.run.name.c_str());
    o.scenario.sim.stop = opt.stop;
    o.result = run_scenario(o.scenario);
    const RunHealth& h = o.result.sim.health();
    if (h.interrupted || (opt.stop && opt.stop->load())) {
      std::fprintf(stderr, "interrupted\n");
      throw InterruptedError("run " + o.run.name + " interrupted at t = " +
                             io::fmt("%.4g", static_cast<double>(h.samples_run - 1) * o.scenario.controller.T) +
                             " s; its files were not written");
    }
    io::write_csv(dir + "/" + o.run.name + ".csv", o.result.sim.log);
    if (after_run) after_run(o);
    std::fprintf(stderr, "%s, %.1f ms%s\n", o.result.sim.controller.c_str(), o.result.sim.wall_time_s * 1e3,
                 h.status == RunStatus::ok ? "" : (std::string(", ") + to_string(h.status)).c_str());
  }
  std::vector<const ScenarioResult*> results;
  for (const ExperimentOutcome& o : batch) results.push_back(&o.result);
  io::write_metrics_json(dir + "/metrics.json", results);
}

}  // namespace psmc
