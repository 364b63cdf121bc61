// The guard before a run (check_loop_guard), the references refused at load, the run status
// (ok / faulted / diverged) with NaN-aware metrics, and the stop flag of the loop.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "psmc/errors.hpp"
#include "psmc/analysis/metrics.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/loop_guard.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";

// The InputError message of loading `yaml`, or "" if it loads.
std::string load_error(const std::string& yaml) {
  try {
    io::parse_scenario(yaml, "ref.yaml", kScenarios);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// ---- the guard ----------------------------------------------------------------------------

TEST(RunGuard, PaperGainsOnCompact4AreStableEverywhereTheStepGoes) {
  const Scenario sc = io::load_scenario(kScenarios + "/step.yaml");
  const LoopGuardReport g = check_loop_guard(sc);
  EXPECT_TRUE(g.stable) << g.message();
  EXPECT_TRUE(g.message().empty());
  // rest at the initial pose 0 (the reference is 0 there at t = 0) and at 0.5 rad after the step:
  // the other times repeat one of them and are linearised once
  ASSERT_EQ(g.points.size(), 2u);
  for (const LoopGuardPoint& p : g.points) {
    EXPECT_TRUE(p.skipped.empty()) << p.skipped;
    EXPECT_TRUE(p.sampled);
    EXPECT_LT(p.spectral_radius, 1.0);
    EXPECT_GT(p.spectral_radius, 0.9);  // the slow position-loop modes are near z = 1
  }
  EXPECT_NEAR(g.points[1].q[0], 0.5, psmc::tol::few_ulps);
  // each point agrees with the full analysis at that operating point
  const StabilityReport a = analyze_scenario(sc);
  EXPECT_EQ(g.points[0].spectral_radius, a.sampled.spectral_radius);
  std::printf("guard on step.yaml: %zu operating points, %.1f ms wall, %.1f ms CPU\n", g.points.size(),
              g.wall_time_s * 1e3, g.cpu_time_s * 1e3);
}

TEST(RunGuard, RefusesTheUnstableB03LoopNamingJointModeAndFixes) {
  const Scenario sc = io::load_scenario(kScenarios + "/stability_B0.3_T1ms.yaml");
  const LoopGuardReport g = check_loop_guard(sc);
  ASSERT_FALSE(g.stable);
  ASSERT_GE(g.worst, 0);
  const LoopGuardPoint& w = g.points[static_cast<std::size_t>(g.worst)];
  // docs/stability.md: the joint-3 mode near 130 rad/s with |z| slightly above 1
  EXPECT_GT(w.spectral_radius, 1.0);
  EXPECT_LT(w.spectral_radius, 1.001);
  EXPECT_EQ(w.joint, joint_of_state(w.worst.dominant_state, 4));
  EXPECT_TRUE(w.joint == 3 || w.joint == 4) << w.worst.dominant_state;
  EXPECT_NEAR(w.worst.natural_frequency, 130.0, psmc::tol::guard_natural_frequency);
  EXPECT_EQ(w.worst.magnitude, w.spectral_radius);
  const std::string msg = g.message();
  for (const char* part : {"stability_B0.3_T1ms.yaml", "spectral radius", "joint ", "rad/s", "Hz", "|z| = ",
                           "psmc tune", "controller.T", "K_P", "--allow-unstable", "q = ["})
    EXPECT_TRUE(has(msg, part)) << part << " in\n" << msg;
  EXPECT_THROW(require_stable_loop(sc), UnstableLoopError);
  // at T = 0.5 ms the same arm is stable
  EXPECT_TRUE(check_loop_guard(io::load_scenario(kScenarios + "/stability_B0.3_T0.5ms.yaml")).stable);
}

TEST(RunGuard, FindsALoopUnstableOnlyAtAPoseTheReferenceVisitsLater) {
  // compact4 with B3 = B4 = 0.3 at T = 1 ms (docs/stability.md): stable about rest at q = 0.5 rad,
  // unstable about rest at q = 0. Start at 0.5, go back to 0 at t = 1 s.
  const std::string yaml =
      "model: {B: [0.6, 0.6, 0.3, 0.3]}\n"
      "controller: {kind: psmc, lambda: 0.1, T: 0.001, K_P: [200, 200, 100, 100], K_D: [50, 50, 20, 20],\n"
      "             D_a: [20, 20, 10, 10]}\n"  // the paper's gains: a changed robot gets no defaults
      "initial: {q: 0.5}\n"
      "reference: {all: [0.5, {type: step, time: 1.0, size: -0.5}]}\n"
      "duration: 2.0\n";
  const Scenario sc = io::parse_scenario(yaml, "later.yaml", kScenarios);
  // a check at the initial state alone passes
  const StabilityReport at_start = analyze_scenario(sc);
  ASSERT_TRUE(at_start.sampled.stable) << at_start.sampled.spectral_radius;
  const LoopGuardReport g = check_loop_guard(sc);
  ASSERT_FALSE(g.stable);
  ASSERT_GE(g.points.size(), 2u);
  EXPECT_TRUE(g.points[0].stable);
  EXPECT_EQ(g.points[0].where, "rest at the initial pose");
  const LoopGuardPoint& w = g.points[static_cast<std::size_t>(g.worst)];
  EXPECT_GE(w.t, 1.0);
  EXPECT_NEAR(w.q.norm(), 0.0, psmc::tol::few_ulps);
  EXPECT_TRUE(has(g.message(), "rest at the reference at t = ")) << g.message();
  // the worst point is the analysis of rest at q = 0 with the reference held at 0
  Scenario at_zero = sc;
  at_zero.x0 = equilibrium_state(sc.model, Eigen::VectorXd::Zero(4));
  at_zero.reference = ReferenceTrajectory::zero(4);
  EXPECT_EQ(w.spectral_radius, analyze_scenario(at_zero).sampled.spectral_radius);
}

TEST(RunGuard, ContinuousFormIsJudgedByTheContinuousLoop) {
  const Scenario sc = io::load_scenario(kScenarios + "/step.yaml", {"controller.form=continuous", "duration=1"});
  const LoopGuardReport g = check_loop_guard(sc);
  ASSERT_FALSE(g.points.empty());
  EXPECT_TRUE(g.stable);
  for (const LoopGuardPoint& p : g.points) {
    EXPECT_FALSE(p.sampled);
    EXPECT_LT(p.spectral_radius, 0.0);  // max Re s
  }
  EXPECT_EQ(g.points[0].spectral_radius, analyze_scenario(sc).continuous.max_real_part);
}

TEST(RunGuard, JointOfStateNames) {
  EXPECT_EQ(joint_of_state("theta3", 4), 3);
  EXPECT_EQ(joint_of_state("dq12", 12), 12);
  EXPECT_EQ(joint_of_state("dtheta2_prev", 4), 2);
  EXPECT_EQ(joint_of_state("tauI1", 4), 1);
  EXPECT_EQ(joint_of_state("c5", 4), 0);     // a controller state of another layout
  EXPECT_EQ(joint_of_state("theta9", 4), 0); // no such joint
  EXPECT_EQ(joint_of_state("", 4), 0);
}

// ---- references refused at load -----------------------------------------------------------

TEST(ReferenceRange, AStepInDegreesIsRefusedNamingJointValueAndRange) {
  const std::string e = load_error("reference: [0, {type: step, time: 0.1, size: 30}, 0, 0]\nduration: 1\n");
  for (const char* part : {"ref.yaml", "reference", "joint 2 ('shoulder_abduction')", "30 rad", "t = 0.1 s",
                           "[-3.14159, 3.14159]"})
    EXPECT_TRUE(has(e, part)) << part << " in " << e;
  // a step that would come after the end of the run is never taken
  EXPECT_EQ(load_error("reference: {all: {type: step, time: 2, size: 30}}\nduration: 1\n"), "");
  // steps that go out and back in: the running sum counts
  EXPECT_TRUE(has(load_error("reference: {all: [{type: step, time: 0.2, size: 3}, {type: step, time: 0.4, size: 3},"
                             " {type: step, time: 0.6, size: -6}]}\nduration: 1\n"),
                  "6 rad at t = 0.4 s"));
}

TEST(ReferenceRange, ASineIsRefusedAtItsFirstSampleOutsideTheRange) {
  // 4 sin(2π t): first above π at t = asin(π/4)/(2π) = 0.14378 s, i.e. sample 144 at T = 1 ms
  const std::string e = load_error("reference: {all: {type: sine, amplitude: 4, frequency: 1}}\nduration: 1\n");
  const double t_cross = std::asin(M_PI / 4.0) / (2.0 * M_PI);
  char expect[64];
  std::snprintf(expect, sizeof expect, "t = %.6g s", std::ceil(t_cross / 1e-3) * 1e-3);
  EXPECT_TRUE(has(e, expect)) << expect << " in " << e;
  EXPECT_TRUE(has(e, "joint 1 ")) << e;
  // the terms' bound (2.5 + 1 > π) is not a refusal: over 0.05 s the sine reaches sin(0.1π) only
  EXPECT_EQ(load_error("reference: {all: [2.5, {type: sine, amplitude: 1, frequency: 1}]}\nduration: 0.05\n"), "");
}

TEST(ReferenceRange, RampsAndTablesAreCheckedOverTheRun) {
  // q_d = 2 t leaves π at t = π/2
  const std::string e = load_error("reference: {all: {type: ramp, slope: 2}}\nduration: 2\n");
  EXPECT_TRUE(has(e, "at t = 1.571 s")) << e;
  // ending before it gets there is fine
  EXPECT_EQ(load_error("reference: {all: {type: ramp, slope: 2, end: 1.5}}\nduration: 2\n"), "");
  // a table: the row at t = 0.5 s is outside, the ones after the run are not looked at
  const std::string dir = ::testing::TempDir();
  const std::string csv = dir + "/psmc_ref_range.csv";
  {
    std::FILE* f = std::fopen(csv.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("t,a,b,c,d\n0,0,0,0,0\n0.5,0,0,4,0\n1,0,0,0,0\n3,9,9,9,9\n", f);
    std::fclose(f);
  }
  const std::string et = load_error("reference: {csv: " + csv + "}\nduration: 1\n");
  EXPECT_TRUE(has(et, "joint 3")) << et;
  EXPECT_TRUE(has(et, "4 rad at t = 0.5 s")) << et;
  std::remove(csv.c_str());
}

// ---- run status and metrics of a failed run ----------------------------------------------

TEST(RunStatus, HealthyRunIsOkWithFullMetrics) {
  // the paper's step settles within about 1.7 s of the 3 s run
  const Scenario sc = io::load_scenario(kScenarios + "/step.yaml");
  const ScenarioResult r = run_scenario(sc);
  const RunHealth& h = r.sim.health();
  EXPECT_EQ(h.status, RunStatus::ok);
  EXPECT_FALSE(h.fault_sample);
  EXPECT_FALSE(h.divergence_sample);
  EXPECT_FALSE(h.interrupted);
  EXPECT_EQ(h.samples_run, 3001);
  for (const JointMetrics& m : r.metrics.joints) {
    EXPECT_TRUE(std::isfinite(m.rms_error_rad));
    EXPECT_TRUE(m.settling_time_s.has_value());
    EXPECT_TRUE(m.overshoot_pct.has_value());
  }
}

TEST(RunStatus, DivergedRunHasNullMetricsFromTheDivergenceOn) {
  // compact4 at T = 10 ms without the motor limits: the loop is unstable and the run blows up to NaN
  const Scenario sc = io::load_scenario(kScenarios + "/step.yaml", {"controller.T=0.01", "model.motor_torque_limit=.inf", "model.motor_speed_limit=.inf"});
  const ScenarioResult r = run_scenario(sc);
  const RunHealth& h = r.sim.health();
  ASSERT_EQ(h.status, RunStatus::diverged);
  ASSERT_TRUE(h.divergence_sample && h.divergence_time_s);
  EXPECT_NEAR(*h.divergence_time_s, static_cast<double>(*h.divergence_sample) * 0.01, psmc::tol::sample_time);
  EXPECT_FALSE(h.divergence.empty());
  // independently: the first sample of the trace whose q or q̇ is beyond the limits; θ, θ̇ (not in
  // the trace) may leave first, never later
  const SampleTrace& tr = r.sim.trace;
  long first = -1;
  for (long n = 0; n < tr.samples() && first < 0; ++n)
    for (int j = 0; j < 4; ++j)
      if (!(std::abs(tr.q(n, j)) <= M_PI + sc.controller.range_margin) ||
          !(std::abs(tr.dq(n, j)) <= sc.controller.max_speed))
        first = n;
  ASSERT_GE(first, 0) << "the run did not leave the limits";
  EXPECT_LE(*h.divergence_sample, first);
  // nothing plausible is reported from it: every metric of every joint is null (NaN for the
  // whole-run numbers), since the divergence falls inside the 1.5 s window after the step
  ASSERT_LT(*h.divergence_time_s, 0.1 + 1.5);
  for (const JointMetrics& m : r.metrics.joints) {
    EXPECT_TRUE(std::isnan(m.rms_error_rad));
    EXPECT_TRUE(std::isnan(m.peak_tau_m));
    EXPECT_TRUE(std::isnan(m.peak_dtau_m));
    EXPECT_FALSE(m.settling_time_s);
    EXPECT_FALSE(m.overshoot_pct);
    EXPECT_FALSE(m.peak_dq_after_event);
    EXPECT_FALSE(m.dq_sign_changes_after_event);
  }
  // the same rule on the stored trace
  const RunMetrics again = compute_metrics(tr, sc.metrics);
  for (const JointMetrics& m : again.joints) EXPECT_FALSE(m.settling_time_s);
}

TEST(RunStatus, FirstFaultSampleIsTheFirstSampleBeyondMaxSpeed) {
  // with ideal sensors the fault and the divergence test use the same limits
  const Scenario sc = io::load_scenario(kScenarios + "/step.yaml", {"controller.max_speed=0.1", "duration=0.5"});
  const ScenarioResult r = run_scenario(sc);
  const RunHealth& h = r.sim.health();
  ASSERT_TRUE(h.fault_sample);
  long first = -1;
  const SimLog& log = r.sim.log;
  for (long n = 0; n < log.rows && first < 0; ++n)
    for (int j = 0; j < 4; ++j)
      if (std::abs(log.at(n, SimLog::column(j, 2))) > 0.1 || std::abs(log.at(n, SimLog::column(j, 4))) > 0.1) first = n;
  EXPECT_EQ(*h.fault_sample, first);
  EXPECT_NEAR(*h.fault_time_s, static_cast<double>(first) * 1e-3, psmc::tol::sample_time);
  EXPECT_EQ(h.divergence_sample, h.fault_sample);
  EXPECT_EQ(h.status, RunStatus::diverged);
  EXPECT_TRUE(has(h.divergence, "beyond max_speed 0.1")) << h.divergence;
  EXPECT_NE(r.sim.faults & kFaultSensorOutOfRange, 0u);
}

TEST(RunStatus, FaultWithoutDivergenceIsFaulted) {
  // Newton–Raphson held to an impossible tolerance: the controller faults, the plant stays put
  const Scenario sc = io::load_scenario(kScenarios + "/step.yaml",
                                        {"controller.qbar.r_max=1", "controller.qbar.tolerance=1e-300",
                                         "controller.qbar.residual_tolerance=1e-300", "duration=0.5"});
  const ScenarioResult r = run_scenario(sc);
  const RunHealth& h = r.sim.health();
  EXPECT_EQ(h.status, RunStatus::faulted);
  ASSERT_TRUE(h.fault_sample);
  EXPECT_FALSE(h.divergence_sample);
  EXPECT_TRUE(std::isfinite(r.metrics.joints[0].rms_error_rad));
}

TEST(RunStatus, MetricsAccumulatorDropsEverythingThatReachesTheDivergence) {
  // q = J (1 − e^{−t/τ}) after a step of J at t = 0: rise time τ ln 9, no overshoot
  const double T = 1e-3, tau = 0.05, J = 0.2;
  const int k = 1;
  MetricsSpec spec;
  spec.event_time = 0.0;
  spec.jump = Eigen::VectorXd::Constant(k, J);
  spec.window = 0.5;
  auto run = [&](long n_nan, long n_declared) {
    MetricsAccumulator acc(spec, T, k);
    Eigen::VectorXd qd = Eigen::VectorXd::Constant(k, J), q(k), dq(k), tau_m = Eigen::VectorXd::Zero(k);
    for (long n = 0; n <= 1000; ++n) {
      const double t = static_cast<double>(n) * T;
      q[0] = J * (1.0 - std::exp(-t / tau));
      dq[0] = J / tau * std::exp(-t / tau);
      if (n >= n_nan) q[0] = std::numeric_limits<double>::quiet_NaN();
      if (n == n_declared) acc.diverge();
      acc.add(qd, q, dq, tau_m, tau_m, 1);
    }
    return acc;
  };
  // the rise ends at ≈ 115 ms, W at 500 ms: a NaN at 700 ms keeps the rise, overshoot and W metrics
  {
    const MetricsAccumulator acc = run(700, -1);
    EXPECT_EQ(acc.divergence_sample(), 700);
    const JointMetrics m = acc.result().joints[0];
    ASSERT_TRUE(m.rise_time_s);
    EXPECT_NEAR(*m.rise_time_s, tau * std::log(9.0), tol::metrics_interpolation);
    ASSERT_TRUE(m.overshoot_pct);
    EXPECT_EQ(*m.overshoot_pct, 0.0);
    EXPECT_TRUE(m.peak_dq_after_event);
    EXPECT_FALSE(m.settling_time_s);
    EXPECT_TRUE(std::isnan(m.rms_error_rad));
    EXPECT_TRUE(std::isnan(m.peak_tau_m));
  }
  // declared diverged at 300 ms (inside W): the W metrics are null, the rise is still kept
  {
    const MetricsAccumulator acc = run(100000, 300);
    EXPECT_EQ(acc.divergence_sample(), 300);
    const JointMetrics m = acc.result().joints[0];
    EXPECT_TRUE(m.rise_time_s);
    EXPECT_FALSE(m.overshoot_pct);
    EXPECT_FALSE(m.peak_dq_after_event);
    EXPECT_FALSE(m.dq_sign_changes_after_event);
    EXPECT_FALSE(m.settling_time_s);
  }
  // diverged at 60 ms, before the 90 % crossing (≈ 115 ms): no rise time either
  {
    const JointMetrics m = run(60, -1).result().joints[0];
    EXPECT_FALSE(m.rise_time_s);
  }
  // never diverged: every metric present
  {
    const MetricsAccumulator acc = run(100000, -1);
    EXPECT_LT(acc.divergence_sample(), 0);
    const JointMetrics m = acc.result().joints[0];
    EXPECT_TRUE(m.settling_time_s);
    EXPECT_TRUE(std::isfinite(m.rms_error_rad));
  }
}

TEST(RunStatus, StopFlagEndsTheRunAtASampleBoundary) {
  Scenario sc = io::load_scenario(kScenarios + "/step.yaml");
  std::atomic<bool> stop{false};
  long rows = 0;
  sc.sim.stop = &stop;
  sc.sim.keep_trace = false;
  // the flag is raised while sample 100 is logged: the run ends after that sample
  LogStreamRecorder stream(sc.model, sc.sim.log_every, [&](const double*, int) {
    if (++rows == 101) stop.store(true);
  });
  sc.sim.recorders = {&stream};
  const ScenarioResult r = run_scenario(sc);
  EXPECT_TRUE(r.sim.health().interrupted);
  EXPECT_EQ(r.sim.health().samples_run, 101);
  EXPECT_EQ(rows, 101);
  // a flag already raised stops the run after sample 0
  Scenario sc2 = io::load_scenario(kScenarios + "/step.yaml", {"duration=0.01"});
  std::atomic<bool> raised{true};
  sc2.sim.stop = &raised;
  const ScenarioResult r2 = run_scenario(sc2);
  EXPECT_TRUE(r2.sim.health().interrupted);
  EXPECT_EQ(r2.sim.health().samples_run, 1);
}

}  // namespace
