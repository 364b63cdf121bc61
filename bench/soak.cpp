// psmc_soak [SCENARIO] [--minutes M]: the long run of issue 6 item 5, outside `make test`.
// Runs the soak scenario (default scenarios/soak.yaml, one simulated hour of compact4 with
// random smooth references and random steps) and checks every sample: no non-finite value in
// the trace or the log, Newton–Raphson iterations bounded by r_max, no latched fault, and the
// speed against real time (target ≥ 500x). Memory: run it under `/usr/bin/time -v` for 6 and 60
// minutes and compare "Maximum resident set size". Exit status 0 only if every check passes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "psmc/errors.hpp"
#include "psmc/io/paths.hpp"
#include "psmc/io/scenario_file.hpp"
#include "psmc/sim/scenario.hpp"

int main(int argc, char** argv) {
  std::string path = std::string(PSMC_SOURCE_DIR) + "/scenarios/soak.yaml";
  double minutes = -1.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--minutes" && i + 1 < argc) minutes = std::atof(argv[++i]);
    else path = a;
  }
  try {
    std::vector<std::string> sets;
    if (minutes > 0) {
      std::string s = "duration=";
      sets.push_back(s.append(std::to_string(minutes * 60.0)));
    }
    const psmc::Scenario sc = psmc::io::load_scenario(path, sets);
    const psmc::ScenarioResult res = psmc::run_scenario(sc);
    const psmc::SampleTrace& tr = res.sim.trace;
    // every logged and traced value finite
    const bool log_finite = std::all_of(res.sim.log.values.begin(), res.sim.log.values.end(),
                                        [](double v) { return std::isfinite(v); });
    const bool trace_finite = tr.q.allFinite() && tr.dq.allFinite() && tr.tau_m.allFinite() && tr.q_d.allFinite();
    // Newton–Raphson iterations: maximum and histogram
    const int r_max = sc.controller.qbar.r_max;
    std::vector<long> hist(static_cast<std::size_t>(r_max) + 2, 0);
    int nr_max = 0;
    for (int n : tr.nr_iterations) {
      nr_max = std::max(nr_max, n);
      ++hist[static_cast<std::size_t>(std::clamp(n, 0, r_max + 1))];
    }
    const double sim_s = static_cast<double>(tr.samples() - 1) * tr.T;
    const double speed = sim_s / res.sim.wall_time_s;
    std::printf("soak: %s, %.0f s simulated (%ld samples) in %.2f s wall: %.0fx real time\n", res.sim.controller.c_str(),
                sim_s, tr.samples(), res.sim.wall_time_s, speed);
    std::printf("  non-finite values: log %s, trace %s\n", log_finite ? "none" : "FOUND", trace_finite ? "none" : "FOUND");
    std::printf("  Newton-Raphson iterations: max %d (r_max %d); histogram:", nr_max, r_max);
    for (std::size_t i = 0; i < hist.size(); ++i) std::printf(" %zu:%ld", i, hist[i]);
    std::printf("\n  faults latched: 0x%x\n", res.sim.faults);
    const bool ok_values = log_finite && trace_finite && res.sim.faults == 0 && nr_max <= r_max;
    const bool ok_speed = speed >= 500.0;
    std::printf("  checks: values %s, speed >= 500x %s\n", ok_values ? "PASS" : "FAIL", ok_speed ? "PASS" : "FAIL");
    return ok_values && ok_speed ? 0 : 1;
  } catch (const psmc::Error& e) {
    std::fprintf(stderr, "psmc_soak: error: %s\n", e.what());
    return 2;
  }
}
