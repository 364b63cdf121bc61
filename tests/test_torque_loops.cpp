// Safe contact (docs/model.md "Actuator limits", docs/controllers.md "Torque loops" and
// "Anti-wind-up", docs/stability.md "Clamped mode"): the actuator envelope against its closed
// form, both plants applying it, the integral held at the limit and unwinding after it, the
// passive torque loop through the clamp on three arms, and the clamped-mode spectral radius of
// both torque loops over random robots and clamp stiffnesses.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "psmc/analysis/stability.hpp"
#include "psmc/control/controller.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/experiments/loop_guard.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "psmc/sim/mujoco/mujoco_plant.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"

using namespace psmc;

namespace {

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";
using TL = ControllerParams::TorqueLoop;

// compact4 with every motor limited to tau_max and, if finite, the no-load speed w0 and knee wk.
Model limited(double tau_max, double w0 = INFINITY, double wk = INFINITY) {
  Model m = io::load_default_robot();
  m.tau_m_max = Eigen::VectorXd::Constant(m.k, tau_max);
  m.dtheta_max = Eigen::VectorXd::Constant(m.k, w0);
  m.dtheta_knee = Eigen::VectorXd::Constant(m.k, wk);
  return m;
}

// ½ φᵀ K_t φ of a log row.
double transmission_energy(const Model& m, const SimLog& log, long row) {
  double e = 0.0;
  for (int j = 0; j < m.k; ++j) {
    const double phi = log.at(row, SimLog::column(j, 3)) - log.at(row, SimLog::column(j, 1));
    e += 0.5 * m.K_t[j] * phi * phi;
  }
  return e;
}

}  // namespace

TEST(ActuatorLimits, EnvelopeIsTheTorqueSpeedLineOfTheDocs) {
  // τ_max = 10, ω₀ = 8, ω_k = 4: flat to 4 rad/s, then 10 (8 − |θ̇|)/4 while motoring, 0 beyond 8
  const Model m = limited(10.0, 8.0, 4.0);
  struct Case {
    double dtheta, lo, hi;
  };
  for (const Case c : {Case{0.0, -10, 10}, Case{2.0, -10, 10}, Case{4.0, -10, 10}, Case{6.0, -10, 5},
                       Case{-6.0, -5, 10}, Case{7.0, -10, 2.5}, Case{8.0, -10, 0}, Case{20.0, -10, 0},
                       Case{-20.0, 0, 10}}) {
    const MotorTorqueRange r = motor_torque_range(m, 0, c.dtheta);
    EXPECT_NEAR(r.lo, c.lo, tol::few_ulps * 10) << c.dtheta;
    EXPECT_NEAR(r.hi, c.hi, tol::few_ulps * 10) << c.dtheta;
  }
  // a command inside passes bit for bit, one outside is clamped and counted, NaN passes uncounted
  Eigen::VectorXd dtheta(4), cmd(4), out(4);
  dtheta << 0.0, 6.0, -6.0, 0.0;
  cmd << 3.141592653589793, 7.0, -7.0, NAN;
  EXPECT_EQ(apply_motor_limits(m, dtheta, cmd, out), 2);
  EXPECT_EQ(out[0], cmd[0]);
  EXPECT_EQ(out[1], 5.0);
  EXPECT_EQ(out[2], -5.0);
  EXPECT_TRUE(std::isnan(out[3]));
  // a model without limits (empty vectors, or +∞ from a file without the keys) clamps nothing
  Model free = io::load_default_robot();
  free.tau_m_max.resize(0), free.dtheta_max.resize(0), free.dtheta_knee.resize(0);
  EXPECT_FALSE(has_motor_limits(free));
  cmd << 1e9, -1e9, 1e9, -1e9;
  EXPECT_EQ(apply_motor_limits(free, dtheta, cmd, out), 0);
  EXPECT_EQ(out, cmd);
  EXPECT_TRUE(has_motor_limits(io::load_default_robot()));
}

TEST(ActuatorLimits, ActuatorFileKeysAreCheckedWithTheirNames) {
  const std::string head = "actuators:\n";
  auto entry = [](const std::string& extra) {
    return "  - {joint: shoulder_flexion, K_t: 188, D_t: 2, B: 0.6, D_m: 1, torque_limit: 30" + extra + "}\n"
           "  - {joint: shoulder_abduction, K_t: 188, D_t: 2, B: 0.6, D_m: 1, torque_limit: 30}\n"
           "  - {joint: upper_arm_rotation, K_t: 103, D_t: 1, B: 0.1, D_m: 0.5, torque_limit: 15}\n"
           "  - {joint: elbow_flexion, K_t: 103, D_t: 1, B: 0.1, D_m: 0.5, torque_limit: 15}\n";
  };
  const Model base = io::load_urdf_chain(std::string(PSMC_SOURCE_DIR) + "/models/compact4.urdf");
  Model m = base;
  io::parse_actuators(m, head + entry(", motor_torque_limit: 90, motor_speed_limit: 12, motor_speed_knee: 3"), "a.yaml");
  EXPECT_EQ(m.tau_m_max[0], 90.0);
  EXPECT_EQ(m.dtheta_max[0], 12.0);
  EXPECT_EQ(m.dtheta_knee[0], 3.0);
  EXPECT_TRUE(std::isinf(m.tau_m_max[1]) && std::isinf(m.dtheta_max[1]));
  m = base;
  // the knee defaults to half the no-load speed
  io::parse_actuators(m, head + entry(", motor_speed_limit: 12"), "a.yaml");
  EXPECT_EQ(m.dtheta_knee[0], 6.0);
  for (auto [extra, needle] : {std::pair{", motor_torque_limit: -1", "actuators[0].motor_torque_limit"},
                               {", motor_speed_limit: 0", "actuators[0].motor_speed_limit"},
                               {", motor_speed_knee: 1", "needs motor_speed_limit"},
                               {", motor_speed_limit: 5, motor_speed_knee: 5", "actuators[0].motor_speed_knee"}}) {
    m = base;
    try {
      io::parse_actuators(m, head + entry(extra), "a.yaml");
      ADD_FAILURE() << "accepted " << extra;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("a.yaml"), std::string::npos) << e.what();
    }
  }
  // a model built in code with a wrong size or a bad knee is refused by check_model
  m = limited(10.0, 8.0, 9.0);
  EXPECT_FALSE(check_model(m).ok());
  m = limited(10.0);
  m.tau_m_max.resize(2);
  EXPECT_FALSE(check_model(m).ok());
}

TEST(ActuatorLimits, BothPlantsDeliverOnlyTheEnvelope) {
  // a held command far beyond the limit, from rest at a pose: the motors accelerate past the knee,
  // so the flat limit and the derating both act. MuJoCo's plant (ctrlrange + its passive callback)
  // must follow ours; without limits the motion is another one.
  const Model m = limited(20.0, 3.0, 1.0);
  Model free = m;
  free.tau_m_max.resize(0), free.dtheta_max.resize(0), free.dtheta_knee.resize(0);
  IntegratorOptions opt;
  opt.substeps = 10;
  FlexibleJointPlant own(m, opt), own_free(free, opt);
  MujocoPlant mj(m, opt);
  Eigen::VectorXd q0(4);
  q0 << 0.2, -0.1, 0.3, 0.5;
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(16);
  x0.head(4) = q0;
  x0.segment(4, 4) = q0;
  Eigen::VectorXd x_own = x0, x_mj = x0, x_free = x0, tau(4);
  tau << 200.0, -200.0, 100.0, -100.0;
  const double T = 1e-3;
  double worst = 0.0, apart = 0.0, fastest = 0.0;
  for (int n = 0; n < 400; ++n) {
    own.advance(n * T, T, tau, x_own);
    mj.advance(n * T, T, tau, x_mj);
    own_free.advance(n * T, T, tau, x_free);
    worst = std::max(worst, (x_own - x_mj).head(8).lpNorm<Eigen::Infinity>());
    apart = std::max(apart, (x_own - x_free).head(8).lpNorm<Eigen::Infinity>());
    fastest = std::max(fastest, x_own.tail(4).lpNorm<Eigen::Infinity>());
  }
  EXPECT_LT(worst, tol::plant_agreement);
  EXPECT_GT(apart, 0.1);
  // the motors passed the knee, so the derating acted (the springs may drive them past ω₀)
  EXPECT_GT(fastest, 1.0);
}

TEST(ActuatorLimits, AppliedTorqueOfAClosedLoopRunStaysInsideTheEnvelope) {
  // the clamp on the torque loop of eq. (31) asks for far more than compact4's motors give
  Scenario sc = io::load_scenario(kScenarios + "/clamp.yaml", {"controller.torque_loop=fl_lq"});
  const ScenarioResult r = run_scenario(sc);
  const SimLog& log = r.sim.log;
  double worst_excess = 0.0, peak_cmd = 0.0;
  long clamped = 0;
  for (long i = 0; i < log.rows; ++i)
    for (int j = 0; j < sc.model.k; ++j) {
      const double applied = log.at(i, SimLog::column(j, 9)), cmd = log.at(i, SimLog::column(j, 10));
      const MotorTorqueRange e = motor_torque_range(sc.model, j, log.at(i, SimLog::column(j, 4)));
      worst_excess = std::max({worst_excess, applied - e.hi, e.lo - applied});
      peak_cmd = std::max(peak_cmd, std::abs(cmd));
      clamped += applied != cmd;
    }
  EXPECT_LE(worst_excess, 0.0);
  EXPECT_GT(peak_cmd, 2.0 * sc.model.tau_m_max[0]);
  EXPECT_GT(clamped, 100);
  // metrics: the applied peak is at most the limit, the commanded one beyond it, and saturation counted
  const RunMetrics& mt = r.metrics;
  EXPECT_LE(mt.joints[0].peak_tau_m, sc.model.tau_m_max[0]);
  EXPECT_GT(mt.joints[0].peak_tau_m_commanded, sc.model.tau_m_max[0]);
  EXPECT_GT(mt.joints[0].saturated_samples, 0);
}

TEST(AntiWindup, IntegralHeldAtTheLimitAndUnwindsAfter) {
  // the motor held at its limit: fixed sensors with τ_r − τ_t > 0 the motor cannot reach.
  // Unlimited, τ̃_I grows by T (τ_r − τ_t) every sample; limited, it stays bounded, and it
  // unwinds at once when τ_t passes τ_r.
  const Model lim = limited(8.0);
  Model free = lim;
  free.tau_m_max.resize(0), free.dtheta_max.resize(0), free.dtheta_knee.resize(0);
  ControllerParams p = paper_params(lim);
  p.kind = ControllerParams::Kind::pd;
  for (const ControllerParams::Form form : {ControllerParams::Form::discrete}) {
    p.form = form;
    auto c_lim = make_controller(lim, p), c_free = make_controller(free, p);
    Sensors s(4);
    Reference r(4);
    r.q_d << 1.0, 1.0, 1.0, 1.0;  // far: τ_c = Γ on every joint
    Command o_lim(4), o_free(4);
    c_lim->reset(s);
    c_free->reset(s);
    double tau_I_first = 0.0;
    for (int n = 0; n < 3000; ++n) {
      c_lim->update(n * p.T, p.T, s, r, o_lim);
      c_free->update(n * p.T, p.T, s, r, o_free);
      ASSERT_EQ(o_lim.faults, 0u);
      if (n == 0) tau_I_first = o_lim.tau_I[0];
    }
    // unlimited: 3000 samples of T (τ_r − τ_t) ≈ 3 s · (Γ + g); limited: never past the first sample
    EXPECT_GT(std::abs(o_free.tau_I[0]), 50.0);
    EXPECT_LE(std::abs(o_lim.tau_I[0]), std::abs(tau_I_first) + tol::few_ulps);
    EXPECT_GT(std::abs(o_lim.tau_m[0]), lim.tau_m_max[0]);
    // released: the link deflected past the torque asked (τ_t > τ_r) → the integral moves back
    const double before = o_lim.tau_I[0];
    s.theta << 0.5, 0.5, 0.5, 0.5;
    c_lim->update(3000 * p.T, p.T, s, r, o_lim);
    EXPECT_LT(o_lim.tau_I[0], before);
  }
  // the continuous form: dτ̃_I/dt = 0 on a joint held at its limit, τ_r − τ_t without limits
  p.form = ControllerParams::Form::continuous;
  for (const Model* m : std::initializer_list<const Model*>{&lim, &free}) {
    auto c = make_controller(*m, p);
    Sensors s(4);
    Reference r(4);
    r.q_d << 1.0, 1.0, 1.0, 1.0;
    Command o(4);
    c->reset(s);
    ContinuousForm* f = continuous_form(*c);
    ASSERT_NE(f, nullptr);
    const Eigen::VectorXd z = Eigen::VectorXd::Zero(f->state_size());
    Eigen::VectorXd dz(f->state_size());
    f->evaluate(0.0, s, r, z, dz, o);
    ASSERT_EQ(o.faults, 0u);
    if (m == &lim) EXPECT_EQ(dz[8], 0.0);
    else EXPECT_NEAR(dz[8], o.tau_r[0] - o.tau_t[0], tol::few_ulps * 100);
  }
}

namespace {

// The clamp scenario of `file` (a shipped scenario with the forearm clamped) with `kind` and
// torque loop `tl`; returns the run and the largest transmission energy while clamped.
struct ClampRun {
  ScenarioResult result;
  double energy_clamped = 0.0;   // max ½ φᵀ K_t φ over the clamp window [J]
  double energy_bound = 0.0;     // Σ (Γ_i + max |g_i|)² / K_t,i: twice the energy of the static torque [J]
  double motor_speed_clamped = 0.0;  // max |θ̇| over the clamp window [rad/s]
};

ClampRun clamp_run(const Scenario& sc) {
  ClampRun out;
  out.result = run_scenario(sc);
  const SimLog& log = out.result.sim.log;
  const Interaction& it = sc.interaction.items.at(0);
  for (long i = 0; i < log.rows; ++i) {
    const double t = log.at(i, 0);
    if (!(t >= it.window.start && t < it.window.end)) continue;
    out.energy_clamped = std::max(out.energy_clamped, transmission_energy(sc.model, log, i));
    for (int j = 0; j < sc.model.k; ++j)
      out.motor_speed_clamped = std::max(out.motor_speed_clamped, std::abs(log.at(i, SimLog::column(j, 4))));
  }
  // the static torque the passive loop can hold against a clamp: Γ + g, g bounded over the log's poses
  Data d(sc.model);
  Eigen::VectorXd g_max = Eigen::VectorXd::Zero(sc.model.k), q(sc.model.k);
  for (long i = 0; i < log.rows; i += 10) {
    for (int j = 0; j < sc.model.k; ++j) q[j] = log.at(i, SimLog::column(j, 1));
    g_max = g_max.cwiseMax(gravity(sc.model, d, q).cwiseAbs());
  }
  for (int j = 0; j < sc.model.k; ++j) {
    const double tau = std::min(sc.controller.Gamma[j], 1e6) + g_max[j];
    out.energy_bound += tau * tau / sc.model.K_t[j];
  }
  return out;
}

// A clamp on the forearm of one of the big arms, from one of their scenarios: the forearm held
// from 0.8 s to 2.5 s while joint 1 is commanded +0.3 rad (1.0–1.3 s), as in clamp.yaml.
Scenario big_arm_clamp(const std::string& file, const std::string& body, const std::string& reference,
                       const std::string& kind, TL tl) {
  return io::load_scenario(kScenarios + "/" + file,
                           {"controller.kind=" + kind,
                            std::string("controller.torque_loop=") + (tl == TL::passive ? "passive" : "fl_lq"),
                            "duration=3.5", "reference=" + reference,
                            "interaction=[{type: clamp, name: hand, body: " + body +
                                ", point: [0, 0, 0.1], stiffness: 20000, damping: 200, window: [0.8, 2.5]}]"});
}

}  // namespace

TEST(PassiveTorqueLoop, ClampRunsToTheEndOnCompact4AndFlLqDoesNot) {
  for (const char* kind : {"pd_noi", "pd", "psmc"}) {
    std::vector<std::string> sets = {std::string("controller.kind=") + (std::string(kind) == "psmc" ? "psmc" : "pd")};
    if (std::string(kind) == "pd_noi") sets.push_back("controller.K_I=0");
    sets.push_back("controller.torque_loop=passive");
    const Scenario passive = io::load_scenario(kScenarios + "/clamp.yaml", sets);
    sets.back() = "controller.torque_loop=fl_lq";
    const Scenario fl_lq = io::load_scenario(kScenarios + "/clamp.yaml", sets);
    const ClampRun a = clamp_run(passive), b = clamp_run(fl_lq);
    // passive: no fault, to the end, the transmissions hold at most the static torque's energy
    EXPECT_EQ(a.result.sim.health().status, RunStatus::ok) << kind;
    EXPECT_EQ(a.result.sim.faults, 0u) << kind;
    EXPECT_LT(a.energy_clamped, a.energy_bound) << kind;
    EXPECT_LT(a.motor_speed_clamped, 1.0) << kind;
    // fl_lq (expected, docs/controllers.md): the held loop is unstable; the motors' limits turn
    // the divergence into a saturated limit cycle, the motors swinging against the held link
    EXPECT_GT(b.motor_speed_clamped, 5.0) << kind;
    EXPECT_GT(b.result.metrics.joints[0].saturated_samples, 500) << kind;
    EXPECT_LT(a.result.metrics.joints[0].saturated_samples, 20) << kind;
  }
}

TEST(PassiveTorqueLoop, ClampRunsToTheEndOnTheBigArms) {
  const char* ref6 = "[[0, {type: ramp, start: 1.0, slope: 1.0, end: 1.3}], -1.2, 1.4, -1.77, -1.5708, 0]";
  const char* ref7 = "[[0, {type: ramp, start: 1.0, slope: 1.0, end: 1.3}], -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]";
  for (auto [file, body, ref] : {std::tuple{"sea6_push.yaml", "forearm_link", ref6}, {"sea7_wall.yaml", "panda_link5", ref7}}) {
    for (const char* kind : {"pd", "psmc"}) {
      const Scenario sc = big_arm_clamp(file, body, ref, kind, TL::passive);
      const ClampRun a = clamp_run(sc);
      EXPECT_EQ(a.result.sim.health().status, RunStatus::ok) << file << " " << kind;
      EXPECT_EQ(a.result.sim.faults, 0u) << file << " " << kind;
      EXPECT_LT(a.energy_clamped, a.energy_bound) << file << " " << kind;
    }
  }
}

TEST(ClampedMode, PassiveIsStableAndFlLqFailsWhereTheLinkIsLighterThanTheMotor) {
  // random 3- and 4-joint chains with the paper-like gains scaled to their actuators, held at a
  // random pose by clamps from 1e2 to 1e6 N m/rad
  int predicted = 0, confirmed = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const int k = 3 + static_cast<int>(seed % 2);
    const Model m = test::random_chain(k, 100 + seed);
    ControllerParams p;
    p.K_P = 0.5 * m.K_t;
    p.K_D = 0.05 * m.K_t;
    p.K_I = Eigen::VectorXd::Zero(k);
    p.D_a = 2.0 * (m.K_t.array() * m.B.array()).sqrt().matrix() * 0.5;
    p.Gamma = m.Gamma;
    p.lambda = Eigen::VectorXd::Constant(k, 0.1);
    Eigen::VectorXd q0 = Eigen::VectorXd::LinSpaced(k, -0.4, 0.6);
    const Eigen::VectorXd x0 = equilibrium_state(m, q0);
    Data d(m);
    crba(m, d, q0);
    bool lighter = false;
    for (int i = 0; i < k; ++i) lighter |= d.M(i, i) < m.B[i];
    for (double K_c : {1e2, 1e4, 1e6}) {
      JointClamp c;
      c.stiffness = K_c;
      p.torque_loop = TL::passive;
      const SampledLoopReport a = analyze_clamped_loop(m, p, SimOptions{}, x0, c);
      EXPECT_LT(a.spectral_radius, 1.0) << m.source << " K_c " << K_c;
      if (!lighter || K_c < 1e6) continue;
      // the stiffest clamp: the FL term's negative stiffness (B⁻¹ − M⁻¹) K_t
      p.torque_loop = TL::fl_lq;
      const SampledLoopReport b = analyze_clamped_loop(m, p, SimOptions{}, x0, c);
      ++predicted;
      confirmed += b.spectral_radius >= 1.0;
    }
  }
  EXPECT_GT(predicted, 0);
  EXPECT_EQ(confirmed, predicted);
  // and on compact4 at the clamp scenario's pose, the guard's numbers
  const Scenario sc = io::load_scenario(kScenarios + "/clamp.yaml");
  EXPECT_LT(analyze_scenario_clamped(sc, JointClamp{}, TL::passive).spectral_radius, 1.0);
  EXPECT_GE(analyze_scenario_clamped(sc, JointClamp{}, TL::fl_lq).spectral_radius, 1.0);
}

TEST(ClampedMode, GuardRefusesTheClampOnEq31AndPassesThePassiveLoop) {
  const Scenario passive = io::load_scenario(kScenarios + "/clamp.yaml");
  const LoopGuardReport a = check_loop_guard(passive);
  EXPECT_TRUE(a.stable);
  ASSERT_FALSE(a.points.empty());
  EXPECT_TRUE(a.points.back().clamped);
  const Scenario fl = io::load_scenario(kScenarios + "/clamp.yaml", {"controller.torque_loop=fl_lq"});
  const LoopGuardReport b = check_loop_guard(fl);
  EXPECT_FALSE(b.stable);
  EXPECT_NE(b.message().find("torque_loop: passive"), std::string::npos) << b.message();
  // a scenario without a clamp has no clamped point
  const LoopGuardReport s = check_loop_guard(io::load_scenario(kScenarios + "/step.yaml"));
  for (const LoopGuardPoint& pt : s.points) EXPECT_FALSE(pt.clamped);
}

TEST(PassiveTorqueLoop, FreeSpaceWithinTwentyPercentOfEq31) {
  // RMS error of the paper's step and sine, PSMC λ = 0.1 (docs/controllers.md's table)
  for (const char* file : {"step.yaml", "sine.yaml"}) {
    const ScenarioResult a = run_scenario(io::load_scenario(kScenarios + "/" + file, {"controller.torque_loop=fl_lq"}));
    const ScenarioResult b = run_scenario(io::load_scenario(kScenarios + "/" + file, {"controller.torque_loop=passive"}));
    ASSERT_EQ(b.sim.health().status, RunStatus::ok);
    for (std::size_t j = 0; j < a.metrics.joints.size(); ++j) {
      const double ra = a.metrics.joints[j].rms_error_rad, rb = b.metrics.joints[j].rms_error_rad;
      EXPECT_LT(rb, 1.2 * ra) << file << " joint " << j + 1;
    }
  }
}
