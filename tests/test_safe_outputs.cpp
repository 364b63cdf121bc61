// Safe outputs (issue 6 item 4): result files appear under their final name only when
// complete; a bad --out (a file, unwritable, holding another run's results) is refused with a
// clear message unless --force; two runs of one scenario write identical files (wall time aside).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>

#include "psmc/io/sim_output.hpp"

namespace fs = std::filesystem;

namespace {

/// A fresh, empty directory under the system temporary directory.
fs::path fresh_dir(const std::string& tag) {
  std::string name = "psmc_safe_outputs_";
  name.append(tag).append("_").append(std::to_string(::getpid()));
  const fs::path p = fs::temp_directory_path() / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs the CLI with `args`; returns the exit status, stderr into `err`.
int cli(const std::string& args, std::string& err) {
  const fs::path err_file = fs::temp_directory_path() / ("psmc_safe_outputs_err_" + std::to_string(::getpid()));
  std::string cmd = PSMC_CLI;
  cmd.append(" ").append(args).append(" >/dev/null 2>").append(err_file.string());
  const int rc = std::system(cmd.c_str());
  err = slurp(err_file);
  fs::remove(err_file);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// A short run of the step scenario (0.3 s), into dir.
std::string run_args(const fs::path& dir) {
  std::string a = "run scenarios/step.yaml --set duration=0.3 --out ";
  return a.append(dir.string());
}

/// Number of entries in a directory (temporaries included).
long entries(const fs::path& dir) {
  long n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace

TEST(SafeOutputs, OutThatIsAFileIsRefused) {
  const fs::path d = fresh_dir("file");
  const fs::path f = d / "not_a_dir";
  std::ofstream(f) << "x";
  std::string err;
  EXPECT_EQ(cli(run_args(f), err), 2);
  EXPECT_NE(err.find("existing file, not a directory"), std::string::npos) << err;
  EXPECT_EQ(slurp(f), "x");  // untouched
  fs::remove_all(d);
}

TEST(SafeOutputs, UnwritableOutIsRefused) {
  // /proc/self is a directory in which nobody, root included, can create a file
  if (!fs::is_directory("/proc/self")) GTEST_SKIP() << "no /proc";
  std::string err;
  EXPECT_EQ(cli(run_args("/proc/self"), err), 2);
  EXPECT_NE(err.find("not writable"), std::string::npos) << err;
  // a read-only directory (only meaningful when not root: root ignores the mode bits)
  if (::geteuid() != 0) {
    const fs::path d = fresh_dir("ro");
    fs::permissions(d, fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_EQ(cli(run_args(d), err), 2);
    EXPECT_NE(err.find("not writable"), std::string::npos) << err;
    fs::permissions(d, fs::perms::owner_all);
    fs::remove_all(d);
  }
}

TEST(SafeOutputs, AnotherRunsResultsAreRefusedUnlessForce) {
  const fs::path d = fresh_dir("results");
  std::string err;
  ASSERT_EQ(cli(run_args(d), err), 0) << err;
  ASSERT_TRUE(fs::exists(d / "step.csv") && fs::exists(d / "metrics.json"));
  const std::string csv = slurp(d / "step.csv");
  // a second run into the same directory is refused and leaves the results alone
  EXPECT_EQ(cli(run_args(d), err), 2);
  EXPECT_NE(err.find("already contains results"), std::string::npos) << err;
  EXPECT_NE(err.find("--force"), std::string::npos) << err;
  EXPECT_EQ(slurp(d / "step.csv"), csv);
  // with --force it overwrites, and leaves nothing else behind
  EXPECT_EQ(cli(run_args(d) + " --force", err), 0) << err;
  EXPECT_EQ(entries(d), 2);
  // a metrics.json of any run counts as results; an unrelated file does not
  const fs::path e = fresh_dir("metrics_only");
  std::ofstream(e / "metrics.json") << "{}";
  EXPECT_EQ(cli(run_args(e), err), 2);
  EXPECT_NE(err.find("metrics.json"), std::string::npos) << err;
  const fs::path u = fresh_dir("unrelated");
  std::ofstream(u / "notes.txt") << "mine";
  EXPECT_EQ(cli(run_args(u), err), 0) << err;
  // paper refuses before running anything
  EXPECT_EQ(cli("paper --out " + e.string(), err), 2);
  EXPECT_NE(err.find("already contains results"), std::string::npos) << err;
  for (const auto& p : {d, e, u}) fs::remove_all(p);
}

TEST(SafeOutputs, FailedWriteLeavesNoFinalFileAndKeepsTheOldOne) {
  const fs::path d = fresh_dir("atomic");
  const std::string path = (d / "result.csv").string();
  // a writer that fails half-way: no file under the final name, no temporary left
  EXPECT_THROW(psmc::io::write_file_atomically(path,
                                               [](std::FILE* f) {
                                                 std::fputs("t,q1\n0,0.1\n", f);
                                                 throw std::runtime_error("injected failure");
                                               }),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_EQ(entries(d), 0);
  // a complete write appears whole
  psmc::io::write_file_atomically(path, [](std::FILE* f) { std::fputs("t,q1\n0,0.1\n", f); });
  EXPECT_EQ(slurp(path), "t,q1\n0,0.1\n");
  // a later failed write keeps the earlier complete file as it was
  EXPECT_THROW(psmc::io::write_file_atomically(path,
                                               [](std::FILE* f) {
                                                 std::fputs("t,q1\n0,", f);
                                                 throw std::runtime_error("injected failure");
                                               }),
               std::runtime_error);
  EXPECT_EQ(slurp(path), "t,q1\n0,0.1\n");
  EXPECT_EQ(entries(d), 1);
  // while a file is being written, only its temporary name exists
  psmc::io::write_file_atomically(path, [&](std::FILE*) {
    EXPECT_TRUE(fs::exists(psmc::io::temporary_path(path)));
    EXPECT_EQ(slurp(path), "t,q1\n0,0.1\n");
  });
  EXPECT_EQ(slurp(path), "");
  // an unwritable target directory is an InputError naming the file
  try {
    psmc::io::write_file_atomically((d / "missing" / "x.csv").string(), [](std::FILE*) {});
    ADD_FAILURE() << "no error";
  } catch (const psmc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x.csv"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(SafeOutputs, InterruptedRunLeavesNoResultFiles) {
  // a long run killed half-way: no step.csv or metrics.json under their final names
  const fs::path d = fresh_dir("killed");
  std::string cmd = "timeout -s KILL 0.5 ";
  cmd.append(PSMC_CLI).append(" run scenarios/step.yaml --set duration=600 --out ").append(d.string());
  cmd.append(" >/dev/null 2>&1");
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) != 0) << "the run finished within 0.5 s; make it longer";
  EXPECT_FALSE(fs::exists(d / "step.csv"));
  EXPECT_FALSE(fs::exists(d / "metrics.json"));
  fs::remove_all(d);
}

TEST(SafeOutputs, TwoRunsAreByteIdenticalApartFromWallTime) {
  const fs::path a = fresh_dir("det_a"), b = fresh_dir("det_b");
  std::string err;
  ASSERT_EQ(cli(run_args(a), err), 0) << err;
  ASSERT_EQ(cli(run_args(b), err), 0) << err;
  const std::string csv_a = slurp(a / "step.csv"), csv_b = slurp(b / "step.csv");
  EXPECT_GT(csv_a.size(), 1000u);
  EXPECT_TRUE(csv_a == csv_b) << "CSV logs differ";
  // metrics: identical once the value of every "wall_time_s" field is blanked
  const std::regex wall("(\"wall_time_s\"\\s*:\\s*)[-+0-9.eE]+");
  const std::string m_a = slurp(a / "metrics.json"), m_b = slurp(b / "metrics.json");
  const std::string s_a = std::regex_replace(m_a, wall, "$1X"), s_b = std::regex_replace(m_b, wall, "$1X");
  EXPECT_NE(s_a, m_a) << "no wall_time_s field found: the comparison would be vacuous";
  EXPECT_EQ(s_a, s_b);
  fs::remove_all(a);
  fs::remove_all(b);
}
