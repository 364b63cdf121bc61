// Exit statuses of `psmc run` and `psmc paper` end to end (docs/errors.md): 0 ok, 2 bad input,
// 3 unstable loop refused, 4 faulted or diverged run, 128 + N stopped by signal N, with no
// partial file left behind.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "psmc/io/robot_files.hpp"
#include "test_files.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("psmc_exit_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// Runs `psmc ARGS`; returns the exit status (−1 if it did not exit normally), stderr into err.
int cli(const std::string& args, std::string& err) {
  const fs::path errf = fs::temp_directory_path() / ("psmc_exit_err_" + std::to_string(::getpid()));
  const std::string cmd = std::string(PSMC_CLI) + " " + args + " > /dev/null 2> '" + errf.string() + "'";
  const int rc = std::system(cmd.c_str());
  err = psmc::test::read_file(errf);
  fs::remove(errf);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Every file under dir (recursively), names relative to it.
std::vector<std::string> files_in(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(fs::relative(e.path(), dir).string());
  return out;
}

std::string step(const fs::path& out) { return "run " + kScenarios + "/step.yaml --out '" + out.string() + "'"; }

TEST(ExitCodes, HealthyRunExitsZeroWithStatusOk) {
  const fs::path d = fresh_dir("ok");
  std::string err;
  ASSERT_EQ(cli(step(d) + " --set duration=0.3", err), 0) << err;
  const std::string json = psmc::test::read_file(d / "metrics.json");
  EXPECT_TRUE(has(json, "\"status\": \"ok\"")) << json;
  EXPECT_TRUE(has(json, "\"divergence_time_s\": null")) << json;
  EXPECT_TRUE(has(json, "\"fault_time_s\": null")) << json;
  fs::remove_all(d);
}

TEST(ExitCodes, StepInDegreesIsBadInputNamingTheJoint) {
  const fs::path d = fresh_dir("deg");
  std::string err;
  EXPECT_EQ(cli(step(d) + " --set 'reference=[0, 0, {type: step, time: 0.1, size: 30}, 0]'", err), 2);
  EXPECT_TRUE(has(err, "joint 3 ('upper_arm_rotation')")) << err;
  EXPECT_TRUE(has(err, "30 rad")) << err;
  EXPECT_TRUE(has(err, "joint range")) << err;
  EXPECT_FALSE(fs::exists(d));
}

TEST(ExitCodes, UnstableLoopIsRefusedAllowedRunsFailWithFourBothFlagsExitZero) {
  // compact4 at T = 10 ms: refused (3), nothing written
  const fs::path d = fresh_dir("unstable");
  std::string err;
  EXPECT_EQ(cli(step(d) + " --set controller.T=0.01", err), 3);
  for (const char* part : {"refused", "spectral radius", "joint ", "|z| = ", "Hz", "psmc tune", "controller.T",
                           "--allow-unstable"})
    EXPECT_TRUE(has(err, part)) << part << " in " << err;
  EXPECT_TRUE(files_in(d).empty());
  // --allow-unstable: it runs, diverges, writes its results and exits 4 (without the motors'
  // limits, which would hold it in a saturated limit cycle instead)
  const std::string unlimited = " --set model.motor_torque_limit=.inf --set model.motor_speed_limit=.inf";
  EXPECT_EQ(cli(step(d) + " --set controller.T=0.01 --allow-unstable" + unlimited, err), 4);
  EXPECT_TRUE(has(err, "diverged")) << err;
  const std::string json = psmc::test::read_file(d / "metrics.json");
  EXPECT_TRUE(has(json, "\"status\": \"diverged\"") || has(json, "\"status\": \"faulted\"")) << json;
  EXPECT_FALSE(has(json, "\"divergence_time_s\": null")) << json;
  // no settling time (or any other plausible number) from a run that blew up
  EXPECT_FALSE(has(json, "\"settling_time_s\": 0.")) << json;
  EXPECT_TRUE(has(json, "\"rms_error_rad\": null")) << json;
  EXPECT_TRUE(fs::exists(d / "step.csv"));
  // and with --allow-faults as well it exits 0
  EXPECT_EQ(cli(step(d) + " --set controller.T=0.01 --allow-unstable --allow-faults --force", err), 0) << err;
  fs::remove_all(d);
}

TEST(ExitCodes, ShippedUnstableScenarioNeedsAllowUnstable) {
  const fs::path d = fresh_dir("b03");
  std::string err;
  EXPECT_EQ(cli("run " + kScenarios + "/stability_B0.3_T1ms.yaml --out '" + d.string() + "'", err), 3);
  EXPECT_TRUE(has(err, "joint 3") || has(err, "joint 4")) << err;
  // its stable sibling runs (a short piece of it)
  EXPECT_EQ(cli("run " + kScenarios + "/stability_B0.3_T0.5ms.yaml --set duration=0.2 --out '" + d.string() + "'", err),
            0)
      << err;
  fs::remove_all(d);
}

TEST(ExitCodes, FaultedRunExitsFourUnlessAllowed) {
  const fs::path d = fresh_dir("fault");
  std::string err;
  const std::string args = step(d) +
                           " --set controller.qbar.r_max=1 --set controller.qbar.tolerance=1e-300"
                           " --set controller.qbar.residual_tolerance=1e-300 --set duration=0.2";
  EXPECT_EQ(cli(args, err), 4);
  EXPECT_TRUE(has(err, "faulted")) << err;
  EXPECT_TRUE(has(psmc::test::read_file(d / "metrics.json"), "\"status\": \"faulted\""));
  // Newton–Raphson warm-started at rest needs no step until the reference moves (sample 100)
  EXPECT_FALSE(has(psmc::test::read_file(d / "metrics.json"), "\"fault_sample\": null"));
  EXPECT_TRUE(has(psmc::test::read_file(d / "metrics.json"), "\"divergence_sample\": null"));
  EXPECT_EQ(cli(args + " --force --allow-faults", err), 0) << err;
  fs::remove_all(d);
}

// Spawns psmc with args; returns its pid.
pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::vector<std::string> a = {PSMC_CLI};
  a.insert(a.end(), args.begin(), args.end());
  for (std::string& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, a[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

// Waits until `pred` holds or `seconds` pass.
template <class P>
bool wait_for(P pred, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

bool has_partial(const fs::path& d, const std::string& prefix = ".") {
  for (const std::string& f : files_in(d))
    if (has(f, ".partial-") && fs::path(f).filename().string().rfind(prefix, 0) == 0) return true;
  return false;
}

TEST(ExitCodes, SignalStopsTheRunAtASampleAndRemovesItsPartialFiles) {
  for (const int sig : {SIGTERM, SIGINT}) {
    const fs::path d = fresh_dir("sig" + std::to_string(sig));
    const pid_t pid = spawn({"run", kScenarios + "/step.yaml", "--set", "duration=600", "--out", d.string()});
    ASSERT_GT(pid, 0);
    // the log's temporary appears once the loop runs (not the write probe of --out, which comes
    // before the handler is installed)
    ASSERT_TRUE(wait_for([&] { return has_partial(d, ".step.csv.partial-"); }, 60.0)) << "the run never started";
    ASSERT_EQ(::kill(pid, sig), 0);
    int st = 0;
    ASSERT_EQ(::waitpid(pid, &st, 0), pid);
    ASSERT_TRUE(WIFEXITED(st)) << "killed by the signal instead of stopping";
    EXPECT_EQ(WEXITSTATUS(st), 128 + sig);
    EXPECT_TRUE(files_in(d).empty()) << files_in(d).front();
    fs::remove_all(d);
  }
}

TEST(ExitCodes, SignalStopsPaperCleanly) {
  const fs::path d = fresh_dir("paper");
  const pid_t pid = spawn({"paper", "--out", d.string()});
  ASSERT_GT(pid, 0);
  // stop it during its runs: once the directory exists (after the guard), give the first run a
  // moment (a short one: all the paper's runs take a few hundred milliseconds)
  ASSERT_TRUE(wait_for([&] { return fs::exists(d); }, 60.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 128 + SIGTERM);
  EXPECT_FALSE(has_partial(d));
  EXPECT_FALSE(fs::exists(d / "report.md"));
  EXPECT_FALSE(fs::exists(d / "metrics.json"));
  fs::remove_all(d);
}

}  // namespace

// The gains psmc gave any robot with k != 4 before the gain design (compact4's shoulder values
// scaled by K_t,i / 188): on the 6-DOF sea6 arm the 1 ms sampled loop is unstable.
TEST(ExitCodes, OldStiffnessScaledGainsOnSea6AreRefusedAndDivergeWhenAllowed) {
  const psmc::Model m =
      psmc::io::load_robot(std::string(PSMC_SOURCE_DIR) + "/models/sea6.urdf", std::string(PSMC_SOURCE_DIR) + "/models/sea6.yaml");
  auto scaled = [&](double base) {
    std::string v = "[";
    for (int i = 0; i < m.k; ++i) v += (i ? ", " : "") + std::to_string(base * m.K_t[i] / 188.0);
    return v + "]";
  };
  const fs::path d = fresh_dir("sea6_old");
  const std::string run = "run " + kScenarios + "/sea6_step.yaml --out '" + d.string() + "' --set duration=1.0" +
                          " --set 'controller.K_P=" + scaled(200) + "' --set 'controller.K_D=" + scaled(50) +
                          "' --set 'controller.D_a=" + scaled(20) + "'";
  std::string err;
  EXPECT_EQ(cli(run, err), 3) << err;
  EXPECT_TRUE(has(err, "psmc tune")) << err;
  EXPECT_EQ(cli(run + " --allow-unstable", err), 4) << err;
  const std::string json = psmc::test::read_file(d / "metrics.json");
  EXPECT_TRUE(has(json, "\"status\": \"diverged\"") || has(json, "\"status\": \"faulted\"")) << json;
  fs::remove_all(d);
}
