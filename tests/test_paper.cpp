// `psmc paper` end to end (docs/paper.md): the CLI runs into a fresh temporary directory and the
// files it must write are checked: nine CSV logs with the specified header, metrics.json with
// every key finite for every run, report.md with a verdict per claim, and the figures when
// /usr/bin/python3 has matplotlib. Plus the library side: the run list and the extras.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "psmc/experiments/paper.hpp"
#include "test_files.hpp"
#include "tolerances.hpp"

namespace fs = std::filesystem;

namespace {

std::string first_line(const fs::path& p) {
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);
  return line;
}

// `psmc paper --out DIR` once for every test of this file: under ctest the fixture
// PaperEndToEnd.RunOnce (tests/run_paper_once.cmake) has run it into $PSMC_PAPER_E2E_DIR;
// run directly, the suite runs it itself into a temporary directory.
class PaperEndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (const char* e2e = std::getenv("PSMC_PAPER_E2E_DIR")) {
      const fs::path d(e2e);
      dir_ = new fs::path(d / "out");
      owned_ = false;
      // the exit code; anything else ("Child aborted", no file) counts as a failure
      const std::string st = fs::exists(d / "status.txt") ? psmc::test::read_file(d / "status.txt") : "";
      status_ = !st.empty() && st.find_first_not_of("0123456789") == std::string::npos ? std::atoi(st.c_str()) : -1;
      stdout_ = new std::string(psmc::test::read_file(d / "stdout.txt"));
      return;
    }
    char templ[] = "/tmp/psmc_paper_test_XXXXXX";
    const char* d = mkdtemp(templ);
    ASSERT_NE(d, nullptr);
    dir_ = new fs::path(fs::path(d) / "out");
    owned_ = true;
    const std::string cmd = std::string(PSMC_CLI) + " paper --out '" + dir_->string() + "' > '" + d + "/stdout.txt' 2> '" +
                            d + "/stderr.txt'";
    status_ = std::system(cmd.c_str());
    stdout_ = new std::string(psmc::test::read_file(fs::path(d) / "stdout.txt"));
  }
  static void TearDownTestSuite() {
    if (dir_ && owned_) fs::remove_all(dir_->parent_path());
    delete dir_;
    delete stdout_;
    dir_ = nullptr;
    stdout_ = nullptr;
  }
  static fs::path* dir_;
  static std::string* stdout_;
  static int status_;
  static bool owned_;
};
bool PaperEndToEnd::owned_ = false;
fs::path* PaperEndToEnd::dir_ = nullptr;
std::string* PaperEndToEnd::stdout_ = nullptr;
int PaperEndToEnd::status_ = -1;

const std::vector<std::string> kRuns = {"step_pd",   "step_psmc_lambda0.1", "step_psmc_lambda0.5",
                                        "step_psmc_lambda1", "step_tomei", "sine_pd",
                                        "sine_psmc_lambda0.1", "sine_psmc_lambda0.5", "sine_tomei"};

// The text of the JSON object that follows "\"NAME\": {" up to the next run (or the end).
std::string run_object(const std::string& json, const std::string& name) {
  const std::size_t a = json.find("\"" + name + "\": {");
  if (a == std::string::npos) return "";
  std::size_t b = std::string::npos;
  for (const std::string& other : kRuns) {
    if (other == name) continue;
    const std::size_t o = json.find("\"" + other + "\": {", a + 1);
    if (o != std::string::npos && o < b) b = o;
  }
  return json.substr(a, b == std::string::npos ? std::string::npos : b - a);
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + what.size())) ++n;
  return n;
}

bool python_has_matplotlib() { return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0; }

}  // namespace

TEST_F(PaperEndToEnd, ExitsCleanlyAndPrintsTheSummary) {
  ASSERT_EQ(status_, 0) << "psmc paper failed; stdout:\n" << *stdout_;
  for (const std::string& r : kRuns) EXPECT_NE(stdout_->find(r), std::string::npos) << r << " missing from the summary";
  for (int c = 1; c <= 5; ++c) EXPECT_NE(stdout_->find("  " + std::to_string(c) + ". "), std::string::npos) << "claim " << c;
}

TEST_F(PaperEndToEnd, WritesNineCsvLogsWithTheSpecifiedHeader) {
  ASSERT_EQ(status_, 0);
  std::string header = "t";
  for (int i = 1; i <= 4; ++i)
    for (const char* s : {"qd", "q", "dq", "theta", "dtheta", "qbar", "p", "tau_r", "tau_t", "tau_m", "tau_m_cmd"})
      header += "," + std::string(s) + std::to_string(i);
  int csvs = 0;
  for (const auto& e : fs::directory_iterator(*dir_)) csvs += e.path().extension() == ".csv";
  EXPECT_EQ(csvs, 9);
  for (const std::string& r : kRuns) {
    const fs::path p = *dir_ / (r + ".csv");
    ASSERT_TRUE(fs::exists(p)) << p;
    EXPECT_EQ(first_line(p), header) << p;
    // 3 s or 5 s at 1 ms, every sample logged, plus the header
    const long lines = static_cast<long>(count(psmc::test::read_file(p), "\n"));
    EXPECT_EQ(lines, (r.rfind("step", 0) == 0 ? 3001 : 5001) + 1) << p;
  }
}

TEST_F(PaperEndToEnd, MetricsJsonHasEveryKeyFiniteForEveryRun) {
  ASSERT_EQ(status_, 0);
  const std::string json = psmc::test::read_file(*dir_ / "metrics.json");
  ASSERT_FALSE(json.empty());
  for (const char* bad : {"nan", "NaN", "inf", "Infinity"}) EXPECT_EQ(json.find(bad), std::string::npos) << bad;
  for (const std::string& r : kRuns) {
    const std::string obj = run_object(json, r);
    ASSERT_FALSE(obj.empty()) << r << " missing from metrics.json";
    for (const char* key : {"\"overshoot_pct\"", "\"rise_time_s\"", "\"settling_time_s\"", "\"rms_error_rad\"",
                            "\"peak_tau_m\"", "\"peak_dtau_m\"", "\"peak_dq_after_event\"",
                            "\"dq_sign_changes_after_event\""})
      EXPECT_EQ(count(obj, key), 4u) << r << " " << key;
    EXPECT_EQ(count(obj, "\"nr_iterations_max\""), 1u) << r;
    // every paper run is a result: no fault, no divergence (psmc paper exits 4 otherwise)
    EXPECT_EQ(count(obj, "\"status\": \"ok\""), 1u) << r;
    EXPECT_EQ(count(obj, "\"divergence_time_s\": null"), 1u) << r;
    EXPECT_EQ(count(obj, "\"wall_time_s\""), 1u) << r;
    // metrics every run has on every joint are numbers, never null
    for (const char* key : {"\"rms_error_rad\": ", "\"peak_tau_m\": ", "\"peak_dtau_m\": "}) {
      for (std::size_t p = obj.find(key); p != std::string::npos; p = obj.find(key, p + 1)) {
        const double v = std::strtod(obj.c_str() + p + std::string(key).size(), nullptr);
        EXPECT_TRUE(std::isfinite(v) && v >= 0.0) << r << " " << key << " " << v;
      }
    }
  }
  // the step has a jump on every joint: no null rise time for PD
  EXPECT_EQ(count(run_object(json, "step_pd"), "\"rise_time_s\": null"), 0u);
}

TEST_F(PaperEndToEnd, ReportHasTablesVerdictsAndFigures) {
  ASSERT_EQ(status_, 0);
  const std::string md = psmc::test::read_file(*dir_ / "report.md");
  ASSERT_FALSE(md.empty());
  for (int c = 1; c <= 5; ++c) EXPECT_NE(md.find("### Claim " + std::to_string(c) + ": "), std::string::npos) << c;
  for (const std::string& r : kRuns) EXPECT_NE(md.find("`" + r + "`"), std::string::npos) << r;
  EXPECT_NE(md.find("property (v)"), std::string::npos);
  EXPECT_EQ(md.find("nan"), std::string::npos);
  if (!python_has_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 has no matplotlib: figures not checked";
  for (const char* f : {"fig5_step", "fig6_positions", "fig7_velocities", "fig8_torques"}) {
    for (const char* ext : {".png", ".svg"}) {
      const fs::path p = *dir_ / (std::string(f) + ext);
      ASSERT_TRUE(fs::exists(p)) << p;
      EXPECT_GT(fs::file_size(p), 10000u) << p;
    }
    EXPECT_NE(md.find(std::string("](") + f + ".png)"), std::string::npos) << f << " not embedded";
  }
  // PNG signature
  const std::string png = psmc::test::read_file(*dir_ / "fig5_step.png");
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST(PaperRuns, NamesAndOverridesMatchTheIssue) {
  const auto& runs = psmc::paper_runs();
  ASSERT_EQ(runs.size(), kRuns.size());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(runs[i].name, kRuns[i]);
    const auto& o = runs[i].overrides;
    EXPECT_EQ(o.front(), "name=" + kRuns[i]);
  }
  EXPECT_EQ(runs[2].overrides.back(), "controller.lambda=0.5");
  EXPECT_EQ(runs[3].overrides.back(), "controller.lambda=1");
  EXPECT_EQ(runs[0].overrides.back(), "controller.kind=pd");
  EXPECT_EQ(runs[2].label, "PSMC λ=0.5");
  EXPECT_EQ(runs[0].label, "PD");
  EXPECT_EQ(runs[4].label, "Tomei");
  EXPECT_EQ(runs[5].scenario, "sine.yaml");
  EXPECT_EQ(runs[5].experiment, "sine");
}

TEST(PaperExtras, CountsErrorCrossingsAndTorqueVariation) {
  // a hand-made trace: step of J = 1 at sample 2, the link overshoots once and settles
  psmc::SampleTrace tr;
  tr.T = 0.1;
  tr.resize(8, 1);
  const double q[] = {0.0, 0.0, 0.5, 1.2, 0.9, 1.1, 1.0, 1.0};
  const double tau[] = {0.0, 0.0, 2.0, -1.0, 0.5, 0.0, 0.0, 0.0};
  for (int n = 0; n < 8; ++n) {
    tr.q_d(n, 0) = n >= 2 ? 1.0 : 0.0;
    tr.q(n, 0) = q[n];
    tr.tau_m(n, 0) = tau[n];
  }
  psmc::MetricsSpec spec;
  spec.event_time = 0.2;
  spec.window = 10.0;
  spec.jump = Eigen::VectorXd::Constant(1, 1.0);
  const auto ex = psmc::paper_extras(tr, spec);
  ASSERT_EQ(ex.size(), 1u);
  // e = 0.5, −0.2, 0.1, −0.1 outside the 0.02 band: three sign changes
  ASSERT_TRUE(ex[0].error_crossings.has_value());
  EXPECT_EQ(*ex[0].error_crossings, 3);
  EXPECT_NEAR(ex[0].tau_m_variation_after_event, 2.0 + 3.0 + 1.5 + 0.5, psmc::tol::metrics_exact);
  EXPECT_NEAR(ex[0].rms_error_before_event, 0.0, psmc::tol::few_ulps);
  // no jump: no crossings
  spec.jump(0) = 0.0;
  EXPECT_FALSE(psmc::paper_extras(tr, spec)[0].error_crossings.has_value());
}
