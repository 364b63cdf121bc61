// Controllers (docs/controllers.md): interface contract, safe state, zero allocation, determinism,
// the feedback linearisation of eq. (20)–(22) and the torque loop's tracking.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "psmc/control/controller.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/io/controller_params.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "tolerances.hpp"

using namespace psmc;
using Kind = ControllerParams::Kind;
using Form = ControllerParams::Form;

namespace {

const Model& robot() {
  static const Model m = io::load_default_robot();
  return m;
}

ControllerParams params(Kind kind, Form form = Form::discrete) {
  ControllerParams p = default_params(robot());
  p.kind = kind;
  p.form = form;
  return p;
}

// A plausible sensor sample near a static equilibrium of the arm.
Sensors plausible(std::mt19937_64& rng) {
  const int k = robot().k;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sensors s(k);
  Data d(robot());
  for (int i = 0; i < k; ++i) s.q[i] = 0.8 * u(rng);
  gravity(robot(), d, s.q);
  s.theta = s.q + (d.g.array() / robot().K_t.array()).matrix();
  for (int i = 0; i < k; ++i) {
    s.theta[i] += 0.01 * u(rng);
    s.dtheta[i] = 0.5 * u(rng);
    s.dq[i] = 0.5 * u(rng);
  }
  return s;
}

struct Case {
  Kind kind;
  Form form;
};
const Case kCases[] = {{Kind::psmc, Form::discrete}, {Kind::psmc, Form::continuous}, {Kind::pd, Form::discrete},
                       {Kind::pd, Form::continuous}, {Kind::tomei, Form::discrete}};

// One sample in whichever form the controller runs.
void sample(Controller& c, double t, const Sensors& s, const Reference& r, Eigen::VectorXd& z, Eigen::VectorXd& dz,
            Command& out) {
  if (ContinuousForm* f = continuous_form(c))
    f->evaluate(t, s, r, z, dz, out);
  else
    c.update(t, c.period(), s, r, out);
}

}  // namespace

TEST(Controllers, DefaultsAreThePapers) {
  const ControllerParams p = default_params(robot());
  EXPECT_EQ(p.K_P, (Eigen::Vector4d(200, 200, 100, 100)));
  EXPECT_EQ(p.K_D, (Eigen::Vector4d(50, 50, 20, 20)));
  EXPECT_EQ(p.D_a, (Eigen::Vector4d(20, 20, 10, 10)));
  EXPECT_EQ(p.K_I, Eigen::Vector4d::Zero());
  EXPECT_EQ(p.T, 1e-3);
  EXPECT_EQ(p.lq.q_phi, 1e3);
  EXPECT_EQ(p.lq.q_dphi, 1e2);
  EXPECT_EQ(p.lq.q_tauI, 10.0);
  EXPECT_EQ(p.lq.mu, 1.0);
}

TEST(Controllers, UpdateNeverAllocates) {
  std::mt19937_64 rng(1);
  for (const Case& cs : kCases) {
    auto c = make_controller(robot(), params(cs.kind, cs.form));
    Sensors s = plausible(rng);
    Reference r(robot().k);
    r.q_d.setConstant(0.5);
    Command out(robot().k);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(continuous_state_size(*c)), dz = z;
    c->reset(s);
    sample(*c, 0.0, s, r, z, dz, out);
    Eigen::internal::set_is_malloc_allowed(false);
    for (int n = 1; n < 200; ++n) {
      s.theta.array() += 1e-4;
      sample(*c, n * 1e-3, s, r, z, dz, out);
    }
    // the safe state is allocation-free too
    s.q[0] = std::numeric_limits<double>::quiet_NaN();
    sample(*c, 0.2, s, r, z, dz, out);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_NE(out.faults, 0u) << c->name();
  }
}

TEST(Controllers, MallocCheckIsLive) {
  // guards the test above: in this build a forbidden allocation must abort
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(1000);
        v.setZero();
      },
      "");
}

TEST(Controllers, Deterministic) {
  for (const Case& cs : kCases) {
    auto a = make_controller(robot(), params(cs.kind, cs.form));
    auto b = make_controller(robot(), params(cs.kind, cs.form));
    std::mt19937_64 rng_a(7), rng_b(7);
    Command oa(robot().k), ob(robot().k);
    Eigen::VectorXd za = Eigen::VectorXd::Zero(continuous_state_size(*a)), dza = za, zb = za, dzb = za;
    Reference r(robot().k);
    r.q_d.setConstant(0.3);
    a->reset(plausible(rng_a));
    b->reset(plausible(rng_b));
    for (int n = 0; n < 300; ++n) {
      const Sensors sa = plausible(rng_a), sb = plausible(rng_b);
      sample(*a, n * 1e-3, sa, r, za, dza, oa);
      sample(*b, n * 1e-3, sb, r, zb, dzb, ob);
      ASSERT_EQ(std::memcmp(oa.tau_m.data(), ob.tau_m.data(), sizeof(double) * robot().k), 0) << a->name();
      if (dza.size() > 0) {
        ASSERT_EQ(std::memcmp(dza.data(), dzb.data(), sizeof(double) * dza.size()), 0) << a->name();
      }
    }
  }
}

TEST(Controllers, SafeStateOnBadSensorValues) {
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity(), 1e12, -1e9};
  std::mt19937_64 rng(3);
  for (const Case& cs : kCases) {
    for (int channel = 0; channel < 4; ++channel) {
      for (const double v : bad) {
        auto c = make_controller(robot(), params(cs.kind, cs.form));
        Sensors s = plausible(rng);
        Reference r(robot().k);
        Command out(robot().k);
        Eigen::VectorXd z = Eigen::VectorXd::Zero(continuous_state_size(*c)), dz = z;
        c->reset(s);
        sample(*c, 0.0, s, r, z, dz, out);
        ASSERT_EQ(out.faults, 0u) << c->name();
        const Sensors good = s;
        Eigen::VectorXd* ch[] = {&s.theta, &s.dtheta, &s.q, &s.dq};
        (*ch[channel])[channel] = v;
        sample(*c, 1e-3, s, r, z, dz, out);
        const std::uint32_t expected = std::isfinite(v) ? kFaultSensorOutOfRange : kFaultSensorNonFinite;
        EXPECT_EQ(out.faults, expected) << c->name() << " channel " << channel << " value " << v;
        EXPECT_TRUE(out.tau_m.allFinite()) << c->name();
        EXPECT_EQ(c->faults(), expected);
        // latched: good data again does not clear it
        sample(*c, 2e-3, good, r, z, dz, out);
        EXPECT_EQ(out.faults, expected);
        EXPECT_TRUE(out.tau_m.allFinite());
        // safe state: last valid gravity compensation minus damping D_a θ̇
        Data d(robot());
        QbarData qd(robot());
        reset_qbar(qd, good.theta);
        solve_qbar(robot(), qd, good.theta, good.dtheta);
        const Eigen::VectorXd expected_tau = qd.g - (default_params(robot()).D_a.array() * good.dtheta.array()).matrix();
        EXPECT_LT((out.tau_m - expected_tau).lpNorm<Eigen::Infinity>(), psmc::tol::safe_state_recomputed) << c->name();
        // recovers on reset
        c->reset(good);
        sample(*c, 3e-3, good, r, z, dz, out);
        EXPECT_EQ(out.faults, 0u);
      }
    }
  }
}

TEST(Controllers, SafeStateOnBadReference) {
  auto c = make_controller(robot(), params(Kind::psmc));
  std::mt19937_64 rng(4);
  const Sensors s = plausible(rng);
  Reference r(robot().k);
  Command out(robot().k);
  c->reset(s);
  r.q_d[2] = std::numeric_limits<double>::quiet_NaN();
  c->update(0.0, c->period(), s, r, out);
  EXPECT_EQ(out.faults, kFaultReferenceNonFinite);
  EXPECT_TRUE(out.tau_m.allFinite());
}

TEST(Controllers, SafeStateWhenNewtonRaphsonDoesNotConverge) {
  ControllerParams p = params(Kind::psmc);
  p.qbar.r_max = 1;  // one step cannot reach 1e-12 from a cold start far from q̄
  auto c = make_controller(robot(), p);
  Sensors s(robot().k);
  Reference r(robot().k);
  Command out(robot().k);
  c->reset(s);
  c->update(0.0, c->period(), s, r, out);
  EXPECT_EQ(out.faults, 0u);
  s.theta << 0.0, 0.0, 0.0, 2.5;  // elbow far from the warm start: Newton needs several steps
  s.q = s.theta;
  c->update(1e-3, c->period(), s, r, out);
  EXPECT_EQ(out.faults, kFaultQbarNotConverged);
  EXPECT_TRUE(out.tau_m.allFinite());
  EXPECT_EQ(out.nr_iterations, 1);
}

TEST(Controllers, PositionTorqueNeverExceedsGamma) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (const Case& cs : kCases) {
    if (cs.kind == Kind::tomei) continue;  // Tomei's law has no torque limit (docs/method.md §4)
    auto c = make_controller(robot(), params(cs.kind, cs.form));
    Command out(robot().k);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(continuous_state_size(*c)), dz = z;
    Sensors s = plausible(rng);
    c->reset(s);
    Reference r(robot().k);
    for (int n = 0; n < 2000; ++n) {
      for (int i = 0; i < robot().k; ++i) r.q_d[i] = u(rng), r.dq_d[i] = u(rng);
      s = plausible(rng);
      if (continuous_form(*c)) z.setRandom();
      sample(*c, n * 1e-3, s, r, z, dz, out);
      ASSERT_EQ(out.faults, 0u);
      ASSERT_TRUE((out.tau_c.array().abs() <= robot().Gamma.array()).all()) << c->name();
      ASSERT_TRUE(out.tau_m.allFinite());
    }
  }
}

TEST(Controllers, FeedbackLinearisationGivesEq22) {
  // Static link (q̇ = 0) in equilibrium with the spring (q̄ = q exactly) and D_a = 0: the
  // closed transmission must follow φ̈ + Ǩφ + Ďφ̇ = v, v = B⁻¹τ_r − K_φφ − K_φ̇φ̇ − K_τI τ̃_I (eq. 21–28).
  const Model& m = robot();
  ControllerParams p = params(Kind::psmc);
  p.D_a.setZero();
  auto c = make_controller(m, p);
  const LqDesign lq = design_lq(m.K_t, m.D_t, m.B, p.lq);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Data d(m);
  double worst = 0.0;
  for (int n = 0; n < 500; ++n) {
    Sensors s(m.k);
    for (int i = 0; i < m.k; ++i) s.q[i] = u(rng), s.dtheta[i] = u(rng);
    gravity(m, d, s.q);
    s.theta = s.q + (d.g.array() / m.K_t.array()).matrix();
    c->reset(s);
    Reference r(m.k);
    for (int i = 0; i < m.k; ++i) r.q_d[i] = s.q[i] + 0.05 * u(rng);
    Command out(m.k);
    c->update(0.0, c->period(), s, r, out);
    ASSERT_LT((out.qbar - s.q).lpNorm<Eigen::Infinity>(), psmc::tol::qbar_at_equilibrium);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.k);
    flexible_joint_accelerations(m, d, s.q, s.theta, s.dq, s.dtheta, out.tau_m, zero);
    const Eigen::ArrayXd phi = (s.theta - s.q).array(), dphi = (s.dtheta - s.dq).array();
    const Eigen::ArrayXd ddphi = (d.ddtheta - d.ddq).array();
    const Eigen::ArrayXd v = out.tau_r.array() / m.B.array() - lq.K_phi.array() * phi - lq.K_dphi.array() * dphi -
                             lq.K_tauI.array() * out.tau_I.array();
    const Eigen::ArrayXd lhs = ddphi + m.K_t.array() / m.B.array() * phi + m.D_t.array() / m.B.array() * dphi;
    worst = std::max(worst, ((lhs - v).abs() / (1.0 + v.abs())).maxCoeff());
  }
  EXPECT_LT(worst, psmc::tol::feedback_linearisation);
}

TEST(Controllers, TorqueLoopTracksReference) {
  // Free arm, PD position loop: the LQ loop with integral action makes the measured τ_t
  // follow τ_r. Plant (eq. 3–5) integrated here with RK4, 10 sub-steps per sample.
  // (With the link clamped instead, the FL term B M⁻¹(q̄) τ_t turns into positive feedback
  // wherever M_ii < B_i — joint 3 of compact4 — see docs/controllers.md.)
  const Model& m = robot();
  ControllerParams p = params(Kind::pd);
  auto c = make_controller(m, p);
  Sensors s(m.k);
  Reference r(m.k);
  r.q_d << 0.3, -0.2, 0.1, 0.4;
  Command out(m.k);
  c->reset(s);
  Data d(m);
  const int k = m.k;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4 * k), k1(4 * k), k2(4 * k), k3(4 * k), k4(4 * k), xs(4 * k);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(k);
  const double T = p.T, h = T / 10;
  double worst_late = 0.0;
  for (int n = 0; n < 8000; ++n) {
    s.q = x.segment(0, k), s.theta = x.segment(k, k), s.dq = x.segment(2 * k, k), s.dtheta = x.segment(3 * k, k);
    c->update(n * T, c->period(), s, r, out);
    ASSERT_EQ(out.faults, 0u);
    if (n > 7000) worst_late = std::max(worst_late, (out.tau_t - out.tau_r).lpNorm<Eigen::Infinity>());
    for (int j = 0; j < 10; ++j) {
      flexible_joint_derivative(m, d, x, out.tau_m, zero, k1);
      xs = x + 0.5 * h * k1;
      flexible_joint_derivative(m, d, xs, out.tau_m, zero, k2);
      xs = x + 0.5 * h * k2;
      flexible_joint_derivative(m, d, xs, out.tau_m, zero, k3);
      xs = x + h * k3;
      flexible_joint_derivative(m, d, xs, out.tau_m, zero, k4);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  // settled: the transmission torque equals the reference to a small fraction of it
  EXPECT_GT(out.tau_r.norm(), 1.0);
  EXPECT_LT(worst_late, psmc::tol::torque_loop_settled * out.tau_r.norm());
  // and the link reached the PD's target (K_I = 0: q̄ → q_d up to the saturated PD's static error)
  EXPECT_LT((x.segment(0, k) - r.q_d).lpNorm<Eigen::Infinity>(), psmc::tol::pd_static_error);
}

// Reset at a static equilibrium (θ = q + K_t⁻¹ g(q), at rest, q_d = q): the first sample's τ_m is
// the holding torque g(q), in both forms and for both position laws, because the integral of
// eq. (31) starts at the value that balances the deflection feedback (docs/controllers.md,
// "Start"). Started at τ̃_I = 0 the first τ_m would differ from g by B K_φ φ (about 1 N m here).
TEST(Controllers, ResetAtAStaticEquilibriumOutputsTheHoldingTorque) {
  const Model& m = robot();
  const int k = m.k;
  Data d(m);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (const Case& c : kCases) {
    if (c.kind == Kind::tomei) continue;  // no torque loop
    auto ctrl = make_controller(m, params(c.kind, c.form));
    for (int trial = 0; trial < 5; ++trial) {
      Sensors s(k);
      for (int i = 0; i < k; ++i) s.q[i] = u(rng);
      const Eigen::VectorXd g = gravity(m, d, s.q);
      s.theta = s.q + (g.array() / m.K_t.array()).matrix();
      Reference r(k);
      r.q_d = s.q;
      Command out(k);
      ctrl->reset(s);
      Eigen::VectorXd z(continuous_state_size(*ctrl)), dz(z.size());
      if (ContinuousForm* f = continuous_form(*ctrl)) f->initial_state(z);
      sample(*ctrl, 0.0, s, r, z, dz, out);
      ASSERT_EQ(out.faults, 0u);
      EXPECT_GT(g.lpNorm<Eigen::Infinity>(), 1.0);  // a pose that loads the springs
      for (int i = 0; i < k; ++i)
        EXPECT_NEAR(out.tau_m[i], g[i], psmc::tol::bumpless_start * (1.0 + std::abs(g[i])))
            << ctrl->name() << " joint " << i + 1 << " at q = " << s.q.transpose();
    }
  }
}

TEST(ControllerParams, YamlOverridesAndErrors) {
  const Model& m = robot();
  auto parse = [&](const std::string& text) {
    return io::parse_controller_params(io::load_yaml_string(text, "params.yaml"), m, default_params(m));
  };
  const ControllerParams p = parse("kind: pd\nK_P: 150\nlambda: [0.1, 0.2, 0.3, 0.4]\nlq: {mu: 2}\n");
  EXPECT_EQ(p.kind, Kind::pd);
  EXPECT_EQ(p.K_P, Eigen::Vector4d::Constant(150));
  EXPECT_EQ(p.lambda, Eigen::Vector4d(0.1, 0.2, 0.3, 0.4));
  EXPECT_EQ(p.lq.mu, 2.0);
  using testing::HasSubstr;
  auto msg = [&](const std::string& text) {
    try {
      parse(text);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(msg("K_Q: 1\n"), HasSubstr("unknown key 'K_Q'"));
  EXPECT_THAT(msg("K_P: [1, 2]\n"), HasSubstr("expected 4 values"));
  EXPECT_THAT(msg("K_P: abc\n"), HasSubstr("K_P"));
  EXPECT_THAT(msg("Gamma: 0\n"), HasSubstr("Gamma"));
  EXPECT_THAT(msg("K_P: 0\nK_D: 0\nK_I: 0\n"), HasSubstr("K_A"));
  EXPECT_THAT(msg("form: continuous\nlambda: 0\n"), HasSubstr("lambda"));
  EXPECT_THAT(msg("kind: lqr\n"), HasSubstr("expected psmc, pd or tomei"));
  EXPECT_THAT(msg("T: -1\n"), HasSubstr("T"));
  EXPECT_THAT(msg("lq: {r: 0}\n"), HasSubstr("lq"));
  EXPECT_THAT(msg("K_P: 1\n"), HasSubstr("no error"));
  EXPECT_THAT(msg("K_P: 1\n"), testing::Not(HasSubstr("params.yaml: K_P")));
  EXPECT_THAT(msg("Gamma: -3\n"), HasSubstr("params.yaml"));
}

TEST(Controllers, DiscreteStateRoundTrip) {
  // set_discrete_state(get_discrete_state()) continues the run bit-identically
  std::mt19937_64 rng(11);
  auto a = make_controller(robot(), params(Kind::psmc));
  auto b = make_controller(robot(), params(Kind::psmc));
  Reference r(robot().k);
  r.q_d.setConstant(0.4);
  Command oa(robot().k), ob(robot().k);
  Sensors s = plausible(rng);
  a->reset(s);
  for (int n = 0; n < 50; ++n) a->update(n * 1e-3, a->period(), plausible(rng), r, oa);
  ASSERT_EQ(discrete_state(*a)->discrete_state_size(), 4 * robot().k);
  Eigen::VectorXd st(discrete_state(*a)->discrete_state_size());
  discrete_state(*a)->get_discrete_state(st);
  EXPECT_GT(st.norm(), 0.0);
  const Sensors next = plausible(rng);
  b->reset(next);
  discrete_state(*b)->set_discrete_state(st);
  // one update to converge b's q̄ warm start does not change the result (q̄ is unique)
  a->update(0.05, a->period(), next, r, oa);
  b->update(0.05, b->period(), next, r, ob);
  EXPECT_LT((oa.tau_m - ob.tau_m).lpNorm<Eigen::Infinity>(), psmc::tol::state_transfer);
}

TEST(ControllersRealTime, StagedGainsAreTakenAtTheNextSampleAndMatchAControllerConfiguredWithThem) {
  // a: runs with the paper's gains, gets new ones staged after sample 49; b: configured with
  // the new gains, given a's state. From sample 50 on both must compute the same τ_m.
  for (Kind kind : {Kind::psmc, Kind::pd, Kind::tomei}) {
    std::mt19937_64 rng(13);
    const ControllerParams p = params(kind);
    ControllerParams p2 = p;
    p2.K_P *= 1.3;
    p2.K_D *= 0.8;
    p2.lambda *= 0.5;
    p2.D_a *= 0.5;
    p2.Gamma *= 0.9;
    auto a = make_controller(robot(), p);
    auto b = make_controller(robot(), p2);
    Reference r(robot().k);
    r.q_d.setConstant(0.4);
    Command oa(robot().k), ob(robot().k);
    a->reset(plausible(rng));
    for (int n = 0; n < 50; ++n) a->update(n * 1e-3, 1e-3, plausible(rng), r, oa);
    ASSERT_TRUE(a->set_gains(gains_of(p2)));
    // staged, not yet in use; a second set cannot be staged until it is taken
    EXPECT_EQ(a->gains().K_P, p.K_P);
    EXPECT_FALSE(a->set_gains(gains_of(p)));
    const Sensors next = plausible(rng);
    b->reset(next);
    if (DiscreteState* sa = discrete_state(*a)) {
      Eigen::VectorXd st(sa->discrete_state_size());
      sa->get_discrete_state(st);
      discrete_state(*b)->set_discrete_state(st);
    }
    a->update(0.05, 1e-3, next, r, oa);
    b->update(0.05, 1e-3, next, r, ob);
    EXPECT_EQ(a->gains().K_P, p2.K_P);
    EXPECT_EQ(a->safe_damping(), b->safe_damping());
    EXPECT_LT((oa.tau_m - ob.tau_m).lpNorm<Eigen::Infinity>(), psmc::tol::state_transfer) << a->name();
    // taken: the slot is free again
    EXPECT_TRUE(a->set_gains(gains_of(p)));
  }
}

TEST(ControllersRealTime, InvalidGainsAreRefusedWithTheKeyAndChangeNothing) {
  using testing::HasSubstr;
  auto c = make_controller(robot(), params(Kind::psmc));
  ControllerGains g = gains_of(params(Kind::psmc));
  g.lambda[2] = -1.0;
  try {
    c->set_gains(g);
    ADD_FAILURE() << "negative lambda accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("lambda"));
  }
  g = gains_of(params(Kind::psmc));
  g.K_P.resize(3);
  EXPECT_THROW(c->set_gains(g), InputError);
  // nothing was staged: a valid set still can be
  EXPECT_TRUE(c->set_gains(gains_of(params(Kind::psmc))));
}

TEST(ControllersRealTime, APeriodOutsideTheToleranceIsReportedAndTheLawKeepsT) {
  for (Kind kind : {Kind::psmc, Kind::tomei}) {
    auto a = make_controller(robot(), params(kind));
    auto b = make_controller(robot(), params(kind));
    std::mt19937_64 rng(17);
    Reference r(robot().k);
    r.q_d.setConstant(0.2);
    Command oa(robot().k), ob(robot().k);
    const Sensors s0 = plausible(rng);
    a->reset(s0);
    b->reset(s0);
    const double T = a->period();
    const double tol = params(kind).period_tolerance;
    const double periods[] = {T, T * (1 + 0.9 * tol), T * (1 - 0.9 * tol), T * (1 + 1.1 * tol), 0.5 * T,
                              0.0, -T, std::numeric_limits<double>::quiet_NaN(), 3 * T};
    const bool mismatch[] = {false, false, false, true, true, true, true, true, true};
    long expected = 0;
    for (int n = 0; n < 9; ++n) {
      const Sensors s = plausible(rng);
      a->update(n * T, periods[n], s, r, oa);
      b->update(n * T, T, s, r, ob);
      EXPECT_EQ(oa.period_mismatch, mismatch[n]) << "period " << periods[n];
      expected += mismatch[n];
      EXPECT_EQ(a->period_mismatches(), expected);
      // reported, not used: the output is that of the exact period, and no fault latches
      EXPECT_EQ(oa.tau_m, ob.tau_m);
      EXPECT_EQ(oa.faults, 0u);
    }
    a->reset(s0);
    EXPECT_EQ(a->period_mismatches(), 0);
  }
}

TEST(ControllersRealTime, WrongSizesLatchAFaultInsteadOfReadingOutOfBounds) {
  for (const Case& cs : kCases) {
    auto c = make_controller(robot(), params(cs.kind, cs.form));
    std::mt19937_64 rng(19);
    const Sensors good = plausible(rng);
    Reference r(robot().k);
    Command out(robot().k);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(continuous_state_size(*c)), dz = z;
    // reset with short sensors: faulted from the start, gravity of the cold start as safe output
    c->reset(Sensors(robot().k - 1));
    EXPECT_EQ(c->faults(), kFaultSizeMismatch) << c->name();
    c->reset(good);
    EXPECT_EQ(c->faults(), 0u);
    sample(*c, 0.0, good, r, z, dz, out);
    ASSERT_EQ(out.faults, 0u) << c->name();
    // a short reference, then a long sensor vector: the fault latches, the command stays sized
    sample(*c, 1e-3, good, Reference(robot().k - 1), z, dz, out);
    EXPECT_NE(out.faults & kFaultSizeMismatch, 0u) << c->name();
    EXPECT_EQ(out.tau_m.size(), robot().k);
    EXPECT_TRUE(out.tau_m.allFinite());
    Sensors big(robot().k + 2);
    sample(*c, 2e-3, big, r, z, dz, out);
    EXPECT_NE(c->faults() & kFaultSizeMismatch, 0u);
    // a command of the wrong size is not written into
    Command small(robot().k - 1);
    small.tau_m.setConstant(42.0);
    sample(*c, 3e-3, good, r, z, dz, small);
    EXPECT_EQ(small.tau_m, Eigen::VectorXd::Constant(robot().k - 1, 42.0));
    EXPECT_NE(small.faults & kFaultSizeMismatch, 0u);
    if (continuous_form(*c)) {
      // a state vector of the wrong size
      c->reset(good);
      Eigen::VectorXd z_short = Eigen::VectorXd::Zero(std::max(0, continuous_state_size(*c) - 1)), dz_short = z_short;
      if (continuous_state_size(*c) > 0) {
        continuous_form(*c)->evaluate(0.0, good, r, z_short, dz_short, out);
        EXPECT_NE(out.faults & kFaultSizeMismatch, 0u) << c->name();
      }
    }
  }
}
