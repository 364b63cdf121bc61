// --set key=value overrides applied to the paper's step scenario.
#include <fstream>
#include <sstream>

#include "fuzz_common.hpp"
#include "psmc/io/paths.hpp"
#include "psmc/experiments/scenario_file.hpp"

// the reader is fuzzed, not the gain design (seconds per robot that is not compact4)
static const psmc::io::ScenarioReadOptions kSetRead{false};

PSMC_FUZZ_TARGET(fuzz_set) {
  static const std::string dir = psmc::io::data_dir("PSMC_SCENARIOS_DIR", "scenarios", "step.yaml");
  static const std::string step = [] {
    std::ifstream in(dir + "/step.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  // one override per input line
  std::vector<std::string> overrides;
  std::stringstream lines(psmc::fuzz::text(data, size));
  for (std::string l; std::getline(lines, l);) overrides.push_back(l);
  return psmc::fuzz::guarded([&] { psmc::io::parse_scenario(step, "step.yaml", dir, overrides, kSetRead); });
}
