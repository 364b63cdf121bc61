// psmc run SCENARIO.yaml [--urdf F --actuators F] [--out DIR] [--force] [--set key=value ...]
// [--allow-unstable] [--allow-faults]: one closed-loop run (of the scenario's robot, or of the one
// from the files), its CSV log and metrics.json (each written to a
// temporary name and renamed when complete), and a short summary on stdout. Before the run the
// loop guard (check_loop_guard) refuses an unstable loop (exit 3); a run that faulted or diverged
// exits 4; SIGINT/SIGTERM stop the run at a sample boundary, remove its temporaries and exit
// 128 + the signal (docs/errors.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "psmc/experiments/interaction_report.hpp"
#include "psmc/io/files.hpp"
#include "psmc/io/json.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/loop_guard.hpp"

namespace psmc::cli {

namespace {
std::string fmt(const std::optional<double>& v, const char* f) {
  if (!v || !std::isfinite(*v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, f, *v);
  return buf;
}

// "faulted at t = 0.215 s (sample 215)", "diverged at …: q3 = …", "ok"
std::string status_text(const RunHealth& h) {
  char buf[96];
  std::string s = to_string(h.status);
  if (h.status == RunStatus::diverged) {
    std::snprintf(buf, sizeof buf, " at t = %.6g s (sample %ld): ", *h.divergence_time_s, *h.divergence_sample);
    s.append(buf).append(h.divergence);
  }
  if (h.fault_sample) {
    std::snprintf(buf, sizeof buf, "%s first controller fault at t = %.6g s (sample %ld)",
                  h.status == RunStatus::diverged ? ";" : "", *h.fault_time_s, *h.fault_sample);
    s.append(h.status == RunStatus::faulted ? ":" : "").append(buf);
  }
  return s;
}

// One line about the guard: the worst spectral radius over the operating points and the time.
std::string guard_text(const LoopGuardReport& g) {
  char buf[160];
  int done = 0;
  for (const LoopGuardPoint& p : g.points) done += p.skipped.empty();
  const bool sampled = g.worst < 0 || g.points[static_cast<std::size_t>(g.worst)].sampled;
  const double worst = g.worst < 0 ? 0.0 : g.points[static_cast<std::size_t>(g.worst)].spectral_radius;
  std::snprintf(buf, sizeof buf, "loop guard: %s, %s %.6g over %d operating point%s (%.1f ms CPU)",
                g.stable ? "stable" : "UNSTABLE", sampled ? "spectral radius" : "max Re s", worst, done,
                done == 1 ? "" : "s", g.cpu_time_s * 1e3);
  return buf;
}
}  // namespace

void add_run_command(CLI::App& app) {
  struct Opts {
    std::string scenario, out;
    RobotOptions robot;
    std::vector<std::string> sets;
    bool force = false, allow_unstable = false, allow_faults = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("run", "simulate a scenario (YAML): writes DIR/NAME.csv and DIR/metrics.json");
  sub->add_option("scenario", o->scenario, "scenario file (see docs/scenarios.md)")->required();
  o->robot.add_to(*sub, "replaces the scenario's robot (its actuator overrides, gains and per-joint values still apply)");
  sub->add_option("--out", o->out, "output directory (default: out/NAME)");
  sub->add_flag("--force", o->force, "overwrite the results of an earlier run in the output directory");
  sub->add_option("--set", o->sets, "override a scenario key before validation: dotted.key=YAML value (repeatable)");
  sub->add_flag("--allow-unstable", o->allow_unstable,
                "run even if the linearised loop is unstable at an operating point (otherwise refused, exit 3)");
  sub->add_flag("--allow-faults", o->allow_faults,
                "exit 0 even if the run faulted or diverged (otherwise exit 4; the results are written either way)");
  sub->callback([o]() {
    io::ScenarioReadOptions read;
    read.urdf = o->robot.urdf;
    read.actuators = o->robot.actuators;
    const Scenario sc = io::load_scenario(o->scenario, o->sets, read);
    const std::string dir = o->out.empty() ? "out/" + sc.name : o->out;
    // the loop guard: an unstable loop is refused before anything is written (docs/stability.md)
    const LoopGuardReport guard = check_loop_guard(sc);
    if (!guard.stable) {
      if (!o->allow_unstable) throw UnstableLoopError(guard.message());
      std::fprintf(stderr, "psmc: warning (--allow-unstable): %s\n", guard.message().c_str());
    }
    // refuse a bad --out before spending time on the simulation
    const bool interaction = !sc.interaction.empty();
    std::vector<std::string> files = {sc.name + ".csv"};
    if (interaction) files.push_back(sc.name + "_force.csv");
    files.push_back(sc.name + "_scenario.yaml");
    io::prepare_output_directory(dir, files, o->force);
    // SIGINT / SIGTERM stop the loop at a sample boundary
    const StopOnSignal stop;
    // metrics on the fly, no per-sample trace, the log streamed to the CSV's temporary as it is
    // produced (renamed when the run is complete): memory does not grow with the run length
    io::CsvLogStream csv(dir + "/" + sc.name + ".csv", sc.model.k);
    Scenario run_sc = sc;
    run_sc.sim.keep_trace = false;
    run_sc.sim.keep_log = false;
    // the log's τ_t is the plant's transmission torque (plant_model:, docs/scenarios.md)
    LogStreamRecorder csv_rows(run_sc.plant(), run_sc.sim.log_every, [&csv](const double* row, int cols) { csv.row(row, cols); });
    run_sc.sim.recorders = {&csv_rows};
    run_sc.sim.stop = stop.flag();
    const ScenarioResult res = run_scenario(run_sc);
    const RunHealth& health = res.sim.health();
    if (health.interrupted || stop.stopped()) {
      // the log's temporary is removed by the stream; nothing else was written
      char buf[128];
      std::snprintf(buf, sizeof buf, "%s stopped at t = %.6g s of %.6g s; no result files were written", sc.name.c_str(),
                    static_cast<double>(health.samples_run - 1) * sc.controller.T, sc.sim.duration);
      stop.throw_interrupted(buf);
    }
    csv.commit();
    // an interaction run's contact force and point speed per sample (docs/interaction.md)
    if (interaction) io::write_force_csv(dir + "/" + sc.name + "_force.csv", res);
    io::write_metrics_json(dir + "/metrics.json", {&res});
    // how this run was made, for psmc render (docs/render.md): the scenario, its --set, the robot
    {
      namespace fs = std::filesystem;
      auto abs = [](const std::string& p) { return p.empty() ? p : fs::absolute(p).lexically_normal().string(); };
      std::string y = "# written by psmc run: the run's scenario, read by psmc render\nscenario: " +
                      io::json_string(abs(o->scenario)) + "\nset: [";
      for (std::size_t i = 0; i < o->sets.size(); ++i) y += (i ? ", " : "") + io::json_string(o->sets[i]);
      y += "]\nurdf: " + io::json_string(abs(o->robot.urdf)) + "\nactuators: " + io::json_string(abs(o->robot.actuators)) + "\n";
      io::write_text_atomically(dir + "/" + sc.name + "_scenario.yaml", y);
    }
    // plant and integrator: the MuJoCo plant steps with MuJoCo's RK4 at T / substeps
    const IntegratorOptions& io = sc.sim.plant.integrator;
    const std::string integ = io.method == Integrator::rk4
                                  ? "rk4 x" + std::to_string(resolve_integrator(sc.plant(), sc.controller.T, io).substeps) +
                                        (io.substeps == 0 ? " (auto)" : "")
                                  : std::string("dopri5");
    const std::string plant = (sc.sim.plant.kind == PlantKind::mujoco ? "MuJoCo plant, " : "own plant, ") + integ;
    std::printf("%s: %s, %d joints, %.3g s at T = %g ms (%ld samples), %s, wall %.1f ms\n", sc.name.c_str(),
                res.sim.controller.c_str(), sc.model.k, sc.sim.duration, sc.controller.T * 1e3,
                std::lround(sc.sim.duration / sc.controller.T) + 1, plant.c_str(), res.sim.wall_time_s * 1e3);
    std::printf("%s\n", guard_text(guard).c_str());
    std::printf("status: %s; non-finite samples: %ld of %ld\n", status_text(health).c_str(), res.sim.non_finite_samples,
                health.samples_run);
    std::printf("%-6s %14s %13s %13s %12s\n", "joint", "rms_error_rad", "overshoot_%", "settling_s", "peak_tau_m");
    for (std::size_t j = 0; j < res.metrics.joints.size(); ++j) {
      const JointMetrics& m = res.metrics.joints[j];
      std::printf("%-6zu %14s %13s %13s %12s\n", j + 1, fmt(m.rms_error_rad, "%.6g").c_str(),
                  fmt(m.overshoot_pct, "%.3g").c_str(), fmt(m.settling_time_s, "%.4g").c_str(),
                  fmt(m.peak_tau_m, "%.4g").c_str());
    }
    // the actuator limits (docs/model.md): samples clamped and the largest command
    long clamped = 0;
    double commanded = 0.0;
    for (const JointMetrics& m : res.metrics.joints) {
      clamped += m.saturated_samples;
      commanded = std::max(commanded, m.peak_tau_m_commanded);
    }
    if (clamped > 0)
      std::printf("actuator limits: tau_m clamped on %ld joint-samples (largest command %s N m)\n", clamped,
                  fmt(commanded, "%.4g").c_str());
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
    if (health.status == RunStatus::diverged)
      std::printf("metrics that need samples from the divergence on are null (docs/simulator.md)\n");
    if (interaction)
      std::printf("wrote %s/%s.csv, %s/%s_force.csv and %s/metrics.json\n", dir.c_str(), sc.name.c_str(), dir.c_str(),
                  sc.name.c_str(), dir.c_str());
    else
      std::printf("wrote %s/%s.csv and %s/metrics.json\n", dir.c_str(), sc.name.c_str(), dir.c_str());
    if (health.status != RunStatus::ok && !o->allow_faults)
      throw ExitStatus{kExitFailedRun, "run " + sc.name + " " + status_text(health) +
                                           " (results written, \"status\" in metrics.json; --allow-faults exits 0)"};
  });
}

}  // namespace psmc::cli
