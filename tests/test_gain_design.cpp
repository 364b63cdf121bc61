// Gain design (docs/gain_design.md): compact4 keeps the paper's values; on other robots the
// designed loop is stable over the poses, with the ×2 / ×0.5 margin and ζ ≥ 0.5 checked again
// here with analyze_stability (the general linearisation, its own equilibrium solve), and a
// simulated 0.1 rad step on every joint settles without fault and overshoots ≤ 20 %.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/io/controller_params.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/analysis/stability.hpp"
#include "design_checks.hpp"
#include "random_chain.hpp"
#include "test_arms.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;
using test::analyze_at;
using test::expect_claims;
using test::expect_step_settles;
using test::times;

// compact4 with the heavier elbow motors of scenarios/stability_B0.3_*.yaml: not the built-in.
Model compact4_heavy_elbow() {
  Model m = io::load_default_robot();
  m.B << 0.6, 0.6, 0.3, 0.3;
  require_valid_model(m);
  return m;
}

TEST(GainDesign, Compact4KeepsThePaperValues) {
  const Model m = io::load_default_robot();
  EXPECT_TRUE(is_compact4(m));
  // the paper's values (Kashiri et al. 2014 §4.2, docs/model.md)
  for (double T : {1e-3, 5e-4}) {
    const ControllerParams p = default_params(m, T);
    EXPECT_EQ(p.T, T);
    EXPECT_EQ(p.kind, ControllerParams::Kind::psmc);
    const double K_P[] = {200, 200, 100, 100}, K_D[] = {50, 50, 20, 20}, D_a[] = {20, 20, 10, 10};
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(p.K_P[i], K_P[i]);
      EXPECT_EQ(p.K_D[i], K_D[i]);
      EXPECT_EQ(p.D_a[i], D_a[i]);
      EXPECT_EQ(p.K_I[i], 0.0);
      EXPECT_EQ(p.lambda[i], 0.1);
      EXPECT_EQ(p.Gamma[i], m.Gamma[i]);
    }
  }
  // a scenario without a controller section gets them too
  const Scenario sc = io::parse_scenario("duration: 0.1\n", "s.yaml", "");
  EXPECT_EQ(sc.controller.K_P, paper_params(m).K_P);
  EXPECT_EQ(sc.controller.D_a, paper_params(m).D_a);
  // any change of the robot makes it another robot
  Model other = m;
  other.B[2] = 0.3;
  EXPECT_FALSE(is_compact4(other));
  other = m;
  other.links[3].mass = 1.6;
  EXPECT_FALSE(is_compact4(other));
  other = m;
  other.q_max[0] = 3.0;
  EXPECT_FALSE(is_compact4(other));
  // the paper's values exist for its 4-joint arm only
  EXPECT_THROW(paper_params(test::ur5_like()), InputError);
}

TEST(GainDesign, PosesSpreadOverTheRangesAndIncludeTheGivenOnes) {
  const Model m = test::panda_like();
  const Eigen::VectorXd extra = Eigen::VectorXd::Constant(7, 10.0);
  const std::vector<Eigen::VectorXd> p = design_poses(m, 64, {extra});
  ASSERT_EQ(p.size(), 65u);
  for (const Eigen::VectorXd& q : p) {
    EXPECT_TRUE((q.array() >= m.q_min.array()).all() && (q.array() <= m.q_max.array()).all());
  }
  // the given pose, clamped to the ranges
  EXPECT_EQ(p.back(), m.q_max);
  // each joint's samples cover its range: every quarter of it holds a pose
  for (int j = 0; j < 7; ++j)
    for (int quarter = 0; quarter < 4; ++quarter) {
      const double lo = m.q_min[j] + quarter * (m.q_max[j] - m.q_min[j]) / 4, hi = lo + (m.q_max[j] - m.q_min[j]) / 4;
      EXPECT_TRUE(std::any_of(p.begin(), p.end(), [&](const Eigen::VectorXd& q) { return q[j] >= lo && q[j] <= hi; }));
    }
}

// The design's claims on one arm: ok, ≥ 64 poses, the independent check at the worst pose and at
// every 8th design pose (the design itself checked all of them), every joint's step.
void expect_arm_meets_every_claim(const Model& m) {
  const auto t0 = std::chrono::steady_clock::now();
  const GainDesign d = design_gains(m, 1e-3);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: rho %.6f (x2 %.6f, x0.5 %.6f), min zeta %.3f, %zu poses, %.2f s\n", m.name.c_str(), d.spectral_radius,
              d.spectral_radius_high, d.spectral_radius_low, d.min_damping, d.poses.size(), s);
  for (const std::string& line : d.account) std::printf("  %s\n", line.c_str());
  ASSERT_TRUE(d.ok) << m.name;
  EXPECT_GE(d.poses.size(), 64u);
  EXPECT_LT(d.spectral_radius, 1.0);
  EXPECT_LT(d.spectral_radius_high, 1.0);
  EXPECT_LT(d.spectral_radius_low, 1.0);
  EXPECT_GE(d.min_damping, 0.5);
  std::vector<Eigen::VectorXd> poses = {d.worst_pose};
  for (std::size_t i = 0; i < d.poses.size(); i += 8) poses.push_back(d.poses[i]);
  expect_claims(m, d, poses);
  expect_step_settles(m, d);
}

// compact4 with heavier elbow motors (the paper's gains are unstable there at 1 ms), a 6-DOF arm
// of the UR5 class and a 7-DOF arm of the Panda class.
TEST(GainDesignArms, Compact4HeavyElbowMeetsEveryClaim) {
  const Model m = compact4_heavy_elbow();
  expect_arm_meets_every_claim(m);
  // default_params of a robot that is not compact4 is the design (one design path for every robot)
  const ControllerParams p = default_params(m);
  const GainDesign d = design_gains(m, 1e-3);
  EXPECT_EQ(p.K_P, d.params.K_P);
  EXPECT_EQ(p.K_D, d.params.K_D);
  EXPECT_EQ(p.D_a, d.params.D_a);
  EXPECT_EQ(p.lambda, d.params.lambda);
  EXPECT_EQ(p.lq.mu, d.params.lq.mu);
}
TEST(GainDesignArms, Ur5LikeMeetsEveryClaim) { expect_arm_meets_every_claim(test::ur5_like()); }
TEST(GainDesignArms, PandaLikeMeetsEveryClaim) { expect_arm_meets_every_claim(test::panda_like()); }

// The fallback to the passive torque loop (K_T = 0) when eq. (31) misses its targets. Eq. (31)
// is made to miss by construction: LQ weights with R = 1e-12 give torque-loop gains that no
// sampled loop survives (ρ ≈ 2·10⁴), while the passive loop does not use them. (Chains on which
// eq. (31) misses with its own weights, e.g. random6_1019 at 2 ms, sit at ρ within 10⁻³ of 1:
// whether they miss depends on the build's round-off, docs/gain_design.md.) The passive design of
// this chain meets every target with margin in the GCC Release and the clang sanitizer builds,
// and its YAML block reads back as the same controller.
TEST(GainDesign, FallsBackToThePassiveLoopWhereEq31MissesItsTargets) {
  const Model m = test::random_chain(3, 1044, test::ActuatorDraw::wide);
  GainDesignOptions opt;
  opt.lq.r = 1e-12;
  const GainDesign d = design_gains(m, 2e-3, opt);
  for (const std::string& line : d.account) std::printf("  %s\n", line.c_str());
  ASSERT_TRUE(d.ok);
  EXPECT_EQ(d.params.torque_loop, ControllerParams::TorqueLoop::passive);
  ASSERT_EQ(d.params.K_T.size(), 3);
  EXPECT_EQ(d.params.K_T, Eigen::VectorXd::Zero(3));
  EXPECT_TRUE(std::any_of(d.account.begin(), d.account.end(),
                          [](const std::string& l) { return l.find("designed on the passive torque loop") != std::string::npos; }));
  expect_claims(m, d, {d.worst_pose, d.poses.front()});
  expect_step_settles(m, d);
  // without the fallback the same design misses (eq. 31 alone)
  GainDesignOptions no_fallback = opt;
  no_fallback.passive_fallback = false;
  const GainDesign f = design_gains(m, 2e-3, no_fallback);
  EXPECT_FALSE(f.ok);
  EXPECT_EQ(f.params.torque_loop, ControllerParams::TorqueLoop::fl_lq);
  EXPECT_GT(f.spectral_radius, 10.0);
  // the tune output's controller block reads back as the designed controller
  const ControllerParams back = io::parse_controller_params(
      io::load_yaml_string(io::controller_params_yaml(d.params), "tune.yaml")["controller"], m, ControllerParams{});
  EXPECT_EQ(back.torque_loop, ControllerParams::TorqueLoop::passive);
  EXPECT_EQ(back.K_T, d.params.K_T);
  EXPECT_EQ(back.K_P, d.params.K_P);
}

TEST(GainDesign, ScenarioUsesItsTAndKeepsExplicitGains) {
  const std::string robot = "model: {B: [0.6, 0.6, 0.3, 0.3]}\n";
  // not compact4: the defaults are designed at the scenario's T, and a design that misses its
  // targets is refused naming the file (never the paper's gains scaled, never silently)
  for (const std::string& ctrl : {std::string("controller: {T: 0.0005}\n"), std::string(""), std::string("controller: {K_P: 150}\n")}) {
    try {
      const Scenario a = io::parse_scenario(robot + ctrl + "duration: 0.1\n", "a.yaml", "");
      // if the design met its targets, the designed gains are stable at the initial pose (a K_P
      // of the user's with designed K_D, D_a, λ need not be: the guard before a run checks that)
      if (ctrl.find("K_P") == std::string::npos) {
        EXPECT_LT(analyze_at(a.model, a.controller, a.x0.head(4)).sampled.spectral_radius, 1.0);
      }
      if (ctrl.find("0.0005") != std::string::npos) {
        EXPECT_EQ(a.controller.T, 5e-4);
      }
      if (ctrl.find("K_P") != std::string::npos) {
        EXPECT_EQ(a.controller.K_P, Eigen::VectorXd::Constant(4, 150.0));
      }
    } catch (const DesignError& err) {
      EXPECT_NE(std::string(err.what()).find("a.yaml"), std::string::npos) << err.what();
      EXPECT_NE(std::string(err.what()).find("missed its targets"), std::string::npos) << err.what();
      if (ctrl.find("0.0005") != std::string::npos) {
        EXPECT_NE(std::string(err.what()).find("T = 0.0005"), std::string::npos) << err.what();
      }
    }
  }
  // explicit gains are kept and no design runs
  const Scenario c = io::parse_scenario(robot + "controller: {K_P: 150, K_D: 30, D_a: 5, lambda: 0.2}\nduration: 0.1\n",
                                        "c.yaml", "");
  EXPECT_EQ(c.controller.K_P, Eigen::VectorXd::Constant(4, 150.0));
  EXPECT_EQ(c.controller.K_D, Eigen::VectorXd::Constant(4, 30.0));
  EXPECT_EQ(c.controller.D_a, Eigen::VectorXd::Constant(4, 5.0));
  EXPECT_EQ(c.controller.lambda, Eigen::VectorXd::Constant(4, 0.2));
  EXPECT_EQ(c.controller.K_I, Eigen::VectorXd::Zero(4));
  // the shipped stability_B0.3 scenarios keep the paper's gains
  for (const char* f : {"/scenarios/stability_B0.3_T1ms.yaml", "/scenarios/stability_B0.3_T0.5ms.yaml"}) {
    const Scenario sb = io::load_scenario(std::string(PSMC_SOURCE_DIR) + f);
    EXPECT_FALSE(is_compact4(sb.model));
    EXPECT_EQ(sb.controller.K_P, paper_params(io::load_default_robot()).K_P);
    EXPECT_EQ(sb.controller.K_D, paper_params(io::load_default_robot()).K_D);
    EXPECT_EQ(sb.controller.D_a, paper_params(io::load_default_robot()).D_a);
  }
  // a bad T names the file and the key
  try {
    io::parse_scenario(robot + "controller: {T: -1}\nduration: 0.1\n", "bad.yaml", "");
    FAIL();
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("bad.yaml"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("controller.T"), std::string::npos) << err.what();
  }
}

// The design's own verification agrees with analyze_stability (its general linearisation and
// Gauss–Newton equilibrium) on the figures it reports: ρ at ×1, ×2, ×0.5 at the worst pose.
TEST(GainDesign, VerificationAgreesWithAnalyzeStability) {
  const Model m = compact4_heavy_elbow();
  GainDesignOptions opt;
  opt.poses = 8;
  GainDesign g;
  const ControllerParams p = paper_params(io::load_default_robot());
  const std::vector<Eigen::VectorXd> poses = design_poses(m, opt.poses);
  check_gains(m, p, poses, opt, g);
  double rho = 0, hi = 0, lo = 0;
  for (const Eigen::VectorXd& q : poses) {
    rho = std::max(rho, analyze_at(m, p, q).sampled.spectral_radius);
    hi = std::max(hi, analyze_at(m, times(p, 2.0), q).sampled.spectral_radius);
    lo = std::max(lo, analyze_at(m, times(p, 0.5), q).sampled.spectral_radius);
  }
  EXPECT_NEAR(g.spectral_radius, rho, tol::gain_design_rho);
  EXPECT_NEAR(g.spectral_radius_high, hi, tol::gain_design_rho);
  EXPECT_NEAR(g.spectral_radius_low, lo, tol::gain_design_rho);
  // the paper's gains on the heavier elbow motors are unstable at 1 ms (docs/stability.md)
  EXPECT_GT(g.spectral_radius, 1.0);
}

// The verification runs its poses on several threads; every pose's check is a pure function of
// the gains, so one thread and three give the same design to the last bit.
TEST(GainDesign, ThreadsDoNotChangeTheDesign) {
  const Model m = compact4_heavy_elbow();
  GainDesignOptions one, three;
  one.poses = three.poses = 8;
  one.threads = 1;
  three.threads = 3;
  const GainDesign a = design_gains(m, 1e-3, one), b = design_gains(m, 1e-3, three);
  EXPECT_EQ(a.params.K_P, b.params.K_P);
  EXPECT_EQ(a.params.K_D, b.params.K_D);
  EXPECT_EQ(a.params.D_a, b.params.D_a);
  EXPECT_EQ(a.params.lambda, b.params.lambda);
  EXPECT_EQ(a.params.lq.mu, b.params.lq.mu);
  EXPECT_EQ(a.spectral_radius, b.spectral_radius);
  EXPECT_EQ(a.spectral_radius_high, b.spectral_radius_high);
  EXPECT_EQ(a.spectral_radius_low, b.spectral_radius_low);
  EXPECT_EQ(a.min_damping, b.min_damping);
  EXPECT_EQ(a.ok, b.ok);
}

// `psmc tune --out` writes a `controller:` block: it loads as a scenario's controller and as a
// parameter file, giving the doubles back exactly. The CLI exits 0 and writes it when the design
// meets its targets, 2 with the account otherwise.
TEST(GainDesign, TuneOutputRoundTripsIntoAScenario) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("psmc_tune_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string urdf = std::string(PSMC_SOURCE_DIR) + "/models/compact4.urdf";
  const std::string act = (dir / "act.yaml").string();
  {
    // compact4's chain with other actuators
    std::ofstream f(act);
    f << "actuators:\n";
    for (const char* j : {"shoulder_flexion", "shoulder_abduction", "upper_arm_rotation", "elbow_flexion"})
      f << "  - {joint: " << j << ", K_t: 400, D_t: 2.0, B: 0.02, D_m: 0.5, torque_limit: 20}\n";
  }
  const Model m = io::load_robot(urdf, act);
  GainDesignOptions opt;
  opt.poses = 16;
  const GainDesign d = design_gains(m, 1e-3, opt);
  // the writer: every key, 17 digits
  ControllerParams p = d.params;
  p.K_I.setConstant(0.125);
  p.lq.mu = 2.5;
  const std::string block = io::controller_params_yaml(p, {"a comment"});
  const Scenario sc = io::parse_scenario("model: {urdf: " + urdf + ", actuators: " + act + "}\nduration: 0.1\n" + block,
                                         "tuned.yaml", "");
  EXPECT_EQ(sc.controller.K_P, p.K_P);
  EXPECT_EQ(sc.controller.K_D, p.K_D);
  EXPECT_EQ(sc.controller.K_I, p.K_I);
  EXPECT_EQ(sc.controller.D_a, p.D_a);
  EXPECT_EQ(sc.controller.lambda, p.lambda);
  EXPECT_EQ(sc.controller.Gamma, p.Gamma);
  EXPECT_EQ(sc.controller.T, 1e-3);
  EXPECT_EQ(sc.controller.lq.mu, 2.5);
  const std::string file = (dir / "p.yaml").string();
  std::ofstream(file) << block;
  EXPECT_EQ(io::load_controller_params(file, m).K_P, p.K_P);
  // the command
  const std::string cli = PSMC_CLI;
  const std::string out = (dir / "gains.yaml").string();
  const int rc = std::system((cli + " tune --poses 16 --urdf " + urdf + " --actuators " + act + " --out " + out + " > " +
                              (dir / "log.txt").string() + " 2>&1").c_str());
  std::ifstream log(dir / "log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("worst spectral radius over the poses"), std::string::npos) << text;
  if (d.ok) {
    ASSERT_EQ(WEXITSTATUS(rc), 0) << text;
    EXPECT_EQ(io::load_controller_params(out, m).K_P, d.params.K_P);
  } else {
    EXPECT_EQ(WEXITSTATUS(rc), 2) << text;
    EXPECT_NE(text.find("missed its targets"), std::string::npos) << text;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  // bad input exits 2 with a message
  EXPECT_EQ(WEXITSTATUS(std::system((cli + " tune --T -1 > /dev/null 2>&1").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((cli + " tune --urdf " + urdf + " > /dev/null 2>&1").c_str())), 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
