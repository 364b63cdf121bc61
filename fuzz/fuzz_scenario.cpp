// Scenario files: parse_scenario (model, controller, references, sensors, ...), no run.
#include "fuzz_common.hpp"
#include "psmc/io/paths.hpp"
#include "psmc/experiments/scenario_file.hpp"

// the reader is fuzzed, not the gain design (seconds per robot that is not compact4)
static const psmc::io::ScenarioReadOptions kScenarioRead{false};

PSMC_FUZZ_TARGET(fuzz_scenario) {
  static const std::string dir = psmc::io::data_dir("PSMC_SCENARIOS_DIR", "scenarios", "step.yaml");
  return psmc::fuzz::guarded([&] { psmc::io::parse_scenario(psmc::fuzz::text(data, size), "fuzz.yaml", dir, {}, kScenarioRead); });
}
