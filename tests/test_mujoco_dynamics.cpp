// Cross-check of our dynamics against MuJoCo 2.2.2 (an independent implementation of eq. 3–5),
// on compact4 and on random 2–7 joint chains at random states.
//
// Relative error: rel(ours, theirs) = ‖ours − theirs‖ / ‖theirs‖ (Frobenius norm for matrices,
// 2-norm for vectors), required ≤ tol::mujoco_rel = 1e-9. Per-quantity maxima are printed.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <string>

#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"

namespace psmc {
namespace {

using sim::MjModelHandle;

double rel(const Eigen::MatrixXd& ours, const Eigen::MatrixXd& theirs) {
  return (ours - theirs).norm() / std::max(theirs.norm(), 1e-300);
}

struct MaxErrors {
  double M = 0, bias = 0, rotor_bias = 0, acc = 0;
};

// Compares M, c + g and the flexible-joint accelerations at `states` random states; returns the maxima.
MaxErrors cross_check(const Model& model, int states, std::uint64_t seed) {
  MjModelHandle h(model);
  const mjModel* m = h.model;
  mjData* d = h.data;
  const int k = model.k;
  const int nv = m->nv;
  Data data(model);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_vector = [&](int n, double scale) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = scale * u(rng);
    return v;
  };
  MaxErrors e;
  Eigen::MatrixXd full(nv, nv);
  for (int s = 0; s < states; ++s) {
    // x = [q; θ; q̇; θ̇]: positions in [−π, π], velocities in [−3, 3] rad/s; τ_m in [−20, 20] N m
    Eigen::VectorXd x(4 * k);
    x << random_vector(k, 3.14159), random_vector(k, 3.14159), random_vector(k, 3.0), random_vector(k, 3.0);
    const Eigen::VectorXd tau_m = random_vector(k, 20.0);
    h.set_state(x);
    h.set_ctrl(tau_m);
    mj_forward(m, d);
    const auto q = x.segment(0, k), theta = x.segment(k, k), dq = x.segment(2 * k, k), dtheta = x.segment(3 * k, k);

    // M(q): link-dof block of mj_fullM (row-major nv×nv) vs CRBA
    mj_fullM(m, full.data(), d->qM);  // symmetric, so row/column-major is immaterial
    Eigen::MatrixXd M_mj(k, k);
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) M_mj(i, j) = full(h.index.q_dof[i], h.index.q_dof[j]);
    const Eigen::MatrixXd M_ours = crba(model, data, q);
    e.M = std::max(e.M, rel(M_ours, M_mj));

    // c(q, q̇) + g(q): qfrc_bias of the link dofs vs RNEA with q̈ = 0; rotor dofs' bias ≈ 0
    Eigen::VectorXd bias_mj(k), rotor_bias(k);
    for (int i = 0; i < k; ++i) {
      bias_mj[i] = d->qfrc_bias[h.index.q_dof[i]];
      rotor_bias[i] = d->qfrc_bias[h.index.theta_dof[i]];
    }
    const Eigen::VectorXd nle = nonlinear_effects(model, data, q, dq);
    e.bias = std::max(e.bias, rel(nle, bias_mj));
    e.rotor_bias = std::max(e.rotor_bias, rotor_bias.cwiseAbs().maxCoeff());

    // accelerations [q̈; θ̈] of eq. (3)–(5) vs MuJoCo's qacc
    Eigen::VectorXd acc_mj(2 * k), acc_ours(2 * k);
    h.get_accelerations(acc_mj);
    flexible_joint_accelerations(model, data, q, theta, dq, dtheta, tau_m, Eigen::VectorXd::Zero(k));
    acc_ours << data.ddq, data.ddtheta;
    e.acc = std::max(e.acc, rel(acc_ours, acc_mj));
  }
  return e;
}

void expect_within(const MaxErrors& e, const std::string& what) {
  std::printf("[mujoco] %-24s rel M %.2e  rel c+g %.2e  rel acc %.2e  |rotor bias| %.2e\n", what.c_str(), e.M, e.bias,
              e.acc, e.rotor_bias);
  EXPECT_LE(e.M, tol::mujoco_rel) << what;
  EXPECT_LE(e.bias, tol::mujoco_rel) << what;
  EXPECT_LE(e.acc, tol::mujoco_rel) << what;
  EXPECT_LE(e.rotor_bias, psmc::tol::mujoco_rotor_bias) << what;  // rotors of 1e-12 kg spinning about a principal axis through the CoM
}

TEST(MujocoModel, Compact4LoadsWithTheSeaStructure) {
  const Model model = io::load_default_robot();
  MjModelHandle h(model);
  const mjModel* m = h.model;
  EXPECT_EQ(m->njnt, 2 * model.k);
  EXPECT_EQ(m->nv, 2 * model.k);
  EXPECT_EQ(m->ntendon, model.k);
  EXPECT_EQ(m->nu, model.k);
  EXPECT_EQ(h.index.k, model.k);
  for (int i = 0; i < model.k; ++i) {
    const int t = h.index.tendon[i], jt = h.index.theta_dof[i];
    EXPECT_DOUBLE_EQ(m->tendon_stiffness[t], model.K_t[i]);
    EXPECT_DOUBLE_EQ(m->tendon_damping[t], model.D_t[i]);
    EXPECT_DOUBLE_EQ(m->dof_armature[jt], model.B[i]);
    EXPECT_DOUBLE_EQ(m->dof_damping[jt], model.D_m[i]);
    EXPECT_DOUBLE_EQ(m->dof_armature[h.index.q_dof[i]], 0.0);
    EXPECT_DOUBLE_EQ(m->body_mass[m->dof_bodyid[h.index.q_dof[i]]], model.links[i].mass);
    EXPECT_LE(m->body_mass[m->dof_bodyid[jt]], 1e-12);
  }
  // contacts off by default, gravity from the model
  EXPECT_TRUE(m->opt.disableflags & mjDSBL_CONTACT);
  EXPECT_DOUBLE_EQ(m->opt.gravity[2], model.gravity.z());
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
}

TEST(MujocoModel, OptionsAreHonoured) {
  const Model model = io::load_default_robot();
  sim::MjcfOptions o;
  o.integrator = "Euler";
  o.timestep = 2.5e-4;
  o.visual_geoms = false;
  o.contacts = true;
  MjModelHandle h(model, o);
  EXPECT_EQ(h.model->opt.integrator, mjINT_EULER);
  EXPECT_DOUBLE_EQ(h.model->opt.timestep, 2.5e-4);
  EXPECT_EQ(h.model->ngeom, 0);
  EXPECT_FALSE(h.model->opt.disableflags & mjDSBL_CONTACT);
  o.integrator = "implicitfast";  // not in 2.2.2
  EXPECT_THROW(sim::mjcf_from_model(model, o), Error);
}

TEST(MujocoModel, LoadErrorCarriesMujocoMessage) {
  try {
    MjModelHandle h(std::string("<mujoco><worldbody><body><joint type=\"nonsense\"/></body></worldbody></mujoco>"),
                    "bad.xml");
    FAIL() << "loading an invalid model must throw";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.xml"), std::string::npos) << what;
    EXPECT_NE(what.find("nonsense"), std::string::npos) << what;
  }
}

TEST(MujocoModel, StateRoundTrip) {
  const Model model = io::load_default_robot();
  MjModelHandle h(model);
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(4 * model.k, -1.0, 1.0), y(4 * model.k);
  h.set_state(x);
  h.get_state(y);
  EXPECT_EQ(x, y);
}

TEST(MujocoDynamics, Compact4MatchesMujoco) {
  const Model model = io::load_default_robot();
  expect_within(cross_check(model, 200, 7), "compact4");
}

TEST(MujocoDynamics, Compact4AtRestHangingIsAnEquilibrium) {
  // q = θ = 0, no motion, τ_m = 0: hanging straight down, MuJoCo and we agree that nothing moves
  const Model model = io::load_default_robot();
  MjModelHandle h(model);
  h.set_state(Eigen::VectorXd::Zero(4 * model.k));
  h.set_ctrl(Eigen::VectorXd::Zero(model.k));
  mj_forward(h.model, h.data);
  Eigen::VectorXd acc(2 * model.k);
  h.get_accelerations(acc);
  EXPECT_LE(acc.cwiseAbs().maxCoeff(), psmc::tol::equilibrium_acceleration);
}

TEST(MujocoDynamics, RandomChainsMatchMujoco) {
  MaxErrors worst;
  for (int k = 2; k <= 7; ++k) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const Model model = test::random_chain(k, 1000 * static_cast<std::uint64_t>(k) + seed);
      const MaxErrors e = cross_check(model, 25, seed);
      expect_within(e, model.name);
      worst.M = std::max(worst.M, e.M);
      worst.bias = std::max(worst.bias, e.bias);
      worst.acc = std::max(worst.acc, e.acc);
      worst.rotor_bias = std::max(worst.rotor_bias, e.rotor_bias);
    }
  }
  expect_within(worst, "random (worst)");
}

TEST(MujocoDynamics, Rk4TrajectoryMatchesMujocoStep) {
  // MuJoCo's RK4 on hinge joints is classic RK4 on [qpos; qvel]: our eq. (3)-(5) integrated by the
  // same RK4 must follow mj_step for 0.2 s (2000 steps of 1e-4 s) from a random state
  const Model model = test::random_chain(4, 17);
  const int k = model.k;
  sim::MjcfOptions o;
  o.timestep = 1e-4;
  MjModelHandle h(model, o);
  Data data(model);
  Eigen::VectorXd x(4 * k), x_mj(4 * k), tau_m(k), tau_ext = Eigen::VectorXd::Zero(k);
  x << Eigen::VectorXd::LinSpaced(k, -1.0, 1.0), Eigen::VectorXd::LinSpaced(k, 0.5, -0.5),
      Eigen::VectorXd::LinSpaced(k, 2.0, -1.0), Eigen::VectorXd::LinSpaced(k, -2.0, 1.5);
  tau_m = Eigen::VectorXd::LinSpaced(k, 5.0, -3.0);
  h.set_state(x);
  h.set_ctrl(tau_m);
  Eigen::VectorXd k1(4 * k), k2(4 * k), k3(4 * k), k4(4 * k);
  const double dt = o.timestep;
  double worst = 0.0;
  for (int n = 0; n < 2000; ++n) {
    flexible_joint_derivative(model, data, x, tau_m, tau_ext, k1);
    flexible_joint_derivative(model, data, x + 0.5 * dt * k1, tau_m, tau_ext, k2);
    flexible_joint_derivative(model, data, x + 0.5 * dt * k2, tau_m, tau_ext, k3);
    flexible_joint_derivative(model, data, x + dt * k3, tau_m, tau_ext, k4);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    mj_step(h.model, h.data);
    h.get_state(x_mj);
    worst = std::max(worst, rel(x, x_mj));
  }
  std::printf("[mujoco] RK4 trajectory, 2000 steps: max rel state error %.2e\n", worst);
  EXPECT_LE(worst, tol::mujoco_rel);
}

TEST(MujocoDynamics, CrossCheckDetectsAModelMismatch) {
  // the check can fail: perturb one inertia entry of our model by 1e-6 relative
  const Model model = test::random_chain(4, 99);
  Model wrong = model;
  wrong.links[2].mass *= 1.0 + 1e-6;
  MjModelHandle h(model);
  Data data(wrong);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd q(model.k);
  for (int i = 0; i < model.k; ++i) q[i] = 3.0 * u(rng);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4 * model.k);
  x.head(model.k) = q;
  h.set_state(x);
  mj_forward(h.model, h.data);
  Eigen::MatrixXd full(h.model->nv, h.model->nv);
  mj_fullM(h.model, full.data(), h.data->qM);
  Eigen::MatrixXd M_mj(model.k, model.k);
  for (int i = 0; i < model.k; ++i)
    for (int j = 0; j < model.k; ++j) M_mj(i, j) = full(h.index.q_dof[i], h.index.q_dof[j]);
  EXPECT_GT(rel(crba(wrong, data, q), M_mj), tol::mujoco_rel);
}

TEST(RandomChain, IsDeterministicAndValid) {
  const Model a = test::random_chain(5, 42), b = test::random_chain(5, 42), c = test::random_chain(5, 43);
  EXPECT_EQ(a.k, 5);
  EXPECT_GT(check_uniqueness(a).margin(), 0.0);
  EXPECT_EQ(a.links[3].inertia, b.links[3].inertia);
  EXPECT_EQ(a.K_t, b.K_t);
  EXPECT_NE(a.links[3].axis, c.links[3].axis);
}

}  // namespace
}  // namespace psmc
