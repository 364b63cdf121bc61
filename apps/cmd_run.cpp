// psmc run SCENARIO.yaml [--out DIR] [--force] [--set key=value ...]: one closed-loop run, its
// CSV log and metrics.json (each written to a temporary name and renamed when complete), and a
// short summary on stdout.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "psmc/io/scenario_file.hpp"
#include "psmc/io/sim_output.hpp"

namespace psmc::cli {

namespace {
std::string fmt(const std::optional<double>& v, const char* f) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, f, *v);
  return buf;
}
}  // namespace

void add_run_command(CLI::App& app) {
  struct Opts {
    std::string scenario, out;
    std::vector<std::string> sets;
    bool force = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("run", "simulate a scenario (YAML): writes DIR/NAME.csv and DIR/metrics.json");
  sub->add_option("scenario", o->scenario, "scenario file (see docs/scenarios.md)")->required();
  sub->add_option("--out", o->out, "output directory (default: out/NAME)");
  sub->add_flag("--force", o->force, "overwrite the results of an earlier run in the output directory");
  sub->add_option("--set", o->sets, "override a scenario key before validation: dotted.key=YAML value (repeatable)");
  sub->callback([o]() {
    const Scenario sc = io::load_scenario(o->scenario, o->sets);
    const std::string dir = o->out.empty() ? "out/" + sc.name : o->out;
    // refuse a bad --out before spending time on the simulation
    io::prepare_output_directory(dir, {sc.name + ".csv"}, o->force);
    // metrics on the fly, no per-sample trace, the log streamed to the CSV's temporary as it is
    // produced (renamed when the run is complete): memory does not grow with the run length
    io::CsvLogStream csv(dir + "/" + sc.name + ".csv", sc.model.k);
    Scenario run_sc = sc;
    run_sc.sim.keep_trace = false;
    run_sc.sim.log_sink = [&csv](const double* row, int cols) { csv.row(row, cols); };
    const ScenarioResult res = run_scenario(run_sc);
    csv.commit();
    io::write_metrics_json(dir + "/metrics.json", {&res});
    // plant and integrator: the MuJoCo plant steps with MuJoCo's RK4 at T / substeps
    const std::string integ = sc.sim.integrator.method == Integrator::rk4
                                  ? "rk4 x" + std::to_string(sc.sim.integrator.substeps) +
                                        (sc.sim.integrator.substeps_auto ? " (auto)" : "")
                                  : std::string("dopri5");
    const std::string plant = (sc.sim.plant == PlantKind::mujoco ? "MuJoCo plant, " : "own plant, ") + integ;
    std::printf("%s: %s, %d joints, %.3g s at T = %g ms (%ld samples), %s, wall %.1f ms\n", sc.name.c_str(),
                res.sim.controller.c_str(), sc.model.k, sc.sim.duration, sc.controller.T * 1e3,
                std::lround(sc.sim.duration / sc.controller.T) + 1, plant.c_str(), res.sim.wall_time_s * 1e3);
    std::printf("%-6s %14s %13s %13s %12s\n", "joint", "rms_error_rad", "overshoot_%", "settling_s", "peak_tau_m");
    for (std::size_t j = 0; j < res.metrics.joints.size(); ++j) {
      const JointMetrics& m = res.metrics.joints[j];
      std::printf("%-6zu %14.6g %13s %13s %12.4g\n", j + 1, m.rms_error_rad, fmt(m.overshoot_pct, "%.3g").c_str(),
                  fmt(m.settling_time_s, "%.4g").c_str(), m.peak_tau_m);
    }
    // interaction safety metrics (docs/interaction.md)
    if (res.interaction) {
      const InteractionMetrics& im = *res.interaction;
      for (const InteractionItemMetrics& it : im.items)
        std::printf("%s (%s): peak force %.4g N, impulse %.4g N s\n", it.name.c_str(), to_string(it.kind).c_str(),
                    it.peak_force_N, it.impulse_Ns);
      std::printf("after release at %s s: overshoot %s rad, largest error %s rad, settling %s s, peak tau_m %s N m, "
                  "stored energy %s J\n",
                  fmt(im.release_time_s, "%.4g").c_str(), fmt(im.overshoot_after_release_rad, "%.3g").c_str(),
                  fmt(im.peak_error_after_release_rad, "%.3g").c_str(),
                  fmt(im.settling_time_after_release_s, "%.4g").c_str(),
                  fmt(im.peak_tau_m_after_release, "%.4g").c_str(),
                  fmt(im.transmission_energy_at_release_J, "%.3g").c_str());
    }
    if (res.sim.faults != 0) {
      std::printf("controller faults latched: 0x%x (", res.sim.faults);
      const std::vector<std::string> names = fault_names(res.sim.faults);
      for (std::size_t i = 0; i < names.size(); ++i) std::printf("%s%s", i ? ", " : "", names[i].c_str());
      std::printf("); the controller held its safe state from the first fault on (docs/errors.md)\n");
    }
    std::printf("wrote %s/%s.csv and %s/metrics.json\n", dir.c_str(), sc.name.c_str(), dir.c_str());
  });
}

}  // namespace psmc::cli
