// Safe outputs (docs/hardening.md): result files appear under their final name only when
// complete; a bad --out (a file, unwritable, holding another run's results) is refused with a
// clear message unless --force; two runs of one scenario write identical files (wall time aside).
// Every writer (CSV log, streamed CSV log, metrics.json, force CSV, report.md, the plot tool's
// figures) is made to fail part-way by a file-size limit (RLIMIT_FSIZE, which binds root too):
// it must report the path, leave an earlier file intact and leave no temporary behind.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "psmc/experiments/interaction_report.hpp"
#include "psmc/experiments/paper.hpp"
#include "psmc/experiments/report.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "test_files.hpp"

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

/// Runs the CLI with `args`; returns the exit status, stderr into `err`.
int cli(const std::string& args, std::string& err) {
  const fs::path err_file = fs::temp_directory_path() / ("psmc_safe_outputs_err_" + std::to_string(::getpid()));
  std::string cmd = PSMC_CLI;
  cmd.append(" ").append(args).append(" >/dev/null 2>").append(err_file.string());
  const int rc = std::system(cmd.c_str());
  err = psmc::test::read_file(err_file);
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

/// Names of the entries that look like temporaries (".NAME.partial-PID").
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> r;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find(".partial-") != std::string::npos) r.push_back(n);
  }
  return r;
}

/// While alive, no regular file of this process (or of a child it starts) can grow beyond
/// `bytes`: a write past it fails with EFBIG (SIGXFSZ is ignored), i.e. the disk "fills up"
/// part-way through a file.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &old_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit l = old_;
    l.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &l);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit old_{};
  void (*old_handler_)(int) = nullptr;
};

/// Runs `write` under a file-size limit of `bytes`; returns the InputError it threw ("" if
/// none; any other exception is returned prefixed "other: "). Nothing is printed while the
/// limit holds (gtest's own output could be a file too).
std::string error_under_limit(rlim_t bytes, const std::function<void()>& write) {
  std::string what;
  {
    const FileSizeLimit limit(bytes);
    try {
      write();
    } catch (const psmc::InputError& e) {
      what = e.what();
    } catch (const std::exception& e) {
      what = std::string("other: ") + e.what();
    }
  }
  return what;
}

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";

/// A 0.3 s run of a shipped scenario (file name in scenarios/).
psmc::ScenarioResult short_run(const std::string& file, std::vector<std::string> sets = {}) {
  sets.emplace_back("duration=0.3");
  return psmc::run_scenario(psmc::io::load_scenario(kScenarios + "/" + file, sets));
}

/// The header of a k-joint log as docs/simulator.md states it.
std::string documented_header(int k) {
  std::string h = "t";
  for (int i = 1; i <= k; ++i)
    for (const char* s : {"qd", "q", "dq", "theta", "dtheta", "qbar", "p", "tau_r", "tau_t", "tau_m", "tau_m_cmd"})
      h.append(",").append(s).append(std::to_string(i));
  return h;
}

/// Streams LOG through a CsvLogStream to PATH, row by row, and commits.
void stream_log(const std::string& path, const psmc::SimLog& log) {
  psmc::io::CsvLogStream s(path, log.k);
  for (long r = 0; r < log.rows; ++r) s.row(log.values.data() + r * log.cols(), log.cols());
  s.commit();
}

}  // namespace

TEST(SafeOutputs, OutThatIsAFileIsRefused) {
  const fs::path d = fresh_dir("file");
  const fs::path f = d / "not_a_dir";
  std::ofstream(f) << "x";
  std::string err;
  EXPECT_EQ(cli(run_args(f), err), 2);
  EXPECT_NE(err.find("existing file, not a directory"), std::string::npos) << err;
  EXPECT_EQ(psmc::test::read_file(f), "x");  // untouched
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
  const std::string csv = psmc::test::read_file(d / "step.csv");
  // a second run into the same directory is refused and leaves the results alone
  EXPECT_EQ(cli(run_args(d), err), 2);
  EXPECT_NE(err.find("already contains results"), std::string::npos) << err;
  EXPECT_NE(err.find("--force"), std::string::npos) << err;
  EXPECT_EQ(psmc::test::read_file(d / "step.csv"), csv);
  // with --force it overwrites, and leaves nothing else behind
  EXPECT_EQ(cli(run_args(d) + " --force", err), 0) << err;
  EXPECT_EQ(entries(d), 3);  // step.csv, metrics.json, step_scenario.yaml (for psmc render)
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
  EXPECT_EQ(psmc::test::read_file(path), "t,q1\n0,0.1\n");
  // a later failed write keeps the earlier complete file as it was
  EXPECT_THROW(psmc::io::write_file_atomically(path,
                                               [](std::FILE* f) {
                                                 std::fputs("t,q1\n0,", f);
                                                 throw std::runtime_error("injected failure");
                                               }),
               std::runtime_error);
  EXPECT_EQ(psmc::test::read_file(path), "t,q1\n0,0.1\n");
  EXPECT_EQ(entries(d), 1);
  // while a file is being written, only its temporary name exists
  psmc::io::write_file_atomically(path, [&](std::FILE*) {
    EXPECT_TRUE(fs::exists(psmc::io::temporary_path(path)));
    EXPECT_EQ(psmc::test::read_file(path), "t,q1\n0,0.1\n");
  });
  EXPECT_EQ(psmc::test::read_file(path), "");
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
  const std::string csv_a = psmc::test::read_file(a / "step.csv"), csv_b = psmc::test::read_file(b / "step.csv");
  EXPECT_GT(csv_a.size(), 1000u);
  EXPECT_TRUE(csv_a == csv_b) << "CSV logs differ";
  // metrics: identical once the value of every "wall_time_s" field is blanked
  const std::regex wall("(\"wall_time_s\"\\s*:\\s*)[-+0-9.eE]+");
  const std::string m_a = psmc::test::read_file(a / "metrics.json"), m_b = psmc::test::read_file(b / "metrics.json");
  const std::string s_a = std::regex_replace(m_a, wall, "$1X"), s_b = std::regex_replace(m_b, wall, "$1X");
  EXPECT_NE(s_a, m_a) << "no wall_time_s field found: the comparison would be vacuous";
  EXPECT_EQ(s_a, s_b);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(SafeOutputs, CsvLogStreamWritesTheBytesOfWriteCsv) {
  const fs::path d = fresh_dir("stream");
  const psmc::ScenarioResult r = short_run("step.yaml");
  const psmc::SimLog& log = r.sim.log;
  ASSERT_GT(log.rows, 100);
  const std::string a = (d / "a.csv").string(), b = (d / "b.csv").string();
  psmc::io::write_csv(a, log);
  {
    psmc::io::CsvLogStream s(b, log.k);
    for (long i = 0; i < log.rows; ++i) s.row(log.values.data() + i * log.cols(), log.cols());
    EXPECT_EQ(s.rows(), log.rows);
    // not under its final name before commit
    EXPECT_FALSE(fs::exists(b));
    EXPECT_TRUE(fs::exists(psmc::io::temporary_path(b)));
    s.commit();
    EXPECT_FALSE(s.is_open());
  }
  const std::string text = psmc::test::read_file(b);
  EXPECT_TRUE(psmc::test::read_file(a) == text) << "streamed log differs from write_csv";
  EXPECT_EQ(entries(d), 2);
  // independent of both writers: the documented header, and every value reads back exactly
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, documented_header(log.k));
  long row = 0;
  while (std::getline(in, line)) {
    const char* p = line.c_str();
    for (int c = 0; c < log.cols(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      ASSERT_NE(end, p) << "row " << row << " column " << c;
      ASSERT_EQ(v, log.at(row, c)) << "row " << row << " column " << c << " does not round-trip";
      p = *end == ',' ? end + 1 : end;
    }
    EXPECT_EQ(*p, '\0') << "row " << row << " has extra text";
    ++row;
  }
  EXPECT_EQ(row, log.rows);
  fs::remove_all(d);
}

TEST(SafeOutputs, CsvLogStreamMatchesWriteCsvOnSpecialValues) {
  // values a diverging run can log: NaN, ±Inf, −0, denormals, extremes
  const fs::path d = fresh_dir("stream_special");
  psmc::SimLog log;
  log.k = 1;
  const double specials[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(), -0.0, 0.0,
                             std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(),
                             -std::numeric_limits<double>::min(), 0.1, 1.0 / 3.0, 1e-300};
  const int n = static_cast<int>(sizeof specials / sizeof specials[0]);
  log.rows = 3;
  for (long r = 0; r < log.rows; ++r)
    for (int c = 0; c < log.cols(); ++c) log.values.push_back(specials[(r * log.cols() + c) % n]);
  const std::string a = (d / "a.csv").string(), b = (d / "b.csv").string();
  psmc::io::write_csv(a, log);
  stream_log(b, log);
  EXPECT_TRUE(psmc::test::read_file(a) == psmc::test::read_file(b));
  // a log of no rows is the header alone
  psmc::SimLog empty;
  empty.k = 2;
  stream_log(b, empty);
  EXPECT_EQ(psmc::test::read_file(b), documented_header(2) + "\n");
  fs::remove_all(d);
}

TEST(SafeOutputs, CsvLogStreamNotCommittedLeavesNothing) {
  const fs::path d = fresh_dir("stream_abandon");
  const std::string path = (d / "run.csv").string();
  std::ofstream(path) << "earlier run";
  const double row[12] = {0.0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  {
    psmc::io::CsvLogStream s(path, 1);
    s.row(row, 12);
    EXPECT_EQ(entries(d), 2);  // the earlier file and the temporary
  }
  EXPECT_EQ(psmc::test::read_file(path), "earlier run");
  EXPECT_EQ(entries(d), 1);
  // an exception thrown through a run that streams its log: the same
  try {
    psmc::io::CsvLogStream s(path, 1);
    s.row(row, 12);
    throw std::runtime_error("run failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(psmc::test::read_file(path), "earlier run");
  EXPECT_EQ(entries(d), 1);
  // moved: the new owner commits; a stream moved over drops its own temporary
  const std::string other = (d / "other.csv").string();
  {
    psmc::io::CsvLogStream s(path, 1);
    s.row(row, 12);
    psmc::io::CsvLogStream t(std::move(s));
    psmc::io::CsvLogStream u(other, 1);
    EXPECT_EQ(entries(d), 3);
    u = std::move(t);
    EXPECT_EQ(entries(d), 2);  // other.csv's temporary is gone
    EXPECT_EQ(u.path(), path);
    u.row(row, 12);
    u.commit();
  }
  EXPECT_FALSE(fs::exists(other));
  EXPECT_EQ(psmc::test::read_file(path), documented_header(1) + "\n0,1,2,3,4,5,6,7,8,9,10,11\n0,1,2,3,4,5,6,7,8,9,10,11\n");
  EXPECT_EQ(entries(d), 1);
  fs::remove_all(d);
}

TEST(SafeOutputs, CsvLogStreamErrorsNameThePath) {
  const fs::path d = fresh_dir("stream_errors");
  // a directory that does not exist (or cannot take a file)
  const std::string missing = (d / "missing" / "run.csv").string();
  try {
    psmc::io::CsvLogStream s(missing, 1);
    ADD_FAILURE() << "no error";
  } catch (const psmc::InputError& e) {
    EXPECT_EQ(e.file, missing);
    EXPECT_NE(std::string(e.what()).find("cannot open for writing"), std::string::npos) << e.what();
  }
  if (fs::is_directory("/proc/self")) {
    EXPECT_THROW(psmc::io::CsvLogStream("/proc/self/run.csv", 1), psmc::InputError);
  }
  EXPECT_THROW(psmc::io::CsvLogStream((d / "negative.csv").string(), -1), psmc::InputError);
  EXPECT_EQ(entries(d), 0);
  // a row of the wrong width is refused, and the stream stays usable
  const std::string path = (d / "run.csv").string();
  const double row[23] = {};
  {
    psmc::io::CsvLogStream s(path, 2);
    try {
      s.row(row, 12);
      ADD_FAILURE() << "no error";
    } catch (const psmc::InputError& e) {
      EXPECT_EQ(e.file, path);
      EXPECT_NE(std::string(e.what()).find("23 columns"), std::string::npos) << e.what();
    }
    s.row(row, 23);
    s.commit();
    // nothing after commit
    EXPECT_THROW(s.row(row, 23), psmc::InputError);
    EXPECT_THROW(s.commit(), psmc::InputError);
  }
  std::string zeros = "0";
  for (int c = 1; c < 23; ++c) zeros.append(",0");
  EXPECT_EQ(psmc::test::read_file(path), documented_header(2) + "\n" + zeros + "\n");
  // the disk fills up part-way: the row that hits it throws, the temporary goes, the old file stays
  const psmc::ScenarioResult r = short_run("step.yaml");
  const std::string old = psmc::test::read_file(path);
  long rows_written = -1;
  const std::string err = error_under_limit(4096, [&] {
    psmc::io::CsvLogStream s(path, r.sim.log.k);
    for (long i = 0; i < r.sim.log.rows; ++i) {
      s.row(r.sim.log.values.data() + i * r.sim.log.cols(), r.sim.log.cols());
      rows_written = s.rows();
    }
    s.commit();
  });
  EXPECT_NE(err.find(path), std::string::npos) << err;
  EXPECT_NE(err.find("write failed"), std::string::npos) << err;
  EXPECT_LT(rows_written, r.sim.log.rows) << "the failure was found only at commit";
  EXPECT_EQ(psmc::test::read_file(path), old);
  EXPECT_EQ(entries(d), 1);
  // the rename fails (the final name is a non-empty directory): the temporary goes
  const fs::path blocked = d / "blocked.csv";
  fs::create_directories(blocked / "inside");
  {
    psmc::io::CsvLogStream s(blocked.string(), 1);
    s.row(row, 12);
    try {
      s.commit();
      ADD_FAILURE() << "no error";
    } catch (const psmc::InputError& e) {
      EXPECT_EQ(e.file, blocked.string());
    }
  }
  EXPECT_TRUE(fs::is_directory(blocked / "inside"));
  EXPECT_TRUE(temporaries(d).empty());
  fs::remove_all(d);
}

TEST(SafeOutputs, EveryWriterFailingPartWayLeavesTheOldFileAndNoTemporary) {
  using psmc::io::write_text_atomically;
  const fs::path d = fresh_dir("writers");
  // one short run of each kind: a plain log, an interaction run, a paper outcome
  const psmc::ScenarioResult plain = short_run("step.yaml");
  const psmc::ScenarioResult wall = short_run("wall.yaml");
  ASSERT_TRUE(wall.interaction.has_value());
  const psmc::ExperimentRun* run = nullptr;
  for (const psmc::ExperimentRun& p : psmc::paper_runs())
    if (p.name == "step_pd") run = &p;
  ASSERT_NE(run, nullptr);
  std::vector<std::string> sets = run->overrides;
  sets.emplace_back("duration=0.3");
  psmc::ExperimentOutcome one{*run, psmc::io::load_scenario(kScenarios + "/" + run->scenario, sets), {}};
  one.result = psmc::run_scenario(one.scenario);
  std::vector<psmc::PaperOutcome> outcomes;
  outcomes.push_back(psmc::paper_outcome(std::move(one)));
  const std::vector<psmc::Claim> claims = psmc::assess_claims(outcomes);
  const psmc::io::ReportContext ctx;

  struct Writer {
    const char* name;
    std::function<void(const std::string&)> write;
  };
  const std::vector<Writer> writers = {
      {"log.csv", [&](const std::string& p) { psmc::io::write_csv(p, plain.sim.log); }},
      {"stream.csv", [&](const std::string& p) { stream_log(p, plain.sim.log); }},
      {"metrics.json", [&](const std::string& p) { psmc::io::write_metrics_json(p, {&plain, &wall}); }},
      {"wall_force.csv", [&](const std::string& p) { psmc::io::write_force_csv(p, wall); }},
      {"report.md", [&](const std::string& p) { psmc::io::write_paper_report(p, outcomes, claims, ctx); }},
      {"text.txt", [&](const std::string& p) { write_text_atomically(p, std::string(10000, 'x')); }},
  };
  for (const Writer& w : writers) {
    SCOPED_TRACE(w.name);
    const std::string path = (d / w.name).string();
    std::ofstream(path) << "earlier run";
    // 256 bytes: every one of these files is longer
    const std::string err = error_under_limit(256, [&] { w.write(path); });
    EXPECT_NE(err.find(path), std::string::npos) << "not an InputError naming the file: " << err;
    EXPECT_EQ(psmc::test::read_file(path), "earlier run");
    EXPECT_TRUE(temporaries(d).empty());
    // without the limit it is written whole, twice the same
    w.write(path);
    const std::string first = psmc::test::read_file(path);
    EXPECT_GT(first.size(), 256u);
    EXPECT_NE(first, "earlier run");
    w.write(path);
    EXPECT_TRUE(psmc::test::read_file(path) == first) << "a rewrite of the same data differs";
    EXPECT_TRUE(temporaries(d).empty());
  }
  EXPECT_EQ(entries(d), static_cast<long>(writers.size()));
  fs::remove_all(d);
}

TEST(SafeOutputs, RenameFailureRemovesTheTemporary) {
  const fs::path d = fresh_dir("rename");
  const fs::path blocked = d / "metrics.json";
  fs::create_directories(blocked / "inside");
  try {
    psmc::io::write_text_atomically(blocked.string(), "{}\n");
    ADD_FAILURE() << "no error";
  } catch (const psmc::InputError& e) {
    EXPECT_EQ(e.file, blocked.string());
    EXPECT_NE(std::string(e.what()).find("cannot move the finished file into place"), std::string::npos) << e.what();
    // the reason is the rename's (not the clean-up's "Success")
    EXPECT_EQ(std::string(e.what()).find("Success"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(blocked / "inside"));
  EXPECT_EQ(entries(d), 1);
  fs::remove_all(d);
}

TEST(SafeOutputs, PlotToolReplacesAFigureOnlyWhenComplete) {
  const auto py = psmc::io::find_plot_python();
  if (!py) GTEST_SKIP() << "no Python with matplotlib";
  const fs::path d = fresh_dir("plot");
  // two logs are enough for plot_paper.py: one step and one sine run
  const psmc::ScenarioResult r = short_run("step.yaml");
  psmc::io::write_csv((d / "step_pd.csv").string(), r.sim.log);
  psmc::io::write_csv((d / "sine_pd.csv").string(), r.sim.log);
  std::string cmd = "PYTHONDONTWRITEBYTECODE=1 ";
  cmd.append(*py).append(" ").append(PSMC_SOURCE_DIR).append("/tools/plot_paper.py ").append(d.string());
  cmd.append(" >/dev/null 2>&1");
  // complete: every figure, no temporary
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (const std::string& f : psmc::io::paper_figure_names())
    for (const char* ext : {".png", ".svg"}) EXPECT_GT(fs::file_size(d / (f + ext)), 1000u) << f << ext;
  EXPECT_TRUE(temporaries(d).empty());
  // the plot fails part-way through the first figure: the earlier figure stays, no temporary
  std::ofstream(d / "fig5_step.png") << "earlier run";
  int rc = 0;
  {
    const FileSizeLimit limit(1000);
    rc = std::system(cmd.c_str());
  }
  EXPECT_NE(rc, 0);
  EXPECT_EQ(psmc::test::read_file(d / "fig5_step.png"), "earlier run");
  EXPECT_TRUE(temporaries(d).empty());
  fs::remove_all(d);
}

TEST(SafeOutputs, ForceCsvTimesKeepMicrosecondsOfLongRuns) {
  // t = n·T printed with 12 significant digits: 1234.567891 s stays distinct from its neighbours
  // (6 digits made every sample of a run's 1000 s–10000 s stretch read as whole tenths)
  psmc::ScenarioResult r;
  r.sim.trace.T = 1234.567891;
  r.sim.trace.q = Eigen::MatrixXd::Zero(3, 1);
  const auto path = std::filesystem::temp_directory_path() / ("psmc_force_t_" + std::to_string(getpid()) + ".csv");
  psmc::io::write_force_csv(path.string(), r);
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "t\n0\n1234.567891\n2469.135782\n");
  std::filesystem::remove(path);
}
