// The controller's safety functions (docs/controllers.md): the oscillation detector (true
// positive on a Panda-class 7-DOF arm with the old K_t-scaled gains, no false positive on the
// paper's runs and the interaction scenarios) and the safe state's damping bound (the plant's
// energy does not grow from faulted states on random robots up to T = 10 ms; compact4 at 10 ms).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/control/safety.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/controller_params.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/io/yaml_util.hpp"
#include "psmc/experiments/paper.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/sim/simulation.hpp"
#include "random_chain.hpp"
#include "test_models.hpp"
#include "tolerances.hpp"

namespace psmc {
namespace {

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";
constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------
// The detector on synthetic signals

// A period-2 oscillation of amplitude a about an offset, one joint.
Eigen::VectorXd nyquist(long n, double offset, double a) {
  return Eigen::VectorXd::Constant(1, offset + (n % 2 == 0 ? a : -a));
}

TEST(OscillationDetector, FiresAfterExactlySamplesAlternationsAboveTheThreshold) {
  // a period-2 oscillation of amplitude 1.5 A: changes of 3 A ≥ 2 A. Sample 0 has no change,
  // sample 1 the first, sample 2 the first alternation: fires at sample N + 1.
  const int N = 30;
  OscillationDetector det(Eigen::VectorXd::Constant(1, 2.0), N);
  det.reset();
  long fired_at = -1;
  for (long n = 0; n < 200 && fired_at < 0; ++n)
    if (det.update(nyquist(n, 5.0, 3.0))) fired_at = n;
  EXPECT_EQ(fired_at, N + 1);
  EXPECT_EQ(det.joint(), 0);
  // reset forgets it
  det.reset();
  EXPECT_FALSE(det.fired());
  EXPECT_FALSE(det.update(nyquist(0, 5.0, 3.0)));
}

TEST(OscillationDetector, IgnoresOscillationsBelowTheThresholdAndSlowSignals) {
  const int N = 30;
  OscillationDetector det(Eigen::VectorXd::Constant(1, 2.0), N);
  det.reset();
  // amplitude 0.99 A: changes of 1.98 A < 2 A, never counted
  for (long n = 0; n < 1000; ++n) ASSERT_FALSE(det.update(nyquist(n, 0.0, 1.98)));
  EXPECT_EQ(det.longest_run(), 0);
  // a fast but not alternating signal (a sine at a quarter of the sample rate, amplitude 100 A)
  det.reset();
  for (long n = 0; n < 1000; ++n) ASSERT_FALSE(det.update(Eigen::VectorXd::Constant(1, 200.0 * std::sin(0.5 * kPi * static_cast<double>(n) + 0.3))));
  // a run of N − 1 alternations, broken, then again: never N in a row
  det.reset();
  for (long n = 0; n < 1000; ++n) {
    const long m = n % (N + 1);  // N samples alternating, then one repeated value
    const double v = m == N ? 0.0 : (m % 2 == 0 ? 3.0 : -3.0);
    ASSERT_FALSE(det.update(Eigen::VectorXd::Constant(1, v))) << n;
  }
  EXPECT_LT(det.longest_run(), N);
}

TEST(OscillationDetector, SamplesZeroTurnsItOff) {
  OscillationDetector det(Eigen::VectorXd::Constant(1, 1.0), 0);
  det.reset();
  for (long n = 0; n < 100; ++n) ASSERT_FALSE(det.update(nyquist(n, 0.0, 100.0)));
}

TEST(OscillationDetector, MetricReachesTheThresholdExactlyWhenTheDetectorFires) {
  // tau_m_chatter_amplitude with L = samples: the detector with threshold A fires iff the
  // metric ≥ A. Random signals: noise plus bursts of period-2 oscillation of random amplitude.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int L = 20;
  for (int trial = 0; trial < 40; ++trial) {
    const long N = 600;
    SampleTrace tr;
    tr.T = 1e-3;
    tr.resize(N, 1);
    const double amp = 4.0 * u(rng);
    const long b0 = 100 + static_cast<long>(200 * u(rng)), b1 = b0 + static_cast<long>(60 * u(rng));
    for (long n = 0; n < N; ++n)
      tr.tau_m(n, 0) = 0.3 * (u(rng) - 0.5) + (n >= b0 && n < b1 ? (n % 2 ? amp : -amp) : 0.0);
    tr.tau_m_cmd = tr.tau_m;  // the detector sees the commanded τ_m
    MetricsSpec spec;
    spec.chatter_samples = L;
    const double metric = compute_metrics(tr, spec).joints[0].tau_m_chatter_amplitude;
    for (double A : {0.5, 1.0, 1.5, 2.0, 3.0}) {
      OscillationDetector det(Eigen::VectorXd::Constant(1, A), L);
      det.reset();
      bool fired = false;
      for (long n = 0; n < N; ++n) fired = det.update(tr.tau_m.row(n).transpose());
      EXPECT_EQ(fired, metric >= A) << "trial " << trial << " A " << A << " metric " << metric;
    }
  }
}

// ---------------------------------------------------------------------------------------
// The true positive: a Panda-class 7-DOF arm with compact4's gains scaled by K_t,i / 188

// A Panda-class arm: the Franka Panda's published kinematics (URDF joint origins), the
// identified link masses and centres of mass of Gaz et al. (2019) with cylinder-like inertias,
// series elastic actuators with K_t 400–3000 N m/rad and B 0.05–0.8 kg m² (heavier at the base),
// the Panda's ranges and torque limits (87 / 12 N m).
Model panda_class_arm(double wrist_K_t = 400, double wrist_B = 0.05) {
  struct J {
    double px, py, pz, roll;                   // joint origin in the parent body frame, URDF rpy = (roll, 0, 0)
    double cx, cy, cz, mass, ixx, izz;         // body: CoM, mass, inertia diag(ixx, ixx, izz)
    double lo, hi, K_t, D_t, B, D_m, Gamma;    // range, actuator
  };
  const double h = kPi / 2;
  const J j[7] = {
      {0, 0, 0.333, 0, 0.003875, 0.002081, -0.04762, 4.97068, 0.0210426, 0.00894723, -2.8973, 2.8973, 3000, 15, 0.8, 8, 87},
      {0, 0, 0, -h, -0.003141, -0.02872, 0.003495, 0.646926, 0.00135854, 0.00116447, -1.7628, 1.7628, 3000, 15, 0.8, 8, 87},
      {0, -0.316, 0, h, 0.027518, 0.039252, -0.066502, 3.2286, 0.0136678, 0.00581149, -2.8973, 2.8973, 2000, 10, 0.5, 5, 87},
      {0.0825, 0, 0, h, -0.05317, 0.104419, 0.027454, 3.5879, 0.0151888, 0.00645821, -3.0718, -0.0698, 2000, 10, 0.5, 5, 87},
      {-0.0825, 0.384, 0, -h, -0.011953, 0.041065, -0.038437, 1.22595, 0.00748849, 0.0022067, -2.8973, 2.8973, -1, 0.6, 0.05, 0.2, 12},
      {0, 0, 0, h, 0.060149, -0.014117, -0.010517, 1.66656, 0.00243039, 0.00208319, -0.0175, 3.7525, -1, 0.6, 0.05, 0.2, 12},
      {0.088, 0, 0, h, 0.010517, -0.004252, 0.061597, 0.735522, 0.000593015, 0.000744716, -2.8973, 2.8973, -1, 0.6, 0.05, 0.2, 12},
  };
  Model m;
  m.name = "panda_class";
  m.source = "panda_class_arm() (test model)";
  m.k = 7;
  m.links.resize(7);
  for (auto* v : {&m.K_t, &m.D_t, &m.B, &m.D_m, &m.Gamma, &m.q_min, &m.q_max}) v->resize(7);
  for (int i = 0; i < 7; ++i) {
    const J& a = j[i];
    Link& L = m.links[static_cast<std::size_t>(i)];
    L.joint_name = "joint" + std::to_string(i + 1);
    L.body_name = "panda_link" + std::to_string(i + 1);
    L.R0 = Eigen::AngleAxisd(a.roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
    L.p0 = Eigen::Vector3d(a.px, a.py, a.pz);
    L.axis = Eigen::Vector3d::UnitZ();
    L.mass = a.mass;
    L.com = Eigen::Vector3d(a.cx, a.cy, a.cz);
    L.inertia = Eigen::Vector3d(a.ixx, a.ixx, a.izz).asDiagonal();
    m.K_t[i] = a.K_t > 0 ? a.K_t : wrist_K_t;
    m.D_t[i] = a.D_t;
    m.B[i] = a.K_t > 0 ? a.B : wrist_B;
    m.D_m[i] = a.D_m;
    m.Gamma[i] = a.Gamma;
    m.q_min[i] = a.lo;
    m.q_max[i] = a.hi;
  }
  require_valid_model(m);
  return m;
}

// The old default gains for any k ≠ 4: the paper's shoulder values scaled by K_t,i / 188.
ControllerParams k_t_scaled_params(const Model& m, ControllerParams::Kind kind) {
  ControllerParams p;
  p.kind = kind;
  const Eigen::VectorXd s = m.K_t / 188.0;
  p.K_P = 200.0 * s;
  p.K_D = 50.0 * s;
  p.D_a = 20.0 * s;
  p.K_I = Eigen::VectorXd::Zero(m.k);
  p.Gamma = m.Gamma;
  p.lambda = Eigen::VectorXd::Constant(m.k, 0.1);
  p.T = 1e-3;
  return p;
}

// A scenario on the Panda-class arm: rest at a bent pose, a 0.1 rad step on every joint at 0.1 s.
Scenario panda_step(const ControllerParams& p, double duration) {
  Scenario sc;
  sc.model = panda_class_arm();
  sc.name = "panda_step";
  sc.controller = p;
  Eigen::VectorXd q0(7);
  q0 << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;  // the Panda's "ready" pose
  std::vector<JointReference> joints(7);
  for (int i = 0; i < 7; ++i)
    joints[static_cast<std::size_t>(i)].terms = {ReferenceTerm::constant(q0[i]), ReferenceTerm::step(0.1, 0.1)};
  sc.reference = ReferenceTrajectory(joints);
  sc.sim.duration = duration;
  sc.x0 = equilibrium_state(sc.model, q0);
  sc.metrics.event_time = 0.1;
  sc.metrics.jump = Eigen::VectorXd::Constant(7, 0.1);
  return sc;
}

TEST(OscillationDetector, FiresOnThePandaClassArmWithKtScaledGains) {
  for (auto kind : {ControllerParams::Kind::psmc, ControllerParams::Kind::pd}) {
    // detector off: the loop sits in a sample-rate limit cycle without any other fault
    ControllerParams off = k_t_scaled_params(panda_class_arm(), kind);
    off.oscillation.samples = 0;
    const ScenarioResult r_off = run_scenario(panda_step(off, 1.0));
    EXPECT_EQ(r_off.sim.faults, 0u) << fault_names(r_off.sim.faults).front();
    EXPECT_EQ(r_off.sim.non_finite_samples, 0);
    // its sustained alternation amplitude (relative to Γ_i) is far above the detector's threshold
    double chatter = 0.0;
    for (int i = 0; i < 7; ++i)
      chatter = std::max(chatter, r_off.metrics.joints[static_cast<std::size_t>(i)].tau_m_chatter_amplitude / off.Gamma[i]);
    EXPECT_GT(chatter, 2.0 * off.oscillation.amplitude) << "the reproduction does not chatter";
    // detector on (the default thresholds): the oscillation fault and nothing else
    const ControllerParams on = k_t_scaled_params(panda_class_arm(), kind);
    const ScenarioResult r_on = run_scenario(panda_step(on, 1.0));
    EXPECT_EQ(r_on.sim.faults, static_cast<std::uint32_t>(kFaultOscillation));
    // within a bounded time: a 0.2 s run (the step at 0.1 s) already ends faulted
    const Scenario sc = panda_step(on, 0.2);
    const ScenarioResult r_short = run_scenario(sc);
    EXPECT_NE(r_short.sim.faults & kFaultOscillation, 0u) << "no oscillation fault within 0.2 s";
    // after the fault, the safe state holds: the state stays finite
    EXPECT_EQ(r_on.sim.non_finite_samples, 0);
    EXPECT_TRUE(r_on.sim.x_final.allFinite());
  }
}

// ---------------------------------------------------------------------------------------
// No false positives

TEST(OscillationDetector, NeverFiresOnThePaperRuns) {
  for (const ExperimentRun& run : paper_runs()) {
    const Scenario sc = io::load_scenario(kScenarios + "/" + run.scenario, run.overrides);
    const ScenarioResult r = run_scenario(sc);
    EXPECT_EQ(r.sim.faults, 0u) << run.name;
    // the margin: the largest sustained alternation stays well below the threshold
    for (int i = 0; i < sc.model.k; ++i) {
      const double A = sc.controller.oscillation.amplitude * sc.controller.Gamma[i];
      EXPECT_LT(r.metrics.joints[static_cast<std::size_t>(i)].tau_m_chatter_amplitude, 0.5 * A)
          << run.name << " joint " << i + 1;
    }
  }
}

TEST(OscillationDetector, NeverFiresOnTheInteractionScenarios) {
  for (const char* file : {"wall", "push", "clamp"})
    for (const char* kind : {"psmc", "pd", "tomei"}) {
      const Scenario sc = io::load_scenario(kScenarios + "/" + file + ".yaml", {std::string("controller.kind=") + kind});
      const ScenarioResult r = run_scenario(sc);
      // clamp's cascade controllers go unstable while the link is held (docs/controllers.md)
      // and latch sensor_out_of_range; the oscillation bit must never be among the faults
      EXPECT_EQ(r.sim.faults & kFaultOscillation, 0u) << file << " " << kind;
      if (std::string(file) != "clamp" || std::string(kind) == "tomei") {
        EXPECT_EQ(r.sim.faults, 0u) << file << " " << kind;
      }
    }
}

TEST(OscillationDetector, NeverFiresOnTheOtherShippedScenarios) {
  for (const char* file : {"step", "sine", "ramp", "noisy_step", "csv_reference"}) {
    const Scenario sc = io::load_scenario(kScenarios + "/" + file + ".yaml");
    const ScenarioResult r = run_scenario(sc);
    EXPECT_EQ(r.sim.faults, 0u) << file;
  }
}

// ---------------------------------------------------------------------------------------
// Parameters

TEST(OscillationParams, ParsedFromYamlAndValidated) {
  const Model m = io::load_default_robot();
  const ControllerParams p = io::parse_controller_params(
      io::load_yaml_string("oscillation: {amplitude: 0.2, samples: 12}", "ctl.yaml"), m, default_params(m));
  EXPECT_EQ(p.oscillation.amplitude, 0.2);
  EXPECT_EQ(p.oscillation.samples, 12);
  for (const char* bad : {"oscillation: {amplitude: 0}", "oscillation: {amplitude: -1}", "oscillation: {amplitude: .nan}",
                          "oscillation: {samples: -1}", "oscillation: {samples: 2000000}"}) {
    try {
      io::parse_controller_params(io::load_yaml_string(bad, "ctl.yaml"), m, default_params(m));
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("ctl.yaml"), std::string::npos) << msg;
      EXPECT_NE(msg.find("oscillation"), std::string::npos) << msg;
    }
  }
}

TEST(OscillationParams, FaultName) {
  EXPECT_EQ(fault_names(kFaultOscillation), std::vector<std::string>{"oscillation"});
  EXPECT_EQ(fault_names(kFaultSizeMismatch), std::vector<std::string>{"size_mismatch"});
  EXPECT_EQ(fault_names(1u << 7), std::vector<std::string>{"unknown_bit_7"});
}

// ---------------------------------------------------------------------------------------
// The safe state's damping bound

TEST(SafeStateDamping, DeadbeatValueZeroesTheSampledMotorVelocity) {
  // the motor alone, B θ̈ = −D_m θ̇ − D θ̇_n over one sample, solved in closed form:
  // θ̇(T) = θ̇_n (e^{−aT} − (D/D_m)(1 − e^{−aT})), a = D_m / B; zero at the deadbeat value
  for (double B : {0.005, 0.1, 2.0})
    for (double D_m : {0.0, 0.01, 1.0, 5.0})
      for (double T : {5e-4, 1e-3, 1e-2}) {
        const double D = deadbeat_damping(B, D_m, T);
        const double e = std::exp(-D_m * T / B);
        const double rho = D_m > 0 ? e - D / D_m * (1.0 - e) : 1.0 - D * T / B;
        EXPECT_NEAR(rho, 0.0, psmc::tol::deadbeat_pole) << B << " " << D_m << " " << T;
        EXPECT_GT(D, 0.0);
        EXPECT_LE(D, B / T * (1.0 + psmc::tol::bound_slack));
      }
}

TEST(SafeStateDamping, CapsOnlyWhatTheSampleRateCannotCarry) {
  const Model m = io::load_default_robot();
  const ControllerParams p = default_params(m);
  // at 1 ms the paper's D_a stands (D_a T / B ≤ 0.1)
  EXPECT_EQ(safe_state_damping(m, p.D_a, 1e-3), p.D_a);
  // at 10 ms: D_a T/B = 0.2 (joints 1, 2) and 1.0 (joints 3, 4, at the stability bound 2 with
  // D_m): capped on joints 3, 4 to no more than the deadbeat value
  const Eigen::VectorXd D = safe_state_damping(m, p.D_a, 1e-2);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(D[i], deadbeat_damping(m.B[i], m.D_m[i], 1e-2) * (1.0 + psmc::tol::bound_slack));
    EXPECT_LE(D[i], p.D_a[i]);
  }
  EXPECT_LT(D[2], p.D_a[2]);
  // a controller carries it
  ControllerParams p10 = p;
  p10.T = 1e-2;
  EXPECT_EQ(make_controller(m, p10)->safe_damping(), D);
}

// The storage function of the plant held by the constant torque g_s of the safe state:
// V = ½q̇ᵀMq̇ + ½θ̇ᵀBθ̇ + U(q) + ½φᵀK_tφ − g_sᵀθ, relative to its value at the held equilibrium
// q* = q̄ (g(q*) = g_s), θ* = q* + K_t⁻¹ g_s. Along the plant with τ_m = g_s − D θ̇_n held,
// dV/dt = −D_m θ̇² − D_t φ̇² − θ̇ᵀ D θ̇_n: only the sampled damper can add energy.
struct HeldEnergy {
  const Model& model;
  Data data;
  Eigen::VectorXd g_s, x_star;
  HeldEnergy(const Model& m, const Eigen::VectorXd& qbar) : model(m), data(m) {
    g_s = gravity(m, data, qbar);
    x_star = Eigen::VectorXd::Zero(4 * m.k);
    x_star.head(m.k) = qbar;
    x_star.segment(m.k, m.k) = qbar.array() + g_s.array() / m.K_t.array();
  }
  double raw(const Eigen::VectorXd& x) { return flexible_joint_energy(model, data, x) - g_s.dot(x.segment(model.k, model.k)); }
  double operator()(const Eigen::VectorXd& x) { return raw(x) - raw(x_star); }
};

struct EnergyRun {
  std::vector<double> V;  // [N + 1] held energy at each sample
  std::uint32_t faults = 0;
  bool finite = true;
};

// Runs the controller on the plant from x0, its fault forced at sample 0 by a non-finite
// reference (so the safe state holds g(q̄(θ0)) from the first sample), for N samples.
EnergyRun faulted_run(const Model& m, Controller& ctl, const Eigen::VectorXd& x0, double T, long N,
                      const IntegratorOptions& integ) {
  const int k = m.k;
  FlexibleJointPlant plant(m, integ);
  Sensors s(k);
  Reference r(k);
  r.q_d.setConstant(std::numeric_limits<double>::quiet_NaN());
  Command c(k);
  Eigen::VectorXd x = x0;
  SensorModel::ideal(x, s);
  ctl.reset(s);
  QbarData qd(m);
  reset_qbar(qd, x0.segment(k, k));
  const bool converged = solve_qbar(m, qd, x0.segment(k, k), x0.segment(3 * k, k));
  HeldEnergy V(m, qd.qbar);
  EnergyRun out;
  out.finite = converged;
  for (long n = 0; converged && n <= N; ++n) {
    SensorModel::ideal(x, s);
    ctl.update(static_cast<double>(n) * T, ctl.period(), s, r, c);
    out.faults |= c.faults;
    out.V.push_back(V(x));
    if (!x.allFinite()) {
      out.finite = false;
      break;
    }
    if (n < N) plant.advance(static_cast<double>(n) * T, T, c.tau_m, x);
  }
  return out;
}

// A random robot with wide actuator ranges: K_t log-uniform in [50, 5000] N m/rad,
// B in [0.005, 2] kg m², D_m in [0.01, 3], D_t in [0.05, 5] (K_t doubled until valid).
Model wide_random_robot(int k, std::uint64_t seed) {
  Model m = test::random_chain(k, seed);
  std::mt19937_64 rng(seed * 7919 + 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto log_uniform = [&](double lo, double hi) { return lo * std::pow(hi / lo, u(rng)); };
  for (int i = 0; i < k; ++i) {
    m.K_t[i] = log_uniform(50, 5000);
    m.B[i] = log_uniform(0.005, 2.0);
    m.D_m[i] = log_uniform(0.01, 3.0);
    m.D_t[i] = log_uniform(0.05, 5.0);
  }
  for (int attempt = 0;; ++attempt) {
    try {
      require_valid_model(m);
      return m;
    } catch (const ModelError&) {
      if (attempt >= 30) throw;
      m.K_t *= 2.0;
    }
  }
}

TEST(SafeStateDamping, EnergyDoesNotGrowFromFaultedStatesOnRandomRobots) {
  // over random robots (k = 2..7) and T up to 10 ms, from random states with motion, with the
  // old K_t-scaled D_a (large: D_a T / B up to ~200): the held energy never rises above its
  // value at the fault (plus the sampled damper's transient, tol::safe_state_energy_transient)
  // and ends below it. The same runs with the uncapped D_a blow up (the test can fail).
  const double Ts[] = {5e-4, 1e-3, 2e-3, 5e-3, 1e-2};
  int uncapped_grew = 0, runs = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const int k = 2 + trial % 6;
    const double T = Ts[trial % 5];
    const Model m = wide_random_robot(k, 1000 + static_cast<std::uint64_t>(trial));
    ControllerParams p = k_t_scaled_params(m, ControllerParams::Kind::psmc);
    p.T = T;
    p.max_speed = 1e6;  // the safe state damps at any speed here
    std::mt19937_64 rng(static_cast<std::uint64_t>(trial) + 77);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::VectorXd q0(k), x0 = Eigen::VectorXd::Zero(4 * k);
    for (int i = 0; i < k; ++i) q0[i] = 0.8 * u(rng);
    x0 = equilibrium_state(m, q0);
    for (int i = 0; i < k; ++i) {
      x0[k + i] += 0.05 * u(rng) * m.Gamma[i] / m.K_t[i];  // spring deflected by up to 5 % of Γ
      x0[2 * k + i] = u(rng);                               // q̇ up to 1 rad/s
      x0[3 * k + i] = u(rng);                               // θ̇ up to 1 rad/s
    }
    // RK4 with ω_max h ≤ 0.25 (ω_max² ≤ max K_t (1/min B + 2 λ_max(M⁻¹(q0))): the fastest modes
    // of these robots reach a few kHz)
    Data dd(m);
    const Eigen::MatrixXd Minv = crba(m, dd, q0).inverse();
    const double lam = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Minv).eigenvalues().maxCoeff();
    const double omega = std::sqrt(m.K_t.maxCoeff() * (1.0 / m.B.minCoeff() + 2.0 * lam));
    IntegratorOptions integ;
    integ.substeps = std::max(2, static_cast<int>(std::ceil(omega * T / 0.25)));
    const long N = std::lround(0.5 / T);
    {
      const auto ctl = make_controller(m, p);
      const EnergyRun run = faulted_run(m, *ctl, x0, T, N, integ);
      ASSERT_TRUE(run.finite) << m.name << " T " << T;
      ASSERT_EQ(run.faults, static_cast<std::uint32_t>(kFaultReferenceNonFinite));
      const double V0 = run.V.front();
      ASSERT_GT(V0, 0.0);
      double Vmax = V0;
      for (double v : run.V) Vmax = std::max(Vmax, v);
      EXPECT_LE(Vmax, V0 * (1.0 + tol::safe_state_energy_transient)) << m.name << " T " << T;
      EXPECT_LT(run.V.back(), V0) << m.name << " T " << T;
      ++runs;
    }
    // the same with the safe damping uncapped (a controller whose cap is bypassed: D_a at the
    // deadbeat bound's scale would not grow; the K_t-scaled D_a beyond 2B/T does)
    bool beyond = false;
    for (int i = 0; i < k; ++i) beyond |= p.D_a[i] * T / m.B[i] > 2.5;
    if (beyond && trial % 3 == 0) {
      // simulate the uncapped safe state by hand: τ_m = g_s − D_a θ̇_n
      FlexibleJointPlant plant(m, integ);
      Eigen::VectorXd x = x0;
      QbarData qd(m);
      reset_qbar(qd, x0.segment(k, k));
      ASSERT_TRUE(solve_qbar(m, qd, x0.segment(k, k), x0.segment(3 * k, k)));
      HeldEnergy V(m, qd.qbar);
      const double V0 = V(x);
      double Vend = V0;
      for (long n = 0; n < std::min(N, 60L); ++n) {
        const Eigen::VectorXd tau = V.g_s.array() - p.D_a.array() * x.segment(3 * k, k).array();
        plant.advance(static_cast<double>(n) * T, T, tau, x);
        if (!x.allFinite()) break;
        Vend = V(x);
      }
      if (!x.allFinite() || Vend > 10.0 * V0) ++uncapped_grew;
    }
  }
  EXPECT_EQ(runs, 30);
  EXPECT_GT(uncapped_grew, 0) << "no robot where the uncapped safe state grows: the test would not fail";
}

TEST(SafeStateDamping, Compact4AtTenMillisecondsFaultsAndDecays) {
  // compact4's step at T = 10 ms: the cascade is unstable there and faults; from then on the
  // safe state holds: finite, and the held energy falls.
  for (const char* kind : {"psmc", "pd"}) {
    const Scenario sc = io::load_scenario(kScenarios + "/step.yaml", {"controller.T=0.01", std::string("controller.kind=") + kind});
    const Model& m = sc.model;
    const int k = m.k;
    const auto ctl = make_controller(m, sc.controller);
    // RK4 at h = 0.5 ms (ω h ≤ 0.1 for compact4's fastest mode, ~140 rad/s)
    IntegratorOptions integ;
    integ.substeps = 20;
    FlexibleJointPlant plant(m, integ);
    Sensors s(k);
    Reference r(k);
    Command c(k);
    Eigen::VectorXd x = sc.x0;
    SensorModel::ideal(x, s);
    ctl->reset(s);
    const double T = sc.controller.T;
    const long N = std::lround(sc.sim.duration / T);
    long n_fault = -1;
    std::vector<double> V;
    std::unique_ptr<HeldEnergy> E;
    Eigen::VectorXd qbar_last = Eigen::VectorXd::Zero(k);
    for (long n = 0; n <= N; ++n) {
      SensorModel::ideal(x, s);
      ASSERT_TRUE(x.allFinite()) << kind << " sample " << n;
      sc.reference.at_sample(n, T, r);
      ctl->update(static_cast<double>(n) * T, ctl->period(), s, r, c);
      if (c.faults && n_fault < 0) {
        n_fault = n;
        // the safe state holds τ_r = g(q̄) of the last valid q̄: of the previous sample, or of
        // this one when the fault came after q̄ (output or oscillation check)
        Data dd(m);
        const double e_prev = (c.tau_r - gravity(m, dd, qbar_last)).norm(), e_now = (c.tau_r - gravity(m, dd, c.qbar)).norm();
        E = std::make_unique<HeldEnergy>(m, e_prev <= e_now ? qbar_last : Eigen::VectorXd(c.qbar));
        ASSERT_LE((c.tau_r - E->g_s).norm(), psmc::tol::safe_state_torque * (1.0 + E->g_s.norm())) << kind << " " << fault_names(c.faults).front();
      }
      if (!c.faults) qbar_last = c.qbar;
      if (E) V.push_back((*E)(x));
      if (n < N) plant.advance(static_cast<double>(n) * T, T, c.tau_m, x);
    }
    ASSERT_GE(n_fault, 0) << kind << ": no fault at T = 10 ms";
    ASSERT_TRUE(x.allFinite());
    ASSERT_GT(V.size(), 50u);
    // from the first sample after the fault: never above its start, and decayed by the end
    const double V1 = V[1];
    for (std::size_t j = 1; j < V.size(); ++j) ASSERT_LE(V[j], V1 * (1.0 + tol::safe_state_energy_transient)) << kind << " " << j;
    EXPECT_LT(V.back(), 0.01 * V1) << kind;
  }
}

}  // namespace
}  // namespace psmc
