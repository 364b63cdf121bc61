// Reference trajectories (docs/method.md §6 sampling), sensor models and the metrics of docs/method.md §9 on
// synthetic signals with hand-computed answers.
#include <gtest/gtest.h>

#include <random>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "psmc/analysis/metrics.hpp"
#include "psmc/sim/reference.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/sim/sensors.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;

ReferenceTrajectory one_joint(std::vector<ReferenceTerm> terms) {
  return ReferenceTrajectory(std::vector<JointReference>{JointReference{std::move(terms), -1}});
}

TEST(SimReference, StepTakesEffectAtTheRoundedSample) {
  // t_e = 0.1004 with T = 1 ms → n_e = round(100.4) = 100; t_e = 0.1006 → 101
  const auto ref = one_joint({ReferenceTerm::step(0.1004, 0.5), ReferenceTerm::step(0.1006, 0.25)});
  Reference r(1);
  ref.at_sample(99, 1e-3, r);
  EXPECT_EQ(r.q_d[0], 0.0);
  ref.at_sample(100, 1e-3, r);
  EXPECT_EQ(r.q_d[0], 0.5);
  EXPECT_EQ(r.dq_d[0], 0.0);  // q̇_d of a step is 0
  ref.at_sample(101, 1e-3, r);
  EXPECT_EQ(r.q_d[0], 0.75);
  // the index decides, not the accumulated time: 0.1 s is sample 100 for T = 1e-3
  const auto ref2 = one_joint({ReferenceTerm::step(0.1, 1.0)});
  ref2.at_sample(100, 1e-3, r);
  EXPECT_EQ(r.q_d[0], 1.0);
  ref2.at_sample(99, 1e-3, r);
  EXPECT_EQ(r.q_d[0], 0.0);
  EXPECT_EQ(ref.first_step_time(), 0.1004);
  EXPECT_EQ(ref.jump_at(0.1004, 1e-3)[0], 0.5);
}

TEST(SimReference, SampledScheduleAgreesWithTheTerms) {
  // many steps (some on half samples, some on the same sample, unsorted) plus smooth terms:
  // the binary-searched schedule of sampled(T) gives the term-by-term values
  std::mt19937_64 rng(83);
  for (double T : {1e-3, 5e-4, 2.5e-4, 1e-2}) {
    std::vector<ReferenceTerm> terms{ReferenceTerm::sine(0.2, 0.7, 0.3), ReferenceTerm::ramp(0.05, 0.4, 0.3),
                                     ReferenceTerm::constant(-0.1)};
    for (int i = 0; i < 60; ++i) {
      const double t_e = i % 5 == 0 ? (static_cast<double>(i) + 0.5) * T
                                    : std::uniform_real_distribution<>(0.0, 500.0 * T)(rng);
      terms.push_back(ReferenceTerm::step(t_e, std::uniform_real_distribution<>(-1.0, 1.0)(rng)));
    }
    terms.push_back(ReferenceTerm::step(terms[5].time, 0.125));  // a second step on the same sample
    const auto ref = one_joint(terms);
    const ReferenceTrajectory sampled = ref.sampled(T);
    Reference a(1), b(1);
    for (long n = 0; n <= 520; ++n) {
      ref.at_sample(n, T, a);
      sampled.at_sample(n, T, b);
      // the same steps are active: equal up to the order of the additions
      ASSERT_NEAR(a.q_d[0], b.q_d[0], psmc::tol::summation_order) << "T = " << T << ", n = " << n;
      ASSERT_EQ(a.dq_d[0], b.dq_d[0]);
    }
    // at another period the schedule is not used: the terms decide
    ref.at_sample(77, 2.0 * T, a);
    sampled.at_sample(77, 2.0 * T, b);
    EXPECT_EQ(a.q_d[0], b.q_d[0]);
  }
}

TEST(SimReference, SamplerWalksTheSameReferenceAsTheDirectEvaluation) {
  // two joints: sines (one starting late), steps, a ramp, a constant, and a table
  auto table = std::make_shared<ReferenceTable>();
  for (int i = 0; i <= 50; ++i) table->t.push_back(0.3 * i);
  table->columns.assign(2, {});
  for (int i = 0; i <= 50; ++i) {
    table->columns[0].push_back(std::sin(0.3 * i));
    table->columns[1].push_back(0.01 * i * i);
  }
  std::vector<JointReference> joints(2);
  joints[0].terms = {ReferenceTerm::sine(0.17, 0.41, 3.29), ReferenceTerm::sine(0.03, 0.6, 1.05, 2.0005),
                     ReferenceTerm::step(1.5, 0.25), ReferenceTerm::ramp(0.2, 0.1, 3.0), ReferenceTerm::constant(-0.1)};
  joints[1].terms = {ReferenceTerm::sine(0.5, 0.023, 0.4), ReferenceTerm::step(4.0, -0.5)};
  joints[1].column = 1;
  // 60 more steps on joint 1 over the 400 s (two on one sample), for the sampler's step count
  std::mt19937_64 rng(71);
  for (int i = 0; i < 60; ++i)
    joints[1].terms.push_back(ReferenceTerm::step(std::uniform_real_distribution<>(0.0, 400.0)(rng),
                                                  std::uniform_real_distribution<>(-0.5, 0.5)(rng)));
  joints[1].terms.push_back(ReferenceTerm::step(joints[1].terms.back().time, 0.125));
  const ReferenceTrajectory ref(joints, table);
  const double T = 1e-3;
  ReferenceSampler sampler(ref, T);
  Reference a(2), b(2);
  double err_q = 0.0, err_dq = 0.0;
  auto compare = [&](long n) {
    ref.at_sample(n, T, a);
    sampler.at_sample(n, b);
    for (int j = 0; j < 2; ++j) {
      err_q = std::max(err_q, std::abs(a.q_d[j] - b.q_d[j]));
      // q̇_d relative to the largest A ω of the joint's sines
      err_dq = std::max(err_dq, std::abs(a.dq_d[j] - b.dq_d[j]) / (j == 0 ? 0.17 * 2 * std::numbers::pi * 0.41 : 0.5));
    }
  };
  // 400 s sample by sample (390 anchors of 1024 samples; the late sine starts between samples
  // 2000 and 2001), then jumps back and forth
  for (long n = 0; n <= 400000; ++n) compare(n);
  for (long n : {7L, 123456L, 123457L, 2000L, 2001L, 2002L, 399999L, 250000L, 1500L, 1499L, 1501L}) compare(n);
  EXPECT_LT(err_q, tol::reference_sampler);
  EXPECT_LT(err_dq, tol::reference_sampler);
}

TEST(SimReference, SamplerSinesAreAsAccurateAsTheDirectEvaluation) {
  // against long double (64-bit mantissa): the sampler's phasor adds at most its recurrence
  // drift to the error of the directly formed ψ_n = ω(nT − t_0) + φ (≈ ulp(ψ) at large t)
  const double T = 1e-3;
  const std::vector<ReferenceTerm> terms{ReferenceTerm::sine(1.0, 7.3, 1.05), ReferenceTerm::sine(1.0, 0.0363, 3.59),
                                         ReferenceTerm::sine(1.0, 0.47, 2.78, 13.0004)};
  const auto ref = one_joint(terms);
  ReferenceSampler sampler(ref, T);
  Reference a(1), b(1);
  long double err_direct = 0, err_sampler = 0, derr_direct = 0, derr_sampler = 0;
  const long double two_pi = 2 * std::numbers::pi_v<long double>;
  const long double scale = 1 / (two_pi * 7.3L);  // q̇_d relative to the largest A ω
  for (long n = 0; n <= 400000; ++n) {
    long double q = 0, dq = 0;
    const long double t = static_cast<long double>(n) * static_cast<long double>(T);
    for (const auto& term : terms) {
      const long double w = two_pi * term.frequency;
      if (static_cast<double>(n) * T < term.time) {
        q += term.amplitude * std::sin(static_cast<long double>(term.phase));
        continue;
      }
      const long double psi = w * (t - term.time) + term.phase;
      q += term.amplitude * std::sin(psi);
      dq += term.amplitude * w * std::cos(psi) * scale;
    }
    ref.at_sample(n, T, a);
    sampler.at_sample(n, b);
    err_direct = std::max(err_direct, std::abs(a.q_d[0] - q));
    err_sampler = std::max(err_sampler, std::abs(b.q_d[0] - q));
    derr_direct = std::max(derr_direct, std::abs(a.dq_d[0] * scale - dq));
    derr_sampler = std::max(derr_sampler, std::abs(b.dq_d[0] * scale - dq));
  }
  EXPECT_LT(static_cast<double>(err_sampler), static_cast<double>(err_direct) + tol::reference_sampler_drift);
  EXPECT_LT(static_cast<double>(derr_sampler), static_cast<double>(derr_direct) + tol::reference_sampler_drift);
}

TEST(SimReference, SineAndItsDerivative) {
  const double A = 0.5, f = 0.5;
  const auto ref = one_joint({ReferenceTerm::sine(A, f, 0.3, 0.2), ReferenceTerm::constant(0.1)});
  Reference r(1);
  const double w = 2 * std::numbers::pi * f;
  for (long n : {0L, 150L, 200L, 1234L}) {
    const double t = static_cast<double>(n) * 1e-3;
    ref.at_sample(n, 1e-3, r);
    const double qd = t >= 0.2 ? A * std::sin(w * (t - 0.2) + 0.3) : A * std::sin(0.3);
    const double dqd = t >= 0.2 ? A * w * std::cos(w * (t - 0.2) + 0.3) : 0.0;
    EXPECT_NEAR(r.q_d[0], qd + 0.1, psmc::tol::few_ulps);
    EXPECT_NEAR(r.dq_d[0], dqd, psmc::tol::reference_rate);
    // q̇_d is the derivative of q_d (central difference)
    if (t > 0.21) {
      Reference a(1), b(1);
      ref.evaluate(n, t + 1e-6, 1e-3, a);
      ref.evaluate(n, t - 1e-6, 1e-3, b);
      EXPECT_NEAR((a.q_d[0] - b.q_d[0]) / 2e-6, r.dq_d[0], psmc::tol::reference_fd);
    }
  }
}

TEST(SimReference, RampStartsAndEnds) {
  const auto ref = one_joint({ReferenceTerm::ramp(1.0, 0.2, 3.0)});
  Reference r(1);
  ref.at_sample(500, 1e-3, r);
  EXPECT_EQ(r.q_d[0], 0.0);
  EXPECT_EQ(r.dq_d[0], 0.0);
  ref.at_sample(2000, 1e-3, r);
  EXPECT_NEAR(r.q_d[0], 0.2, psmc::tol::few_ulps);
  EXPECT_EQ(r.dq_d[0], 0.2);
  ref.at_sample(4000, 1e-3, r);
  EXPECT_NEAR(r.q_d[0], 0.4, psmc::tol::few_ulps);
  EXPECT_EQ(r.dq_d[0], 0.0);
}

TEST(SimReference, CsvTableInterpolatesLinearlyWithTheSlopeAsVelocity) {
  const std::string path = (std::filesystem::temp_directory_path() / "psmc_test_ref.csv").string();
  {
    std::ofstream f(path);
    f << "t,a,b\n0,0,1\n1,2,1\n3,-2,0\n";
  }
  const auto ref = ReferenceTrajectory::from_table(io::load_reference_csv(path, 2));
  Reference r(2);
  ref.evaluate(0, 0.25, 1e-3, r);
  EXPECT_NEAR(r.q_d[0], 0.5, psmc::tol::few_ulps);
  EXPECT_NEAR(r.dq_d[0], 2.0, psmc::tol::few_ulps);
  EXPECT_NEAR(r.q_d[1], 1.0, psmc::tol::few_ulps);
  ref.evaluate(0, 2.0, 1e-3, r);
  EXPECT_NEAR(r.q_d[0], 0.0, psmc::tol::few_ulps);
  EXPECT_NEAR(r.dq_d[0], -2.0, psmc::tol::few_ulps);
  EXPECT_NEAR(r.q_d[1], 0.5, psmc::tol::few_ulps);
  EXPECT_NEAR(r.dq_d[1], -0.5, psmc::tol::few_ulps);
  ref.evaluate(0, 5.0, 1e-3, r);  // after the end: held, q̇_d = 0
  EXPECT_EQ(r.q_d[0], -2.0);
  EXPECT_EQ(r.dq_d[0], 0.0);
  // by column name, in another order
  const auto swapped = ReferenceTrajectory::from_table(io::load_reference_csv(path, 2, {"b", "a"}));
  swapped.evaluate(0, 0.25, 1e-3, r);
  EXPECT_NEAR(r.q_d[1], 0.5, psmc::tol::few_ulps);
  // malformed tables name the file and the line
  {
    std::ofstream f(path);
    f << "t,a\n0,0\n0,1\n";
  }
  try {
    io::load_reference_csv(path, 1);
    FAIL() << "non-increasing time accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("increasing"), std::string::npos) << e.what();
  }
  EXPECT_THROW(io::load_reference_csv(path, 3), InputError);  // too few columns
  std::filesystem::remove(path);
}

TEST(SimSensors, QuantisationNoiseAndDelay) {
  EXPECT_EQ(quantise(0.123, 0.0), 0.123);
  const double d = 2 * std::numbers::pi / 4096;
  EXPECT_NEAR(quantise(10.4 * d, 4096), 10 * d, psmc::tol::few_ulps);
  EXPECT_NEAR(quantise(-10.6 * d, 4096), -11 * d, psmc::tol::few_ulps);

  SensorParams p;
  p.motor_counts_per_rev = 4096;
  p.delay = true;
  SensorModel sm(1, p);
  Sensors s(1);
  Eigen::VectorXd x(4);
  x << 0.1, 10.4 * d, 0.3, 0.4;
  sm.reset();
  sm.measure(x, s);  // sample 0: no previous sample, reads itself
  EXPECT_NEAR(s.theta[0], 10 * d, psmc::tol::few_ulps);
  EXPECT_EQ(s.q[0], 0.1);
  Eigen::VectorXd x1 = x;
  x1[0] = 0.2;
  sm.measure(x1, s);  // sample 1 reads sample 0
  EXPECT_EQ(s.q[0], 0.1);
  sm.measure(x1, s);
  EXPECT_EQ(s.q[0], 0.2);

  // Gaussian velocity noise: seeded, reproducible, of the given spread
  SensorParams pn;
  pn.motor_velocity_noise = 0.01;
  pn.seed = 42;
  SensorModel a(1, pn), b(1, pn);
  a.reset();
  b.reset();
  double sum2 = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    Sensors sa(1), sb(1);
    a.measure(x, sa);
    b.measure(x, sb);
    ASSERT_EQ(sa.dtheta[0], sb.dtheta[0]);
    EXPECT_EQ(sa.dq[0], 0.3);
    sum2 += (sa.dtheta[0] - 0.4) * (sa.dtheta[0] - 0.4);
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, psmc::tol::noise_rms);
}

// A synthetic trace with hand-computed metrics (T = 0.1 s, one joint, J = 1 at t_e = 0.2 s).
SampleTrace synthetic() {
  SampleTrace tr;
  tr.T = 0.1;
  const double q[] = {0, 0, 0, 0.05, 0.5, 1.2, 0.9, 1.01, 1.0, 1.0};
  const double dq[] = {0, 0, 0.0005, 1, 2, -1, -0.5, 0.0002, 0.3, 0};
  const double tau[] = {0, 0, 1, 3, -2, 0, 0, 0, 0, 0};
  tr.resize(10, 1);
  for (int n = 0; n < 10; ++n) {
    tr.q_d(n, 0) = n >= 2 ? 1.0 : 0.0;
    tr.q(n, 0) = q[n];
    tr.dq(n, 0) = dq[n];
    tr.tau_m(n, 0) = tau[n];
    tr.nr_iterations[static_cast<std::size_t>(n)] = n == 4 ? 3 : 1;
  }
  // inside the actuator limits: applied = commanded
  tr.tau_m_cmd = tr.tau_m;
  return tr;
}

TEST(SimMetrics, SyntheticSignalWithKnownAnswers) {
  SampleTrace tr = synthetic();
  MetricsSpec spec;
  spec.event_time = 0.2;
  spec.jump = Eigen::VectorXd::Constant(1, 1.0);
  spec.window = 0.6;  // W = samples 2..7
  const RunMetrics m = compute_metrics(tr, spec);
  const JointMetrics& j = m.joints[0];
  EXPECT_EQ(m.nr_iterations_max, 3);
  // overshoot: max over W of (q − q_d) = 0.2 → 20 %
  ASSERT_TRUE(j.overshoot_pct);
  EXPECT_NEAR(*j.overshoot_pct, 20.0, tol::metrics_exact);
  // rise: 0.1 crossed between n = 3 (0.05) and 4 (0.5): t = 0.3 + 0.1·(0.05/0.45);
  // 0.9 crossed between 4 (0.5) and 5 (1.2): t = 0.4 + 0.1·(0.4/0.7)
  ASSERT_TRUE(j.rise_time_s);
  EXPECT_NEAR(*j.rise_time_s, (0.4 + 0.1 * 0.4 / 0.7) - (0.3 + 0.1 * 0.05 / 0.45), tol::metrics_exact);
  // settling: last |e| > 0.02 at n = 6 (0.1) → t_7 − t_e = 0.5
  ASSERT_TRUE(j.settling_time_s);
  EXPECT_NEAR(*j.settling_time_s, 0.5, tol::metrics_exact);
  // rms of q_d − q over the 10 samples
  double se = 0;
  for (int n = 0; n < 10; ++n) se += std::pow(tr.q_d(n, 0) - tr.q(n, 0), 2);
  EXPECT_NEAR(j.rms_error_rad, std::sqrt(se / 10), tol::metrics_exact);
  EXPECT_EQ(j.peak_tau_m, 3.0);
  EXPECT_NEAR(j.peak_dtau_m, 5.0 / 0.1, tol::metrics_exact);  // 3 → −2
  // W = n 2..7: peak |q̇| = 2; signs outside ±1e-3: +,+,−,− (0.0005 and 0.0002 ignored) → 1 change
  ASSERT_TRUE(j.peak_dq_after_event);
  EXPECT_EQ(*j.peak_dq_after_event, 2.0);
  ASSERT_TRUE(j.dq_sign_changes_after_event);
  EXPECT_EQ(*j.dq_sign_changes_after_event, 1);
}

TEST(SimMetrics, NullWhereUndefined) {
  SampleTrace tr = synthetic();
  MetricsSpec spec;  // no event
  RunMetrics m = compute_metrics(tr, spec);
  EXPECT_FALSE(m.joints[0].overshoot_pct);
  EXPECT_FALSE(m.joints[0].peak_dq_after_event);
  EXPECT_GT(m.joints[0].rms_error_rad, 0.0);
  // an event without a jump on this joint: W metrics defined, J metrics null
  spec.event_time = 0.2;
  spec.jump = Eigen::VectorXd::Zero(1);
  m = compute_metrics(tr, spec);
  EXPECT_FALSE(m.joints[0].overshoot_pct);
  EXPECT_FALSE(m.joints[0].rise_time_s);
  EXPECT_FALSE(m.joints[0].settling_time_s);
  EXPECT_TRUE(m.joints[0].peak_dq_after_event);
  // never settles: the last sample is still outside the band
  tr.q(9, 0) = 0.5;
  spec.jump = Eigen::VectorXd::Constant(1, 1.0);
  m = compute_metrics(tr, spec);
  EXPECT_FALSE(m.joints[0].settling_time_s);
  // never reaches 90 %: no rise time
  for (int n = 2; n < 10; ++n) tr.q(n, 0) = 0.5;
  m = compute_metrics(tr, spec);
  EXPECT_FALSE(m.joints[0].rise_time_s);
  // a negative jump mirrors the overshoot
  SampleTrace neg = synthetic();
  neg.q_d *= -1.0;
  neg.q *= -1.0;
  spec.jump = Eigen::VectorXd::Constant(1, -1.0);
  m = compute_metrics(neg, spec);
  EXPECT_NEAR(*m.joints[0].overshoot_pct, 20.0, tol::metrics_exact);
}

}  // namespace
