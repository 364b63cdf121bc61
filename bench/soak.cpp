// psmc_soak [SCENARIO] [--minutes M] [--set key=value ...]: the long run of docs/hardening.md ("Long run"), outside `make test`.
// Runs the soak scenario (default scenarios/soak.yaml, one simulated hour of compact4 with
// random smooth references and random steps) and checks every sample: no non-finite value in
// the trace or the log, Newton–Raphson iterations bounded by r_max, no latched fault, and the
// speed against real time (target ≥ 500x). Memory: run it under `/usr/bin/time -v` for 6 and 60
// minutes and compare "Maximum resident set size". Exit status 0 only if every check passes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <string>
#include <vector>

#include "psmc/errors.hpp"
#include "psmc/io/paths.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"

int main(int argc, char** argv) {
  std::string path = std::string(PSMC_SOURCE_DIR) + "/scenarios/soak.yaml";
  double minutes = -1.0;
  std::vector<std::string> extra_sets;  // --set key=value, as for `psmc run`
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--minutes" && i + 1 < argc) minutes = std::atof(argv[++i]);
    else if (a == "--set" && i + 1 < argc) extra_sets.emplace_back(argv[++i]);
    else path = a;
  }
  try {
    std::vector<std::string> sets;
    if (minutes > 0) {
      std::string s = "duration=";
      sets.push_back(s.append(std::to_string(minutes * 60.0)));
    }
    sets.insert(sets.end(), extra_sets.begin(), extra_sets.end());
    psmc::Scenario sc = psmc::io::load_scenario(path, sets);
    // no per-sample trace; the logged rows are checked as they are produced, then dropped
    long log_rows = 0, log_non_finite = 0;
    sc.sim.keep_trace = false;
    sc.sim.keep_log = false;
    psmc::LogStreamRecorder stream(sc.model, sc.sim.log_every, [&](const double* row, int cols) {
      ++log_rows;
      if (!std::all_of(row, row + cols, [](double v) { return std::isfinite(v); })) ++log_non_finite;
    });
    sc.sim.recorders = {&stream};
    const std::clock_t cpu0 = std::clock();
    const psmc::ScenarioResult res = psmc::run_scenario(sc);
    // process CPU time as well: on a loaded machine the wall time overstates the cost
    const double cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    const int r_max = sc.controller.qbar.r_max;
    const int nr_max = res.sim.nr_iterations_max;
    const long samples = std::lround(sc.sim.duration / sc.controller.T) + 1;
    const double sim_s = static_cast<double>(samples - 1) * sc.controller.T;
    const double speed = sim_s / res.sim.wall_time_s;
    std::printf("soak: %s, %.0f s simulated (%ld samples) in %.2f s wall: %.0fx real time\n", res.sim.controller.c_str(),
                sim_s, samples, res.sim.wall_time_s, speed);
    std::printf("  CPU time %.2f s (scenario run incl. LQ design): %.0fx real time\n", cpu_s, sim_s / cpu_s);
    std::printf("  non-finite values: %ld of %ld log rows, %ld of %ld samples (q_d, q, dq, tau_m)\n", log_non_finite,
                log_rows, res.sim.non_finite_samples, samples);
    std::printf("  Newton-Raphson iterations: max %d (r_max %d)\n", nr_max, r_max);
    std::printf("  faults latched: 0x%x\n", res.sim.faults);
    const bool log_finite = log_non_finite == 0 && log_rows == (samples - 1) / sc.sim.log_every + 1;
    const bool trace_finite = res.sim.non_finite_samples == 0;
    const bool ok_values = log_finite && trace_finite && res.sim.faults == 0 && nr_max <= r_max;
    const bool ok_speed = speed >= 500.0;
    std::printf("  checks: values %s, speed >= 500x %s\n", ok_values ? "PASS" : "FAIL", ok_speed ? "PASS" : "FAIL");
    return ok_values && ok_speed ? 0 : 1;
  } catch (const psmc::Error& e) {
    std::fprintf(stderr, "psmc_soak: error: %s\n", e.what());
    return 2;
  }
}
