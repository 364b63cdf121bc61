// The automatic RK4 sub-steps of a Monte Carlo study's perturbed plants decided by bounds
// (ScaledSubsteps, sim/plant.hpp; docs/studies.md, "Per-run overhead"): always the count of
// auto_substeps itself, the generic computation (find_fastest_mode at every pose) being the
// oracle, on scaled, marginal and random perturbed models; and mostly without the eigenvalue
// problems.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/study.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/plant.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;

const std::string kModels = std::string(PSMC_SOURCE_DIR) + "/models";

Model robot(const std::string& name) { return io::load_robot(kModels + "/" + name + ".urdf", kModels + "/" + name + ".yaml"); }

// A uniform number in [1 − r, 1 + r] (splitmix64, so the same draws on every platform).
struct Factor {
  std::uint64_t state;
  double operator()(double r) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return 1.0 + r * (2.0 * static_cast<double>(z >> 11) * 0x1.0p-53 - 1.0);
  }
};

// The base model with link masses and inertias scaled by up to ±rl, B, D_t, D_m by ±ra and K_t by ±rk.
Model perturbed(const Model& base, Factor& u, double rl, double ra, double rk) {
  Model m = base;
  for (int i = 0; i < base.k; ++i) {
    m.links[static_cast<std::size_t>(i)].mass *= u(rl);
    m.links[static_cast<std::size_t>(i)].inertia *= u(rl);
    m.B[i] *= u(ra);
    m.D_t[i] *= u(ra);
    m.D_m[i] *= u(ra);
    m.K_t[i] *= u(rk);
  }
  return m;
}

// The periods that put the model's fastest |Im s| and |s| on a sub-step boundary: T with
// |Im s| T / 0.1 or |s| T / 1 equal to n (to round-off), and a relative hair either side.
std::vector<double> marginal_periods(const Model& m) {
  const FastestMode fm = find_fastest_mode(m, 64, false);
  std::vector<double> T;
  for (int n : {1, 2, 3, 5})
    for (double e : {0.0, 1e-15, -1e-15, 1e-9, -1e-9, 1e-6, -1e-6}) {
      T.push_back(kRk4MaxFrequencyStep * n / fm.frequency * (1.0 + e));
      T.push_back(kRk4MaxRateStep * n / fm.rate * (1.0 + e));
    }
  return T;
}

struct Tally {
  long cases = 0, solved = 0, full = 0;
};

// substeps() against auto_substeps for m at every T, counting the eigenvalue problems.
void expect_same(const ScaledSubsteps& s, const Model& m, const std::vector<double>& periods, Tally& t, const std::string& what) {
  for (double T : periods) {
    ScaledSubsteps::Stats st;
    const int got = s.substeps(m, T, &st);
    const int want = auto_substeps(m, T);
    EXPECT_EQ(got, want) << what << " at T = " << T;
    ++t.cases;
    t.solved += st.solved;
    t.full += st.full ? 1 : 0;
  }
}

TEST(ScaledSubsteps, TheSameCountAsAutoSubstepsOnPerturbedShippedArms) {
  const std::vector<double> periods = {2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3};
  for (const char* name : {"compact4", "sea6", "sea7"}) {
    const Model base = robot(name);
    const ScaledSubsteps s(base);
    Factor u{std::hash<std::string>{}(name)};
    Tally t, marginal;
    // the base itself, the study's perturbation (±20 % links and B, ±10 % K_t) and wider ones
    expect_same(s, base, periods, t, std::string(name) + " base");
    expect_same(s, base, marginal_periods(base), marginal, std::string(name) + " base, marginal T");
    for (int d = 0; d < 40; ++d) {
      const double r = d < 20 ? 0.2 : 0.5;
      const Model m = perturbed(base, u, r, r, r / 2);
      expect_same(s, m, periods, t, std::string(name) + " draw " + std::to_string(d));
      // the draw's own boundaries: the bounds cannot decide there, the solved poses must
      if (d % 5 == 0) expect_same(s, m, marginal_periods(m), marginal, std::string(name) + " draw " + std::to_string(d) + ", marginal T");
    }
    EXPECT_EQ(t.full + marginal.full, 0) << name << ": every draw is a scaling of the base";
    // mostly decided by the bounds away from the boundaries: on average fewer than 8 of the 64
    // poses solved per count (the first one always; compact4 2.2, sea6 5.1, sea7 4.3 when written)
    EXPECT_LT(static_cast<double>(t.solved), 8.0 * static_cast<double>(t.cases)) << name << ": " << t.solved << " poses solved in " << t.cases << " counts";
    std::printf("%s: %ld counts, %.2f poses solved per count; at the draws' boundaries %ld counts, %.2f\n", name, t.cases,
                static_cast<double>(t.solved) / static_cast<double>(t.cases), marginal.cases,
                static_cast<double>(marginal.solved) / static_cast<double>(marginal.cases));
  }
}

TEST(ScaledSubsteps, TheSameCountOnRandomChains) {
  // random geometry, 2 to 7 joints, perturbed by up to ±50 %; periods across 1 to many sub-steps
  Tally t;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const int k = 2 + static_cast<int>(seed % 6);
    const Model base = test::random_chain(k, seed);
    const ScaledSubsteps s(base);
    Factor u{seed * 7919};
    for (int d = 0; d < 8; ++d) {
      const Model m = perturbed(base, u, 0.5, 0.5, 0.3);
      expect_same(s, m, {1e-4, 5e-4, 1e-3, 3e-3, 1e-2}, t, "chain " + std::to_string(seed) + " draw " + std::to_string(d));
      if (d == 0) expect_same(s, m, marginal_periods(m), t, "chain " + std::to_string(seed) + " marginal T");
    }
  }
  EXPECT_EQ(t.full, 0);
  std::printf("random chains: %ld counts, %.2f poses solved per count\n", t.cases, static_cast<double>(t.solved) / static_cast<double>(t.cases));
}

TEST(ScaledSubsteps, ADrawWhoseFastestPoseMovesIsSolvedWhereTheBoundsFail) {
  // compact4 with the upper arm's rotation inertia quartered: the fastest oscillation (joint 3
  // against its motor, sqrt(K_t (1/B + 1/M_33))) is faster at the poses where M_33 was smallest
  // and its pose can move; and heavy motor damping, where the real decay rate (D_t + D_m)/B
  // rather than the oscillation sets the count
  const Model base = robot("compact4");
  const ScaledSubsteps s(base);
  Tally t;
  for (double b3 : {0.25, 0.5, 2.0, 4.0}) {
    Model m = base;
    m.links[2].inertia *= b3;
    m.links[3].mass *= 1.0 / b3;
    expect_same(s, m, {5e-4, 1e-3, 2e-3}, t, "b3 = " + std::to_string(b3));
    expect_same(s, m, marginal_periods(m), t, "b3 = " + std::to_string(b3) + ", marginal T");
  }
  for (double dm : {50.0, 500.0, 5000.0}) {
    Model m = base;
    m.D_m = Eigen::VectorXd::Constant(base.k, dm);
    const FastestMode fm = find_fastest_mode(m, 64, false);
    if (dm == 5000.0) {
      ASSERT_GT(std::ceil(fm.rate * 1e-3 / kRk4MaxRateStep), std::ceil(fm.frequency * 1e-3 / kRk4MaxFrequencyStep));
    }
    expect_same(s, m, {5e-4, 1e-3, 2e-3}, t, "D_m = " + std::to_string(dm));
    expect_same(s, m, marginal_periods(m), t, "D_m = " + std::to_string(dm) + ", marginal T");
  }
  EXPECT_EQ(t.full, 0);
  // undamped transmissions (D_t = D_m = 0) and a massless link of the base kept massless
  Model undamped = base;
  undamped.D_t.setZero();
  undamped.D_m.setZero();
  expect_same(s, undamped, marginal_periods(undamped), t, "undamped");
}

TEST(ScaledSubsteps, AnythingButAScalingIsAutoSubstepsItself) {
  const Model base = robot("compact4");
  const ScaledSubsteps s(base);
  Model moved = base;
  moved.links[1].com += Eigen::Vector3d(0.01, 0.0, 0.0);
  Model tilted = base;
  tilted.gravity = Eigen::Vector3d(0.0, -9.81, 0.0);
  Model narrower = base;
  narrower.q_max[0] = 1.0;
  Model skewed = base;
  skewed.links[2].inertia(0, 0) *= 1.5;  // not a multiple of the base's inertia
  Model longer = robot("sea6");
  for (const Model* m : {&moved, &tilted, &narrower, &skewed, &longer}) {
    for (double T : {5e-4, 1e-3, 2e-3}) {
      ScaledSubsteps::Stats st;
      EXPECT_EQ(s.substeps(*m, T, &st), auto_substeps(*m, T));
      EXPECT_TRUE(st.full);
    }
  }
  // periods auto_substeps takes as they come (0, negative, not finite): its own answer
  for (double T : {0.0, -1e-3, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    ScaledSubsteps::Stats st;
    EXPECT_EQ(s.substeps(base, T, &st), auto_substeps(base, T));
  }
  // a draw and its factors
  Factor u{5};
  const Model m = perturbed(base, u, 0.2, 0.2, 0.1);
  Eigen::VectorXd f, b;
  ASSERT_TRUE(s.factors(m, f, b));
  for (int i = 0; i < base.k; ++i) {
    EXPECT_NEAR(f[i], m.links[static_cast<std::size_t>(i)].mass / base.links[static_cast<std::size_t>(i)].mass, 1e-15);
    EXPECT_NEAR(b[i], m.links[static_cast<std::size_t>(i)].inertia(2, 2) / base.links[static_cast<std::size_t>(i)].inertia(2, 2), 1e-14);
  }
  // one per distinct base model
  EXPECT_EQ(scaled_substeps(base).get(), scaled_substeps(robot("compact4")).get());
  EXPECT_NE(scaled_substeps(base).get(), scaled_substeps(moved).get());
}

TEST(ScaledSubsteps, AStudyGivesEachPerturbedPlantItsOwnAutomaticSubsteps) {
  // the robustness study's perturbation on the paper's step: each run's plant gets, explicitly,
  // the sub-steps it would have chosen itself
  const Study st = parse_study(
      "name: scaled_substeps\n"
      "scenario: step.yaml\n"
      "monte_carlo:\n"
      "  draws: 24\n"
      "  seed: 2026\n"
      "  plant_model:\n"
      "    link_mass: {relative: 0.2}\n"
      "    link_inertia: {relative: 0.2}\n"
      "    B: {relative: 0.2}\n"
      "    K_t: {relative: 0.1}\n",
      "scaled_substeps (test)", std::string(PSMC_SOURCE_DIR) + "/scenarios");
  const StudyPlan plan = plan_study(st, 1);
  ASSERT_TRUE(plan.points[0].plant_substeps);
  int counts[3] = {0, 0, 0};
  for (long r = 0; r < st.runs(); ++r) {
    const Scenario sc = study_scenario(plan, r);
    ASSERT_TRUE(sc.plant_model);
    const int n = sc.sim.plant.integrator.substeps;
    EXPECT_EQ(n, auto_substeps(sc.plant(), sc.controller.T)) << "run " << r;
    EXPECT_EQ(make_plant(sc.plant(), sc.sim.plant)->substeps(sc.controller.T), n);
    if (n >= 1 && n <= 3) ++counts[n - 1];
  }
  // compact4 at 1 ms sits near the boundary of 1 and 2 sub-steps: the draws fall on both sides
  EXPECT_GT(counts[0] + counts[2], 0);
  EXPECT_GT(counts[1], 0);
}

}  // namespace
