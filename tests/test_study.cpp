// Studies (docs/studies.md): the study file's errors named, per-run seeds independent of the
// order, perturbation draws within ±r, results.csv byte-identical for 1 and 2 threads, resume
// keeps finished runs, another study into the same directory refused without --force.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/errors.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/study.hpp"
#include "psmc/io/robot_files.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;
namespace fs = std::filesystem;

const std::string kStep = std::string(PSMC_SOURCE_DIR) + "/scenarios/step.yaml";

// This binary's directory under the system's temporary one, removed when the binary ends.
const fs::path& test_root() {
  static const struct Root {
    fs::path path = fs::temp_directory_path() / ("psmc_test_study_" + std::to_string(getpid()));
    ~Root() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  } root;
  return root.path;
}

// A fresh directory under test_root().
std::string fresh_dir(const std::string& name) {
  const fs::path d = test_root() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Six runs of 0.3 s: PSMC and PD × three plant draws.
const std::string kSmallStudy = "name: small\nscenario: " + kStep +
                                "\nset: {duration: 0.3}\n"
                                "grid:\n  controller.kind: [psmc, pd]\n"
                                "monte_carlo:\n  draws: 3\n  seed: 7\n  plant_model:\n"
                                "    B: {relative: 0.2}\n    link_mass: {relative: 0.2}\n";

void expect_rejected(const std::string& text, std::initializer_list<const char*> needles) {
  try {
    parse_study(text, "bad_study.yaml", "");
    FAIL() << "accepted:\n" << text;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad_study.yaml"), std::string::npos) << msg;
    for (const char* n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "missing '" << n << "' in: " << msg;
  }
}

TEST(Study, BadStudyFilesNameTheKey) {
  const std::string sc = "scenario: " + kStep + "\n";
  expect_rejected("grid: {controller.kind: [pd]}\n", {"scenario", "missing"});
  expect_rejected("scenario: /nonexistent/s.yaml\n", {"scenario", "file not found"});
  expect_rejected(sc + "frobnicate: 1\n", {"frobnicate", "unknown key"});
  expect_rejected(sc + "grid: {controller.kind: pd}\n", {"grid.controller.kind", "non-empty list"});
  expect_rejected(sc + "grid: {controller.kind: []}\n", {"grid.controller.kind", "non-empty list"});
  expect_rejected(sc + "grid: {controler.kind: [pd]}\n", {"controler.kind", "not a scenario key"});
  expect_rejected(sc + "set: {durration: 1}\n", {"durration", "not a scenario key"});
  expect_rejected(sc + "monte_carlo: {draws: 0, plant_model: {B: {relative: 0.1}}}\n", {"monte_carlo.draws", ">= 1"});
  expect_rejected(sc + "monte_carlo: {draws: 2}\n", {"monte_carlo", "plant_model"});
  expect_rejected(sc + "monte_carlo: {draws: 2, seed: -1, plant_model: {B: {relative: 0.1}}}\n", {"monte_carlo.seed"});
  expect_rejected(sc + "monte_carlo: {draws: 2, plant_model: {B: {relative: -0.1}}}\n",
                  {"monte_carlo.plant_model.B.relative", ">= 0"});
  expect_rejected(sc + "monte_carlo: {draws: 2, plant_model: {B: {relative: 0.1, distribution: gauss}}}\n",
                  {"monte_carlo.plant_model.B.distribution", "uniform or normal"});
  expect_rejected(sc + "monte_carlo: {draws: 2, plant_model: {urdf: {relative: 0.1}}}\n",
                  {"monte_carlo.plant_model", "urdf"});
  expect_rejected(sc + "monte_carlo: {draws: 2, plant_model: {B: 0.1}}\n", {"monte_carlo.plant_model.B", "mapping"});
}

TEST(Study, RunsAndSeedsDependOnTheIndexOnly) {
  const Study st = parse_study(kSmallStudy, "small.yaml", "");
  ASSERT_EQ(st.points(), 2);
  ASSERT_EQ(st.runs(), 6);
  EXPECT_EQ(run_seed(7, 3), splitmix64(7 ^ 3));
  EXPECT_NE(run_seed(7, 3), run_seed(7, 4));
  EXPECT_NE(run_seed(7, 3), run_seed(8, 3));
  // forwards and backwards: the same runs
  std::vector<StudyRun> fwd, bwd(6);
  for (long r = 0; r < 6; ++r) fwd.push_back(study_run(st, r, 4));
  for (long r = 5; r >= 0; --r) bwd[static_cast<std::size_t>(r)] = study_run(st, r, 4);
  for (std::size_t r = 0; r < 6; ++r) {
    EXPECT_EQ(fwd[r].factors, bwd[r].factors);
    EXPECT_EQ(fwd[r].overrides, bwd[r].overrides);
  }
  EXPECT_EQ(fwd[4].point, 1);
  EXPECT_EQ(fwd[4].draw, 1);
  EXPECT_EQ(fwd[4].axis_values, std::vector<std::string>{"pd"});
  EXPECT_EQ(fwd[1].axis_values, std::vector<std::string>{"psmc"});
  EXPECT_NE(fwd[0].factors, fwd[1].factors);
  // the overrides: the sets, the axis, then the factors at 17 digits (they read back exactly)
  ASSERT_EQ(fwd[2].overrides.size(), 4u);
  EXPECT_EQ(fwd[2].overrides[0], "duration=0.3");
  EXPECT_EQ(fwd[2].overrides[1], "controller.kind=psmc");
  const std::string& b = fwd[2].overrides[2];
  ASSERT_EQ(b.rfind("plant_model.B={scale: [", 0), 0u) << b;
  EXPECT_EQ(std::stod(b.substr(b.find('[') + 1)), fwd[2].factors(0, 0));
}

TEST(Study, PerturbationDrawsWithinTheirRange) {
  const Study st = parse_study("scenario: " + kStep +
                                   "\nmonte_carlo:\n  draws: 500\n  seed: 3\n  plant_model:\n"
                                   "    link_inertia: {relative: 0.2}\n    K_t: {relative: 0.1, distribution: normal}\n",
                               "mc.yaml", "");
  double lo = 2, hi = 0, sum = 0, sum2 = 0;
  const long n = st.runs();
  for (long r = 0; r < n; ++r) {
    const StudyRun run = study_run(st, r, 4);
    ASSERT_EQ(run.factors.rows(), 2);
    lo = std::min(lo, run.factors.row(0).minCoeff());
    hi = std::max(hi, run.factors.row(0).maxCoeff());
    sum += run.factors.row(1).sum();
    sum2 += (run.factors.row(1).array() - 1.0).square().sum();
  }
  // uniform within ±20 % and filling it
  EXPECT_GE(lo, 0.8);
  EXPECT_LE(hi, 1.2);
  EXPECT_LT(lo, 0.81);
  EXPECT_GT(hi, 1.19);
  // normal with σ = 0.1: mean 1 and σ within a few standard errors (2000 values)
  const double m = sum / (4.0 * static_cast<double>(n)), sd = std::sqrt(sum2 / (4.0 * static_cast<double>(n)));
  EXPECT_NEAR(m, 1.0, 0.01);
  EXPECT_NEAR(sd, 0.1, 0.01);
}

TEST(Study, ResultsAreTheSameOnOneAndTwoThreadsAndResume) {
  const Study st = parse_study(kSmallStudy, "small.yaml", "");
  const std::string d1 = fresh_dir("j1"), d2 = fresh_dir("j2");
  StudyOptions o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  const StudySummary s1 = run_study(st, d1, o1);
  const StudySummary s2 = run_study(st, d2, o2);
  EXPECT_EQ(s1.runs, 6);
  EXPECT_EQ(s1.ok, 6);
  EXPECT_EQ(s2.ok, 6);
  const std::string csv = read(d1 + "/results.csv");
  EXPECT_EQ(csv, read(d2 + "/results.csv"));
  // the header and the rows in run order
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("run,point,draw,status,controller.kind,B_scale_1,B_scale_2,B_scale_3,B_scale_4,link_mass_scale_1", 0), 0u)
      << header;
  EXPECT_NE(header.find(",overshoot_pct_1,overshoot_pct_2,"), std::string::npos);
  for (int r = 0; r < 6; ++r) {
    ASSERT_TRUE(std::getline(in, line));
    EXPECT_EQ(line.rfind(std::to_string(r) + "," + std::to_string(r / 3) + "," + std::to_string(r % 3) + ",ok," +
                             (r < 3 ? "psmc" : "pd") + ",", 0), 0u) << line;
  }
  EXPECT_FALSE(std::getline(in, line));
  EXPECT_NE(read(d1 + "/study.json").find("\"overhead_fraction\""), std::string::npos);

  // resume: a recorded run is kept as it is (marked here), a missing one is run again
  const std::string row1 = read(d1 + "/runs/00001.csv");
  ASSERT_FALSE(row1.empty());
  std::string tampered = row1;
  tampered.replace(tampered.find(",ok,"), 4, ",ok ,");  // a visible mark in the status field
  { std::ofstream(d1 + "/runs/00001.csv", std::ios::binary) << tampered; }
  fs::remove(d1 + "/runs/00004.csv");
  fs::remove(d1 + "/results.csv");
  const StudySummary s3 = run_study(st, d1, o2);
  EXPECT_EQ(s3.reused, 5);
  const std::string csv3 = read(d1 + "/results.csv");
  EXPECT_NE(csv3.find(tampered), std::string::npos);  // not run again
  EXPECT_EQ(read(d1 + "/runs/00004.csv"), read(d2 + "/runs/00004.csv"));  // run again, the same row

  // another study into the same directory: refused, and replaced with force
  const Study other = parse_study(kSmallStudy + "    K_t: {relative: 0.1}\n", "small.yaml", "");
  EXPECT_THROW(run_study(other, d1, o2), InputError);
  StudyOptions force = o2;
  force.force = true;
  const StudySummary s4 = run_study(other, d1, force);
  EXPECT_EQ(s4.reused, 0);
  EXPECT_NE(read(d1 + "/results.csv").find("K_t_scale_4"), std::string::npos);
  // a non-empty directory without a study
  const std::string d3 = fresh_dir("foreign");
  { std::ofstream(d3 + "/notes.txt") << "mine\n"; }
  EXPECT_THROW(run_study(st, d3, o2), InputError);
  EXPECT_TRUE(fs::exists(d3 + "/notes.txt"));
}

// The verdict of require_valid_model, or its message.
std::string verdict(const Model& m, const ScaledModelCheck* scaled) {
  try {
    require_valid_model(m, 4096, scaled);
    return "valid";
  } catch (const Error& e) {
    return e.what();
  }
}

TEST(Study, ScaledModelCheckKeepsTheSampledVerdict) {
  const Model base = io::load_default_robot();
  const ScaledModelCheck check(base);
  const double base_ratio = check_mass_matrix(base, 512).ratio_min;
  const double max_dgdq = check_uniqueness(base, 4096).max_dgdq_norm;
  std::uint64_t state = 99;
  auto factor = [&state](double r) { return 1.0 + r * (2.0 * static_cast<double>((state = splitmix64(state)) >> 11) * 0x1.0p-53 - 1.0); };
  int decided = 0, undecided = 0, invalid = 0;
  for (int n = 0; n < 12; ++n) {
    Model m = base;
    Eigen::VectorXd f(base.k), b(base.k);
    for (int i = 0; i < base.k; ++i) {
      f[i] = factor(0.5);
      b[i] = factor(0.5);
      m.links[static_cast<std::size_t>(i)].mass *= f[i];
      m.links[static_cast<std::size_t>(i)].inertia *= b[i];
      m.B[i] *= factor(0.2);
    }
    // K_t from well above the largest ‖∂g/∂q‖₂ to below it: the bound decides, cannot, or the model fails
    m.K_t = Eigen::VectorXd::Constant(base.k, max_dgdq * (2.5 - 0.2 * n));
    Eigen::VectorXd f_found, b_found;
    ASSERT_TRUE(check.factors(m, f_found, b_found));
    EXPECT_LT((f_found - f).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((b_found - b).cwiseAbs().maxCoeff(), 1e-14);
    // the bounds against the sampled checks themselves
    const MassMatrixReport mass = check_mass_matrix(m, 512);
    const double lo = std::min(f.minCoeff(), b.minCoeff()), hi = std::max(f.maxCoeff(), b.maxCoeff());
    EXPECT_GE(mass.ratio_min, lo / hi * base_ratio * (1.0 - tol::scaled_model_bound));
    EXPECT_TRUE(check.mass_matrix_ok(m));
    const UniquenessReport u = check_uniqueness(m, 4096);
    if (check.uniqueness_ok(m)) {
      EXPECT_TRUE(u.ok()) << "the bound passed a model the samples refuse, K_t = " << m.K_t[0];
      ++decided;
    } else {
      ++undecided;
    }
    // the same verdict and the same message with and without the bounds
    const std::string plain = verdict(m, nullptr);
    EXPECT_EQ(verdict(m, &check), plain);
    if (plain != "valid") ++invalid;
    EXPECT_EQ(plain == "valid", u.ok());
  }
  EXPECT_GT(decided, 0);
  EXPECT_GT(undecided, 0);
  EXPECT_GT(invalid, 0);
  // a moved centre of mass is no scaling: the sampled checks run
  Model moved = base;
  moved.links[1].com += Eigen::Vector3d(0.01, 0.0, 0.0);
  Eigen::VectorXd f, b;
  EXPECT_FALSE(check.factors(moved, f, b));
  EXPECT_FALSE(check.uniqueness_ok(moved));
  EXPECT_EQ(verdict(moved, &check), verdict(moved, nullptr));
  // one check per distinct base model
  EXPECT_EQ(scaled_model_check(base).get(), scaled_model_check(io::load_default_robot()).get());
  EXPECT_NE(scaled_model_check(base).get(), scaled_model_check(moved).get());
}

TEST(Study, RunScenarioIsWhatTheScenarioReaderReadsWithTheRunsOverrides) {
  // K_t normal with σ = 0.6: some draws break the uniqueness condition or make K_t negative (invalid)
  const Study st = parse_study("name: plan\nscenario: " + kStep +
                                   "\nset: {duration: 0.3, initial.q: [0.1, 0, 0, 0]}\n"
                                   "grid:\n  controller.kind: [psmc, pd]\n"
                                   "monte_carlo:\n  draws: 8\n  seed: 3\n  plant_model:\n"
                                   "    link_mass: {relative: 0.2}\n    link_inertia: {relative: 0.2}\n"
                                   "    B: {relative: 0.2}\n    K_t: {relative: 0.6, distribution: normal}\n",
                               "plan.yaml", "");
  const StudyPlan plan = plan_study(st, 1);
  int valid = 0, invalid = 0;
  for (long run = 0; run < st.runs(); ++run) {
    const StudyRun r = study_run(st, run, plan.k);
    std::string want, got;
    Scenario a, b;
    try {
      a = io::load_scenario(kStep, r.overrides);
      want = "valid";
    } catch (const InputError& e) {
      want = e.what();
    }
    try {
      b = study_scenario(plan, run);
      got = "valid";
    } catch (const InputError& e) {
      got = e.what();
    }
    EXPECT_EQ(got, want) << "run " << run;
    if (want != "valid") {
      ++invalid;
      continue;
    }
    ++valid;
    ASSERT_TRUE(a.plant_model && b.plant_model);
    const Model &pa = *a.plant_model, &pb = *b.plant_model;
    EXPECT_EQ(pa.K_t, pb.K_t);
    EXPECT_EQ(pa.B, pb.B);
    for (int i = 0; i < pa.k; ++i) {
      EXPECT_EQ(pa.links[static_cast<std::size_t>(i)].mass, pb.links[static_cast<std::size_t>(i)].mass);
      EXPECT_EQ(pa.links[static_cast<std::size_t>(i)].inertia, pb.links[static_cast<std::size_t>(i)].inertia);
    }
    EXPECT_EQ(a.x0, b.x0);
    EXPECT_EQ(a.controller.K_P, b.controller.K_P);
    EXPECT_EQ(a.model.K_t, b.model.K_t);  // the controller keeps the nominal model
  }
  EXPECT_GT(valid, 0);
  EXPECT_GT(invalid, 0);
}

TEST(Study, GuardRefusalIsARowAndBadPointsAreNamed) {
  // K_P far beyond the stable range on one grid point: that run is refused, the other runs
  const std::string dir = fresh_dir("guard");
  const Study st = parse_study("name: guard\nscenario: " + kStep +
                                   "\nset: {duration: 0.2, controller.kind: pd}\n"
                                   "grid:\n  controller.K_P: [100, 1.0e7]\n",
                               "guard.yaml", "");
  const StudySummary s = run_study(st, dir, {});
  EXPECT_EQ(s.ok, 1);
  EXPECT_EQ(s.refused, 1);
  EXPECT_NE(read(dir + "/results.csv").find("\n1,1,0,refused,1.0e7,"), std::string::npos) << read(dir + "/results.csv");
  // a value the scenario refuses: named with its grid point, before any run
  const Study bad = parse_study("scenario: " + kStep + "\ngrid:\n  controller.lambda: [0.1, -1]\n", "badpoint.yaml", "");
  try {
    run_study(bad, fresh_dir("badpoint"), {});
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("badpoint.yaml: grid point 1 (controller.lambda=-1)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("controller.lambda"), std::string::npos) << msg;
  }
}

TEST(Study, SweepCommandExitStatuses) {
  const std::string dir = fresh_dir("cli");
  { std::ofstream(dir + "/bad.yaml") << "scenario: nowhere.yaml\n"; }
  const std::string cli = PSMC_CLI;
  EXPECT_EQ(std::system((cli + " sweep " + dir + "/bad.yaml --out " + dir + "/o > " + dir + "/err.txt 2>&1").c_str()), 2 << 8);
  EXPECT_NE(read(dir + "/err.txt").find("bad.yaml: scenario: file not found"), std::string::npos) << read(dir + "/err.txt");
  { std::ofstream(dir + "/ok.yaml") << "scenario: " << kStep << "\nset: {duration: 0.2}\ngrid: {controller.lambda: [0.1, 0.5]}\n"; }
  EXPECT_EQ(std::system((cli + " sweep " + dir + "/ok.yaml --out " + dir + "/o -j 2 > /dev/null 2>&1").c_str()), 0);
  EXPECT_TRUE(fs::exists(dir + "/o/results.csv"));
  EXPECT_TRUE(fs::exists(dir + "/o/study.json"));
}

}  // namespace
