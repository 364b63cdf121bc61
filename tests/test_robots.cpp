// The shipped robots sea6 (UR5-class) and sea7 (Panda-class): they load and validate with their
// massless tool0 frames merged, their M and g agree with KDL built from the URDF itself (not from
// our merged model), their scenarios parse with references inside the joint ranges, and the
// default RK4 sub-steps (chosen from the model's fastest mode) keep the link positions within
// 1e-6 rad of a tight dopri5 run on them, on compact4 and on random chains (docs/simulator.md).
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <kdl/chaindynparam.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <random>
#include <sstream>

#include "kdl_chain.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"
#include "test_files.hpp"

namespace {

using namespace psmc;

const std::string kModels = std::string(PSMC_SOURCE_DIR) + "/models";
const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";

Model sea(int k) {
  const std::string name = "sea" + std::to_string(k);
  return io::load_robot(kModels + "/" + name + ".urdf", kModels + "/" + name + ".yaml");
}

KDL::Frame kdl_frame(const urdf::Pose& p) {
  return KDL::Frame(KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
                    KDL::Vector(p.position.x, p.position.y, p.position.z));
}

// A KDL chain from the URDF text alone, one segment per URDF joint (fixed ones included, so KDL
// does the merging), each link's own inertial (as ROS's kdl_parser builds it).
KDL::Chain kdl_chain_from_urdf(const std::string& text) {
  const urdf::ModelInterfaceSharedPtr u = urdf::parseURDF(text);
  KDL::Chain chain;
  urdf::LinkConstSharedPtr link = u->getRoot();
  while (!link->child_joints.empty()) {
    const urdf::Joint& J = *link->child_joints.front();
    const urdf::LinkConstSharedPtr child = u->getLink(J.child_link_name);
    const KDL::Frame F = kdl_frame(J.parent_to_joint_origin_transform);
    const KDL::Joint joint = J.type == urdf::Joint::FIXED
                                 ? KDL::Joint(J.name, KDL::Joint::Fixed)
                                 : KDL::Joint(J.name, F.p, F.M * KDL::Vector(J.axis.x, J.axis.y, J.axis.z), KDL::Joint::RotAxis);
    KDL::RigidBodyInertia I = KDL::RigidBodyInertia::Zero();
    if (child->inertial) {
      const urdf::Inertial& in = *child->inertial;
      const KDL::Frame c = kdl_frame(in.origin);
      // inertia about the CoM in the inertial frame, rotated into the link frame
      const KDL::RigidBodyInertia r =
          c.M * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(), KDL::RotationalInertia(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz));
      I = KDL::RigidBodyInertia(in.mass, c.p, r.getRotationalInertia());
    }
    chain.addSegment(KDL::Segment(child->name, joint, F, I));
    link = child;
  }
  return chain;
}

// Motor PD gains from the actuators (Tomei's law, docs/method.md §4): K_P = K_t/2, K_D for a damping
// ratio ≈ 0.7 of the motor against K_P + K_t, capped at K_D T/B = 0.3 (the sampled motor damping
// stays far from its bound 2): stable on any robot at T = 1 ms.
void motor_pd_gains(const Model& m, double T, Eigen::VectorXd& K_P, Eigen::VectorXd& K_D) {
  K_P = 0.5 * m.K_t;
  K_D = (1.4 * (1.5 * m.K_t.array() * m.B.array()).sqrt()).min(0.3 * m.B.array() / T).matrix();
}

struct Accuracy {
  int substeps = 0;
  double error = 0.0;     // max |q_rk4 − q_dopri5| over every sample and joint [rad]
  double error_2 = 0.0;   // the same with the old fixed default of 2 sub-steps
  double travel = 0.0;    // max |q − q0| (the run really moved) [rad]
};

// The plant with its default integration (substeps 0: chosen from the model) against dopri5 at
// abs 1e-12, rel 1e-10, over `samples` samples of T = 1 ms from rest at q0, with τ_m held per
// sample (ZOH) from a sampled motor PD about the start plus a pseudo-random torque of ±10 % of Γ
// drawn anew each sample: every sample's torque jump excites every mode of the plant, as the
// torque loop of eq. (31) does, independently of any controller's gains.
Accuracy plant_against_dopri5(const Model& m, const Eigen::VectorXd& q0, int samples, std::uint64_t seed) {
  const double T = 1e-3;
  const int k = m.k;
  IntegratorOptions two, ref;
  two.substeps = 2;
  ref.method = Integrator::dopri5;
  ref.abs_tol = 1e-12;
  ref.rel_tol = 1e-10;
  FlexibleJointPlant p_auto(m), p_two(m, two), p_ref(m, ref);
  Data data(m);
  const Eigen::VectorXd x0 = equilibrium_state(m, q0);
  const Eigen::VectorXd g0 = gravity(m, data, q0), theta0 = x0.segment(k, k);
  Eigen::VectorXd K_P, K_D;
  motor_pd_gains(m, T, K_P, K_D);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd xa = x0, x2 = x0, xr = x0, r(k), tau(k);
  Accuracy a;
  a.substeps = p_auto.substeps(T);
  for (int n = 0; n < samples; ++n) {
    for (int i = 0; i < k; ++i) r[i] = 0.1 * m.Gamma[i] * u(rng);
    // the same law on each plant's own state
    for (auto [plant, x] : {std::pair{&p_auto, &xa}, {&p_two, &x2}, {&p_ref, &xr}}) {
      tau = g0 + K_P.cwiseProduct(theta0 - x->segment(k, k)) - K_D.cwiseProduct(x->segment(3 * k, k)) + r;
      plant->advance(n * T, T, tau, *x);
    }
    a.error = std::max(a.error, (xa.head(k) - xr.head(k)).cwiseAbs().maxCoeff());
    a.error_2 = std::max(a.error_2, (x2.head(k) - xr.head(k)).cwiseAbs().maxCoeff());
    a.travel = std::max(a.travel, (xr.head(k) - q0).cwiseAbs().maxCoeff());
  }
  EXPECT_TRUE(xa.allFinite() && xr.allFinite()) << m.name;
  return a;
}

TEST(Robots, ShippedArmsLoadWithTheirToolFramesMerged) {
  const Model s6 = sea(6), s7 = sea(7);
  ASSERT_EQ(s6.k, 6);
  ASSERT_EQ(s7.k, 7);
  // sea6: wrist 3 (0.1879 kg) carries the 0.2 kg flange; the massless tool0 adds nothing
  EXPECT_NEAR(s6.links[5].mass, 0.1879 + 0.2, psmc::tol::few_ulps);
  EXPECT_EQ(s6.links[5].body_name, "wrist_3_link");
  // sea7: link 7 carries panda_link8 (no inertial) and tool0 (zero): its own mass only
  EXPECT_NEAR(s7.links[6].mass, 0.735522, psmc::tol::few_ulps);
  // the first joint's origin is composed from the URDF (UR5 d1, Panda d1)
  EXPECT_NEAR(s6.links[0].p0.z(), 0.089159, psmc::tol::few_ulps);
  EXPECT_NEAR(s7.links[0].p0.z(), 0.333, psmc::tol::few_ulps);
  // actuators: heavier at the base, lighter at the wrist, within the ranges
  for (const Model* m : {&s6, &s7}) {
    EXPECT_GE(m->K_t.minCoeff(), 400.0);
    EXPECT_LE(m->K_t.maxCoeff(), 4000.0);
    EXPECT_GE(m->B.minCoeff(), 0.012);
    EXPECT_LE(m->B.maxCoeff(), 1.2);
    EXPECT_GT(m->K_t[0], m->K_t[m->k - 1]);
    EXPECT_GT(m->B[0], m->B[m->k - 1]);
    // the uniqueness condition of q̄ holds with margin
    EXPECT_GT(check_uniqueness(*m).margin(), 0.5 * m->K_t.minCoeff()) << m->name;
    EXPECT_TRUE(check_mass_matrix(*m).ok());
  }
  // Panda joint ranges (joint 4 is always bent, joint 6 nearly one-sided)
  EXPECT_EQ(s7.q_min[3], -3.0718);
  EXPECT_EQ(s7.q_max[3], -0.0698);
  EXPECT_EQ(s7.q_max[5], 3.7525);
  const ModelReport r6 = check_model(s6), r7 = check_model(s7);
  std::printf("sea6: max |dg/dq| %.1f N m/rad, |Im s| %.0f rad/s (joint %d), |s| %.0f /s; sea7: max |dg/dq| %.1f, "
              "|Im s| %.0f rad/s (joint %d), |s| %.0f /s\n",
              r6.uniqueness.max_dgdq_norm, r6.fastest.frequency, r6.fastest.joint + 1, r6.fastest.rate,
              r7.uniqueness.max_dgdq_norm, r7.fastest.frequency, r7.fastest.joint + 1, r7.fastest.rate);
}

TEST(Robots, MassMatrixAndGravityOfTheShippedArmsAgreeWithKdlFromTheUrdf) {
  for (const int k : {6, 7}) {
    const Model m = sea(k);
    const KDL::Chain chain = kdl_chain_from_urdf(psmc::test::read_file(kModels + "/sea" + std::to_string(k) + ".urdf"));
    ASSERT_EQ(chain.getNrOfJoints(), static_cast<unsigned>(k));
    KDL::ChainDynParam dyn(chain, test::to_kdl(m.gravity));
    Data d(m);
    std::mt19937_64 rng(7 + static_cast<unsigned>(k));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double eM = 0.0, eg = 0.0;
    for (int s = 0; s < 100; ++s) {
      Eigen::VectorXd q(k);
      for (int i = 0; i < k; ++i) q[i] = m.q_min[i] + u(rng) * (m.q_max[i] - m.q_min[i]);
      KDL::JntSpaceInertiaMatrix H(static_cast<unsigned>(k));
      KDL::JntArray kg(static_cast<unsigned>(k));
      ASSERT_GE(dyn.JntToMass(test::to_jnt(q), H), 0);
      ASSERT_GE(dyn.JntToGravity(test::to_jnt(q), kg), 0);
      const Eigen::MatrixXd M = crba(m, d, q);
      const Eigen::VectorXd g = gravity(m, d, q);
      eM = std::max(eM, (M - H.data).cwiseAbs().maxCoeff() / H.data.cwiseAbs().maxCoeff());
      eg = std::max(eg, (g - kg.data).cwiseAbs().maxCoeff() / kg.data.cwiseAbs().maxCoeff());
    }
    std::printf("sea%d vs KDL from the URDF: max relative error M %.2e, g %.2e\n", k, eM, eg);
    EXPECT_LE(eM, tol::kdl_rel);
    EXPECT_LE(eg, tol::kdl_rel);
  }
}

TEST(Robots, ShippedScenariosParseWithReferencesInsideTheJointRanges) {
  for (const char* file : {"sea6_step", "sea6_sine", "sea6_push", "sea7_step", "sea7_sine", "sea7_wall"}) {
    SCOPED_TRACE(file);
    const Scenario sc = io::load_scenario(kScenarios + "/" + file + ".yaml");
    const Model& m = sc.model;
    ASSERT_TRUE(m.k == 6 || m.k == 7);
    // the reference over the whole run stays inside the ranges, with the start pose
    Reference r(m.k);
    const long N = std::lround(sc.sim.duration / sc.controller.T);
    Eigen::VectorXd lo = sc.x0.head(m.k), hi = lo;
    for (long n = 0; n <= N; n += 5) {
      sc.reference.at_sample(n, sc.controller.T, r);
      lo = lo.cwiseMin(r.q_d);
      hi = hi.cwiseMax(r.q_d);
    }
    EXPECT_TRUE((lo.array() > m.q_min.array()).all()) << lo.transpose();
    EXPECT_TRUE((hi.array() < m.q_max.array()).all()) << hi.transpose();
    // the start pose is not kinematically singular: the flange's 6×k Jacobian (central
    // differences of the last body's pose) has full rank 6 with margin
    Data d(m);
    const Eigen::VectorXd q0 = sc.x0.head(m.k);
    Eigen::MatrixXd Jac(6, m.k);
    const double h = tol::fd_step;
    for (int i = 0; i < m.k; ++i) {
      Eigen::VectorXd qp = q0, qm = q0;
      qp[i] += h;
      qm[i] -= h;
      forward_kinematics(m, d, qp);
      const Eigen::Vector3d pp = d.p_w[m.k - 1];
      const Eigen::Matrix3d Rp = d.R_w[m.k - 1];
      forward_kinematics(m, d, qm);
      const Eigen::Vector3d pm = d.p_w[m.k - 1];
      const Eigen::Matrix3d Rm = d.R_w[m.k - 1];
      const Eigen::Matrix3d W = (Rp - Rm) / (2 * h) * Rp.transpose();
      Jac.col(i) << (pp - pm) / (2 * h), 0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1));
    }
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Jac).singularValues();
    EXPECT_GT(sv[5], tol::start_pose_sigma_min) << "singular values " << sv.transpose();
    // the gains are the file's own (docs/robots.md), read here with yaml-cpp directly
    const YAML::Node ctl = YAML::LoadFile(kScenarios + "/" + file + ".yaml")["controller"];
    for (int i = 0; i < m.k; ++i) {
      EXPECT_EQ(sc.controller.K_P[i], ctl["K_P"][i].as<double>());
      EXPECT_EQ(sc.controller.K_D[i], ctl["K_D"][i].as<double>());
    }
  }
}

TEST(Robots, DefaultSubstepsFollowTheFastestMode) {
  // compact4 keeps its 2 sub-steps at T = 1 ms (the paper's outputs do not change)
  const Model c4 = io::load_default_robot();
  EXPECT_EQ(auto_substeps(c4, 1e-3), 2);
  const Scenario step = io::load_scenario(kScenarios + "/step.yaml");
  EXPECT_EQ(step.sim.plant.integrator.substeps, 0);
  EXPECT_EQ(make_plant(step.model, step.sim.plant)->substeps(step.controller.T), 2);
  EXPECT_EQ(run_scenario(step).metrics.substeps, 2);
  // an explicit substeps: is kept, whatever T
  const Scenario four = io::load_scenario(kScenarios + "/step.yaml", {"substeps=4"});
  EXPECT_EQ(four.sim.plant.integrator.substeps, 4);
  EXPECT_EQ(make_plant(four.model, four.sim.plant)->substeps(1e-2), 4);
  // automatic sub-steps follow the period the plant is advanced over
  EXPECT_EQ(make_plant(step.model, step.sim.plant)->substeps(1e-2), auto_substeps(c4, 1e-2));
  EXPECT_GT(auto_substeps(c4, 1e-2), 2);
  // the rule: max(ceil(|Im s|max T / 0.1), ceil(|s|max T / 1)), from a second computation
  for (const Model& m : {c4, sea(6), sea(7)}) {
    const FastestMode fm = find_fastest_mode(m, 64);
    const FastestMode reported = check_model(m).fastest;
    EXPECT_EQ(fm.rate, reported.rate);
    EXPECT_EQ(fm.frequency, reported.frequency);
    EXPECT_LE(fm.frequency, fm.rate);
    for (const double T : {5e-4, 1e-3, 2e-3}) {
      const double need = std::max(fm.frequency * T / kRk4MaxFrequencyStep, fm.rate * T / kRk4MaxRateStep);
      EXPECT_EQ(auto_substeps(m, T), std::max(1, static_cast<int>(std::ceil(need))));
    }
  }
  // |s|max against a closed form: one link about a vertical axis (no gravity torque), inertia
  // I_zz, on one actuator: the undamped modes of [[K, −K], [−K, K]] against diag(I, B) are 0 and
  // sqrt(K (1/I + 1/B)); with D_t = D_m = 0 that is the fastest |s|
  Model one;
  one.name = "one";
  one.source = "one link (test)";
  one.k = 1;
  Link L;
  L.joint_name = "j";
  L.body_name = "b";
  L.mass = 1.0;
  L.inertia = Eigen::Vector3d(0.02, 0.02, 0.01).asDiagonal();
  one.links = {L};
  one.K_t = Eigen::VectorXd::Constant(1, 400.0);
  one.D_t = Eigen::VectorXd::Zero(1);
  one.B = Eigen::VectorXd::Constant(1, 0.012);
  one.D_m = Eigen::VectorXd::Zero(1);
  one.Gamma = Eigen::VectorXd::Constant(1, 10.0);
  one.q_min = Eigen::VectorXd::Constant(1, -3.0);
  one.q_max = Eigen::VectorXd::Constant(1, 3.0);
  require_valid_model(one, 64);
  const FastestMode f1 = find_fastest_mode(one);
  EXPECT_NEAR(f1.frequency, std::sqrt(400.0 * (1 / 0.01 + 1 / 0.012)), psmc::tol::fastest_mode_closed_form);
  EXPECT_NEAR(f1.rate, f1.frequency, psmc::tol::fastest_mode_closed_form);
  // the plant finds the mode itself
  EXPECT_EQ(FlexibleJointPlant(one).substeps(1e-3), auto_substeps(one, 1e-3));
}

TEST(Robots, DefaultIntegrationOfTheShippedArmsMatchesDopri5) {
  // plant level, 0.4 s of broadband torque from each step scenario's start pose, and compact4
  std::vector<std::pair<Model, Eigen::VectorXd>> cases = {{io::load_default_robot(), Eigen::VectorXd::Zero(4)}};
  for (const char* file : {"sea6_step", "sea7_step"}) {
    const Scenario base = io::load_scenario(kScenarios + "/" + file + ".yaml");
    cases.emplace_back(base.model, base.x0.head(base.model.k));
  }
  for (const auto& [m, q0] : cases) {
    const Accuracy a = plant_against_dopri5(m, q0, 400, 11);
    const FastestMode fm = find_fastest_mode(m);
    std::printf("%s: |Im s| %.0f rad/s (joint %d), |s| %.0f /s: %d sub-steps, max |q_rk4 - q_dopri5| = %.2e rad "
                "(2 sub-steps: %.2e; travel %.3f rad)\n",
                m.name.c_str(), fm.frequency, fm.joint + 1, fm.rate, a.substeps,
                a.error, a.error_2, a.travel);
    EXPECT_GT(a.travel, 1e-3) << m.name;
    EXPECT_LT(a.error, tol::rk4_vs_dopri5) << m.name;
  }
  // closed loop through run_scenario: sea6's step with the PSMC cascade and gains set here (not
  // designed; spectral radius 0.9988 at the start pose), 0.5 s, default integration vs dopri5
  const std::vector<std::string> gains = {"controller.K_P=[635,1080,268,4,1.5,0.12]",
                                          "controller.K_D=[63,108,27,0.4,0.15,0.012]",
                                          "controller.D_a=[36,36,18,0.05,0.05,0.05]", "duration=0.5"};
  const Scenario rk = io::load_scenario(kScenarios + "/sea6_step.yaml", gains);
  std::vector<std::string> dp_sets = gains;
  dp_sets.insert(dp_sets.end(), {"integrator=dopri5", "tolerances.abs=1e-12", "tolerances.rel=1e-10"});
  const Scenario dp = io::load_scenario(kScenarios + "/sea6_step.yaml", dp_sets);
  const ScenarioResult a = run_scenario(rk), b = run_scenario(dp);
  EXPECT_EQ(a.sim.faults, 0u);
  EXPECT_EQ(a.metrics.substeps, auto_substeps(rk.model, 1e-3));
  EXPECT_EQ(b.metrics.substeps, 0);
  const double d = (a.sim.trace.q - b.sim.trace.q).cwiseAbs().maxCoeff();
  // the old fixed default of 2 sub-steps misses the bound here: the test can tell
  Scenario two = rk;
  two.sim.plant.integrator.substeps = 2;
  const double d2 = (run_scenario(two).sim.trace.q - b.sim.trace.q).cwiseAbs().maxCoeff();
  std::printf("sea6_step, PSMC with gains set here: %d sub-steps, max |q_rk4 - q_dopri5| = %.2e rad (2 sub-steps: %.2e)\n",
              a.metrics.substeps, d, d2);
  EXPECT_LT(d, tol::rk4_vs_dopri5);
  EXPECT_GT(d2, tol::rk4_vs_dopri5);
}

TEST(Robots, DefaultIntegrationOfRandomChainsMatchesDopri5) {
  // random chains with actuators over K_t 50–5000, B 0.005–2 (log-uniform), lightly damped
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto log_uniform = [&](double lo, double hi) { return lo * std::pow(hi / lo, u(rng)); };
  double worst = 0.0;
  for (int c = 0; c < 10; ++c) {
    const int k = 2 + c % 6;
    Model m = test::random_chain(k, 500 + static_cast<std::uint64_t>(c));
    for (int i = 0; i < k; ++i) {
      m.K_t[i] = log_uniform(50.0, 5000.0);
      m.B[i] = log_uniform(0.005, 2.0);
      m.D_t[i] = 2.0 * (0.02 + 0.2 * u(rng)) * std::sqrt(m.K_t[i] * m.B[i]);
      m.D_m[i] = (0.5 + 5.0 * u(rng)) * m.B[i];
    }
    // stiffen until q̄ is unique (docs/method.md §2), as random_chain does
    for (int attempt = 0;; ++attempt) {
      try {
        require_valid_model(m, 512);
        break;
      } catch (const ModelError&) {
        ASSERT_LT(attempt, 30);
        m.K_t *= 2.0;
      }
    }
    const Accuracy a = plant_against_dopri5(m, Eigen::VectorXd::Constant(k, 0.3), 250, 100 + static_cast<std::uint64_t>(c));
    const FastestMode fm = find_fastest_mode(m);
    std::printf("random k=%d: |Im s| %.0f rad/s, |s| %.0f /s: %d sub-steps, max |q_rk4 - q_dopri5| = %.2e rad (2 sub-steps: "
                "%.2e)\n",
                k, fm.frequency, fm.rate, a.substeps, a.error, a.error_2);
    EXPECT_GT(a.travel, 1e-4) << m.name;
    EXPECT_LT(a.error, tol::rk4_vs_dopri5) << m.name;
    worst = std::max(worst, a.error);
  }
  std::printf("random chains: worst %.2e rad\n", worst);
}

}  // namespace
