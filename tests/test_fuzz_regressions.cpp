// Replays the fuzzing corpus kept in fuzz/regressions/<harness>/ (seeds and every input a
// fuzzer once found to crash or hang) through the same harness bodies the fuzzers run: each
// must be parsed or rejected with a psmc::Error, never crash or throw anything else.
#define PSMC_FUZZ_NO_MAIN
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "../fuzz/fuzz_actuators.cpp"
#include "../fuzz/fuzz_csv.cpp"
#include "../fuzz/fuzz_params.cpp"
#include "../fuzz/fuzz_scenario.cpp"
#include "../fuzz/fuzz_set.cpp"
#include "../fuzz/fuzz_urdf.cpp"

namespace {

// Every file of fuzz/regressions/<dir>, replayed through harness; returns the count.
template <class Harness>
int replay(const std::string& dir, Harness harness) {
  const std::filesystem::path root = std::filesystem::path(PSMC_SOURCE_DIR) / "fuzz" / "regressions" / dir;
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NO_THROW(harness(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size())) << entry.path();
    ++n;
  }
  return n;
}

}  // namespace

TEST(FuzzRegressions, Urdf) { EXPECT_GE(replay("urdf", fuzz_urdf), 1); }
TEST(FuzzRegressions, Actuators) { EXPECT_GE(replay("actuators", fuzz_actuators), 1); }
TEST(FuzzRegressions, ControllerParams) { EXPECT_GE(replay("params", fuzz_params), 1); }
TEST(FuzzRegressions, Scenario) { EXPECT_GE(replay("scenario", fuzz_scenario), 1); }
TEST(FuzzRegressions, SetOverrides) { EXPECT_GE(replay("set", fuzz_set), 1); }
TEST(FuzzRegressions, CsvReference) { EXPECT_GE(replay("csv", fuzz_csv), 1); }

TEST(FuzzRegressions, SeedsAreAccepted) {
  // the seeds are valid inputs: the harness path that parses them must not throw at all
  const std::string dir = std::string(PSMC_SOURCE_DIR) + "/scenarios";
  EXPECT_NO_THROW(psmc::io::load_scenario(dir + "/step.yaml"));
  EXPECT_NO_THROW(psmc::io::load_default_robot());
}
