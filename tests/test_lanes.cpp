// Runs in SIMD lanes (psmc/sim/lanes.hpp) against the scalar loop (Simulator::run with
// make_controller), lane by lane, in every instruction set this CPU has: perturbed plants, the
// PSMC and PD cascades, both torque loops, actuator limits, a lane that faults among healthy ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "psmc/analysis/gain_design.hpp"
#include "psmc/control/controller.hpp"
#include "psmc/dynamics/compiled_kernels.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/lanes.hpp"
#include "psmc/sim/simulation.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;

// Plant i of a batch: the model with link masses, inertias and K_t scaled by factors in [0.8, 1.2].
Model perturbed(const Model& base, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> f(0.8, 1.2);
  Model m = base;
  for (Link& L : m.links) {
    L.mass *= f(rng);
    L.inertia *= f(rng);
  }
  for (int i = 0; i < m.k; ++i) m.K_t[i] *= f(rng);
  return m;
}

struct Batch {
  Model model;
  ControllerParams params;
  std::vector<Model> plants;
  std::vector<ReferenceTrajectory> refs;
  std::vector<LaneRun> runs;
};

// n runs of `model` with `params`: plant l perturbed (l > 0), a held step to q_d,l from rest at q = 0.
std::unique_ptr<Batch> make_batch(const Model& model, const ControllerParams& params, int n, double duration,
                                  double step = 0.3) {
  auto b = std::make_unique<Batch>();
  b->model = model;
  b->params = params;
  b->plants.reserve(static_cast<std::size_t>(n));
  for (int l = 0; l < n; ++l) {
    b->plants.push_back(l == 0 ? model : perturbed(model, 100 + static_cast<std::uint64_t>(l)));
    Eigen::VectorXd q_d(model.k);
    for (int i = 0; i < model.k; ++i) q_d[i] = step * (1.0 + 0.1 * l) * (i % 2 ? -1.0 : 1.0);
    b->refs.push_back(ReferenceTrajectory::held(q_d));
  }
  const int m = auto_substeps(model, params.T);
  for (int l = 0; l < n; ++l) {
    LaneRun r;
    r.model = &b->model;
    r.params = &b->params;
    r.plant = &b->plants[static_cast<std::size_t>(l)];
    r.reference = &b->refs[static_cast<std::size_t>(l)];
    r.x0 = equilibrium_state(*r.plant, Eigen::VectorXd::Zero(model.k));
    r.sim.duration = duration;
    r.sim.plant.integrator.substeps = m;
    r.sim.keep_log = false;
    b->runs.push_back(r);
  }
  return b;
}

// The scalar loop's result of run r.
SimResult scalar(const LaneRun& r) {
  auto c = make_controller(*r.model, *r.params);
  Simulator sim(*r.plant, r.sim);
  return sim.run(*c, *r.reference, r.x0);
}

// Largest difference of two traces relative to each signal's largest magnitude (q, q̇, τ_m).
double trace_difference(const SampleTrace& a, const SampleTrace& b) {
  double worst = 0.0;
  for (auto [x, y] : {std::pair{&a.q, &b.q}, {&a.dq, &b.dq}, {&a.tau_m_cmd, &b.tau_m_cmd}}) {
    EXPECT_EQ(x->rows(), y->rows());
    if (x->rows() != y->rows()) return INFINITY;
    const double scale = std::max(1e-3, x->cwiseAbs().maxCoeff());
    worst = std::max(worst, (*x - *y).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

// Every lane of the batch against its scalar run, in every instruction set; returns the worst.
double check_batch(const Batch& b, const std::vector<bool>& expect_left = {}) {
  double worst = 0.0;
  std::vector<SimResult> ref;
  for (const LaneRun& r : b.runs) ref.push_back(scalar(r));
  std::vector<std::optional<SimResult>> first;
  for (const std::string& isa : lane_isas()) {
    const auto out = run_in_lanes(b.runs, isa.c_str());
    // every instruction set computes the same numbers, bit for bit (IEEE operations in one order)
    if (first.empty()) first = out;
    for (std::size_t l = 0; l < out.size(); ++l)
      if (out[l] && first[l]) {
        EXPECT_EQ(out[l]->trace.q, first[l]->trace.q) << isa << " lane " << l;
        EXPECT_EQ(out[l]->trace.tau_m_cmd, first[l]->trace.tau_m_cmd) << isa << " lane " << l;
      }
    EXPECT_EQ(out.size(), b.runs.size());
    for (std::size_t l = 0; l < out.size(); ++l) {
      const bool left = l < expect_left.size() && expect_left[l];
      EXPECT_EQ(out[l].has_value(), !left) << isa << " lane " << l;
      if (!out[l]) continue;
      EXPECT_EQ(ref[l].health().status, RunStatus::ok) << isa << " lane " << l;
      EXPECT_EQ(out[l]->health().status, RunStatus::ok);
      EXPECT_EQ(out[l]->health().samples_run, ref[l].health().samples_run);
      const double d = trace_difference(out[l]->trace, ref[l].trace);
      EXPECT_LE(d, tol::lanes_vs_scalar) << isa << " lane " << l;
      worst = std::max(worst, d);
      EXPECT_LE((out[l]->x_final - ref[l].x_final).cwiseAbs().maxCoeff(), tol::lanes_vs_scalar * std::max(1.0, ref[l].x_final.cwiseAbs().maxCoeff()));
    }
  }
  return worst;
}

TEST(Lanes, EightPerturbedCompact4RunsAgreeWithTheScalarLoopInEveryInstructionSet) {
  const Model model = io::load_default_robot();
  const auto b = make_batch(model, paper_params(model), 8, 1.0);
  const double worst = check_batch(*b);
  std::printf("compact4 PSMC, 8 lanes (%s): worst relative difference %.3e\n", lane_isa(), worst);
  // the lanes did different things: the steps and plants differ
  const auto out = run_in_lanes(b->runs);
  ASSERT_TRUE(out[0] && out[7]);
  EXPECT_GT((out[0]->x_final - out[7]->x_final).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Lanes, PdAndThePassiveTorqueLoopAgreeWithTheScalarLoop) {
  const Model model = io::load_default_robot();
  ControllerParams pd = paper_params(model);
  pd.kind = ControllerParams::Kind::pd;
  check_batch(*make_batch(model, pd, 5, 0.6));
  ControllerParams passive = paper_params(model);
  passive.torque_loop = ControllerParams::TorqueLoop::passive;
  check_batch(*make_batch(model, passive, 3, 0.6));
}

TEST(Lanes, SaturatedTorqueAndActuatorLimitsAgreeWithTheScalarLoop) {
  // a large step drives τ_c into Γ and τ_m into the actuator's envelope (anti-wind-up active)
  Model model = io::load_default_robot();
  model.tau_m_max = Eigen::VectorXd::Constant(model.k, 6.0);
  model.dtheta_max = Eigen::VectorXd::Constant(model.k, 3.0);
  model.dtheta_knee = Eigen::VectorXd::Constant(model.k, 1.0);
  ControllerParams p = paper_params(model);
  p.Gamma = Eigen::VectorXd::Constant(model.k, 8.0);
  const auto b = make_batch(model, p, 4, 1.0, 1.0);
  // the limits are reached in the scalar run
  const SimResult s = scalar(b->runs[0]);
  EXPECT_GT((s.trace.tau_m_cmd - s.trace.tau_m).cwiseAbs().maxCoeff(), 1e-3);
  check_batch(*b);
}

TEST(Lanes, RandomChainsWithGeneralAxesAgreeWithTheScalarLoop) {
  for (int k : {2, 4, 6}) {
    const Model model = test::random_chain(k, 4000 + static_cast<std::uint64_t>(k));
    const ControllerParams p = default_params(model);
    const double worst = check_batch(*make_batch(model, p, 3, 0.3, 0.05));
    std::printf("random chain k = %d: worst relative difference %.3e\n", k, worst);
  }
}

TEST(Lanes, AFaultingLaneLeavesAndTheOthersGoOn) {
  const Model model = io::load_default_robot();
  auto b = make_batch(model, paper_params(model), 4, 0.5);
  // lane 2 starts outside the joint range + margin: the scalar controller faults at sample 0
  b->runs[2].x0[0] = model.q_max[0] + 1.5;
  b->runs[2].x0[model.k] = b->runs[2].x0[0];
  EXPECT_NE(scalar(b->runs[2]).health().status, RunStatus::ok);
  check_batch(*b, {false, false, true, false});
}

TEST(Lanes, LanesWithDifferentSubstepsShareABatch) {
  const Model model = io::load_default_robot();
  auto b = make_batch(model, paper_params(model), 4, 0.5);
  b->runs[1].sim.plant.integrator.substeps = 3;
  b->runs[3].sim.plant.integrator.substeps = 5;
  EXPECT_TRUE(lane_compatible(b->runs[0], b->runs[3]));
  check_batch(*b);
}

TEST(Lanes, RunsOnDifferentKernelsDoNotShareABatch) {
  // a plant with a centre of mass off compact4's axis has no compiled kernels: its run may not join
  // a batch of compact4 plants, which run compiled ones (a lane's arithmetic must not depend on
  // its neighbours)
  const Model model = io::load_default_robot();
  auto b = make_batch(model, paper_params(model), 2, 0.1);
  ASSERT_NE(find_compiled_kernels(b->plants[1]), nullptr);
  EXPECT_TRUE(lane_compatible(b->runs[0], b->runs[1]));
  b->plants[1].links[1].com.x() = 0.01;
  ASSERT_EQ(find_compiled_kernels(b->plants[1]), nullptr);
  EXPECT_FALSE(lane_compatible(b->runs[0], b->runs[1]));
  EXPECT_THROW(run_in_lanes(b->runs), InputError);
  // alone, it runs in lanes on the generic kernels and agrees with the scalar loop
  b->runs.erase(b->runs.begin());
  check_batch(*b);
}

TEST(Lanes, ALaneDoesNotDependOnTheRunsBesideIt) {
  // run 0 alone and with seven others: the same numbers, bit for bit
  const Model model = io::load_default_robot();
  const auto b = make_batch(model, paper_params(model), 8, 0.5);
  const auto alone = run_in_lanes({b->runs[0]});
  const auto together = run_in_lanes(b->runs);
  ASSERT_TRUE(alone[0] && together[0]);
  EXPECT_EQ(alone[0]->trace.q, together[0]->trace.q);
  EXPECT_EQ(alone[0]->trace.tau_m_cmd, together[0]->trace.tau_m_cmd);
  EXPECT_EQ(alone[0]->x_final, together[0]->x_final);
}

TEST(Lanes, RunScenariosBatchesTheLaneRunsAndMatchesRunScenario) {
  // five scenarios: four go in lanes (two PSMC, two PD: two batches), one with a sensor model does not
  const Model model = io::load_default_robot();
  std::vector<Scenario> scs;
  for (int i = 0; i < 5; ++i) {
    Scenario sc = default_scenario(model, "s" + std::to_string(i), 0.4, paper_params(model));
    sc.reference = ReferenceTrajectory::held(Eigen::VectorXd::Constant(model.k, 0.1 * (i + 1)));
    if (i % 2) sc.controller.kind = ControllerParams::Kind::pd;
    sc.sim.keep_log = false;
    scs.push_back(sc);
  }
  scs[4].sim.sensors.motor_velocity_noise = 1e-3;
  std::vector<const Scenario*> ptrs;
  for (const Scenario& sc : scs) ptrs.push_back(&sc);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(runs_in_lanes(scs[static_cast<std::size_t>(i)])) << i;
  EXPECT_FALSE(runs_in_lanes(scs[4]));
  const std::vector<ScenarioResult> got = run_scenarios(ptrs);
  ASSERT_EQ(got.size(), scs.size());
  for (std::size_t i = 0; i < scs.size(); ++i) {
    const ScenarioResult want = run_scenario(scs[i]);
    EXPECT_EQ(got[i].name, want.name);
    EXPECT_EQ(got[i].sim.health().status, want.sim.health().status);
    EXPECT_EQ(got[i].metrics.substeps, want.metrics.substeps);
    EXPECT_LE(trace_difference(got[i].sim.trace, want.sim.trace), tol::lanes_vs_scalar) << i;
    ASSERT_EQ(got[i].metrics.joints.size(), want.metrics.joints.size());
    for (std::size_t j = 0; j < want.metrics.joints.size(); ++j)
      EXPECT_NEAR(got[i].metrics.joints[j].rms_error_rad, want.metrics.joints[j].rms_error_rad,
                  tol::lanes_vs_scalar * std::max(1.0, want.metrics.joints[j].rms_error_rad)) << i << " joint " << j;
  }
}

TEST(Lanes, UnsupportedRunsAreNamed) {
  const Model model = io::load_default_robot();
  auto b = make_batch(model, paper_params(model), 1, 0.1);
  LaneRun r = b->runs[0];
  EXPECT_EQ(lane_unsupported(r), "");
  ControllerParams tomei = b->params;
  tomei.kind = ControllerParams::Kind::tomei;
  r.params = &tomei;
  EXPECT_NE(lane_unsupported(r), "");
  r = b->runs[0];
  r.sim.plant.integrator.substeps = 0;
  EXPECT_NE(lane_unsupported(r), "");
  EXPECT_THROW(run_in_lanes({r}), InputError);
  r = b->runs[0];
  r.sim.sensors.motor_velocity_noise = 1e-3;
  EXPECT_NE(lane_unsupported(r), "");
  EXPECT_THROW(run_in_lanes(b->runs, "no-such-isa"), InputError);
  EXPECT_EQ(lane_isas().back(), "sse2");
}

}  // namespace
