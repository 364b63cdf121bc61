#pragma once
// The independent checks of a gain design's claims (docs/gain_design.md), shared by the design's
// tests (tests/test_gain_design.cpp, checked build) and the random chains (tests/design/, Release):
// analyze_stability at given poses (ρ < 1 at ×1, ×2, ×0.5; ζ ≥ 0.5 for the dominant modes) and a
// simulated 0.1 rad step of every joint (no fault, overshoot ≤ 20 %, settled).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "psmc/analysis/gain_design.hpp"
#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/scenario.hpp"
#include "tolerances.hpp"

namespace psmc::test {

inline ControllerParams times(ControllerParams p, double f) {
  p.K_P *= f;
  p.K_D *= f;
  p.D_a *= f;
  return p;
}

// analyze_stability (sampled loop, Gauss–Newton equilibrium) at rest at pose q, q_d = q.
inline StabilityReport analyze_at(const Model& m, const ControllerParams& p, const Eigen::VectorXd& q) {
  SimOptions sim;
  StabilityOptions so;
  so.continuous = false;
  return analyze_stability(m, p, ReferenceTrajectory::held(q), sim, equilibrium_state(m, q), so);
}

// The independent check of the design's claims at `poses`: ρ < 1 at ×1, ×2, ×0.5 and ζ ≥ 0.5 for
// every dominant mode: ω_n ≤ 4 √(K_P,j / max_q M_jj), j the joint of the mode's dominant state
// (the fastest joint's bandwidth for a mode of no joint), as docs/gain_design.md defines it.
inline void expect_claims(const Model& m, const GainDesign& d, const std::vector<Eigen::VectorXd>& poses) {
  std::vector<double> w(static_cast<std::size_t>(m.k));
  for (int i = 0; i < m.k; ++i)
    w[static_cast<std::size_t>(i)] = std::sqrt(d.params.K_P[i] / d.joints[static_cast<std::size_t>(i)].M_max);
  const double w_max = *std::max_element(w.begin(), w.end());
  for (const Eigen::VectorXd& q : poses) {
    const StabilityReport r = analyze_at(m, d.params, q);
    EXPECT_LT(r.sampled.spectral_radius, 1.0) << m.name << " at q = " << q.transpose();
    EXPECT_LT(r.sampled.equilibrium_residual, tol::gain_design_equilibrium);
    for (const Mode& mode : r.sampled.modes) {
      const int j = joint_of_state(mode.dominant_state, m.k);
      if (mode.natural_frequency <= 4.0 * (j > 0 ? w[static_cast<std::size_t>(j - 1)] : w_max)) {
        EXPECT_GE(mode.damping_ratio, 0.5 - tol::gain_design_damping)
            << m.name << ": mode " << mode.s << " (" << mode.dominant_state << ") at q = " << q.transpose();
      }
    }
    for (double f : {2.0, 0.5})
      EXPECT_LT(analyze_at(m, times(d.params, f), q).sampled.spectral_radius, 1.0)
          << m.name << ": gains x" << f << " at q = " << q.transpose();
  }
}

// A 0.1 rad step on joint `step` at t = 0.05 s from rest at the range centre (the other joints
// held), with the designed gains.
inline ScenarioResult step_run(const Model& m, const ControllerParams& p, int step, double duration) {
  Scenario sc = default_scenario(m, m.name + "_step", duration, p);
  const Eigen::VectorXd q0 = design_poses(m, 1).front();
  std::vector<JointReference> j(static_cast<std::size_t>(m.k));
  for (int i = 0; i < m.k; ++i) {
    j[static_cast<std::size_t>(i)].terms = {ReferenceTerm::constant(q0[i])};
    if (i == step) j[static_cast<std::size_t>(i)].terms.push_back(ReferenceTerm::step(0.05, 0.1));
  }
  sc.reference = ReferenceTrajectory(std::move(j));
  sc.x0 = equilibrium_state(m, q0);
  sc.metrics.event_time = 0.05;
  sc.metrics.jump = Eigen::VectorXd::Zero(m.k);
  sc.metrics.jump[step] = 0.1;
  sc.metrics.window = duration - 0.05;
  sc.sim.keep_trace = false;
  return run_scenario(sc);
}

// Every joint's step response (one joint at a time): no fault, overshoot ≤ 20 %, settled.
// The window: 12 time constants of the joint's slowest rigid-loop pole (≈ ω/2 at the smallest
// inertia) and 24 of the proxy's lag λ (at least 2/ω); a step that has not settled by then is run
// again over 12 time constants of the loop's slowest mode, −T / ln ρ, when that is longer (at most
// 600 s: a 0.15 rad/s joint settles in about 50 s). Most steps settle in the first window, and a
// slow mode of another joint does not make every step long.
inline void expect_step_settles(const Model& m, const GainDesign& d) {
  const double slowest = -d.params.T / std::log(d.spectral_radius);
  for (int i = 0; i < m.k; ++i) {
    const double first = std::min(
        600.0, std::max({1.0, 24.0 / d.joints[static_cast<std::size_t>(i)].omega, 24.0 * d.params.lambda[i]}));
    double duration = first;
    ScenarioResult r = step_run(m, d.params, i, duration);
    const double longer = std::min(600.0, 12.0 * slowest);
    if (!r.metrics.joints[static_cast<std::size_t>(i)].settling_time_s.has_value() && longer > first) {
      duration = longer;
      r = step_run(m, d.params, i, duration);
    }
    EXPECT_EQ(r.metrics.faults, 0u) << m.name << " step on joint " << i + 1;
    const JointMetrics& jm = r.metrics.joints[static_cast<std::size_t>(i)];
    ASSERT_TRUE(jm.overshoot_pct.has_value());
    EXPECT_LE(*jm.overshoot_pct, 20.0) << m.name << " joint " << i + 1;
    EXPECT_TRUE(jm.settling_time_s.has_value()) << m.name << " joint " << i + 1 << " did not settle in " << duration << " s";
  }
}

}  // namespace psmc::test
