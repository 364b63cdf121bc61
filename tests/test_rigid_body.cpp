// The rigid-body algorithms (docs/dynamics.md): analytic ∂g/∂q against central differences,
// properties of M, CRBA against RNEA columns, RNEA = M q̈ + c + g, a hand-derived planar
// 2-link arm (with the ABA's q̈), forward dynamics against RNEA, the ABA against CRBA + Cholesky,
// and the energies (∂U/∂q = g, ½q̇ᵀMq̇).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dynamics_test_util.hpp"
#include "psmc/dynamics/cholesky.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"

namespace {

using psmc::test::rand_vec;
using psmc::test::rel_err;
using psmc::test::test_models;

// ---------------------------------------------------------------------------------------------
// ∂g/∂q, M, CRBA

TEST(Dynamics, GravityJacobianMatchesCentralDifferences) {
  double worst = 0.0;
  for (const psmc::Model& model : test_models()) {
    psmc::Data data(model), fd(model);
    std::mt19937_64 rng(7);
    const int k = model.k;
    for (int s = 0; s < 50; ++s) {
      const Eigen::VectorXd q = rand_vec(rng, k, M_PI);
      psmc::gravity_and_jacobian(model, data, q);
      const Eigen::VectorXd g0 = data.g;
      // the gravity of gravity_and_jacobian is the gravity of gravity()
      EXPECT_LE((g0 - psmc::gravity(model, fd, q)).cwiseAbs().maxCoeff(), 0.0);
      Eigen::MatrixXd J(k, k);
      for (int j = 0; j < k; ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[j] += psmc::tol::fd_step;
        qm[j] -= psmc::tol::fd_step;
        const Eigen::VectorXd gp = psmc::gravity(model, fd, qp);
        const Eigen::VectorXd gm = psmc::gravity(model, fd, qm);
        J.col(j) = (gp - gm) / (2.0 * psmc::tol::fd_step);
      }
      const double e = rel_err(data.dgdq, J, 1.0);
      worst = std::max(worst, e);
      EXPECT_LE(e, psmc::tol::fd_jacobian) << model.name << "\nanalytic\n" << data.dgdq << "\nFD\n" << J;
      // symmetric: it is the Hessian of U
      EXPECT_LE(rel_err(data.dgdq, data.dgdq.transpose(), 1.0), psmc::tol::symmetric);
    }
  }
  std::printf("max |dg/dq − FD| (relative to max(1, |FD|)): %.3e\n", worst);
}

TEST(Dynamics, GravityJacobianAtLastReusesKinematics) {
  // gravity_jacobian_at_last after gravity() equals gravity_and_jacobian at the same q
  const psmc::Model model = psmc::io::load_default_robot();
  psmc::Data a(model), b(model);
  std::mt19937_64 rng(3);
  const Eigen::VectorXd q = rand_vec(rng, model.k, 2.0);
  psmc::gravity_and_jacobian(model, a, q);
  psmc::gravity(model, b, q);
  psmc::gravity_jacobian_at_last(model, b);
  EXPECT_EQ((a.dgdq - b.dgdq).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Dynamics, MassMatrixSymmetricPositiveDefinite) {
  for (const psmc::Model& model : test_models()) {
    psmc::Data data(model);
    std::mt19937_64 rng(5);
    for (int s = 0; s < 100; ++s) {
      const Eigen::MatrixXd M = psmc::crba(model, data, rand_vec(rng, model.k, M_PI));
      EXPECT_LE(rel_err(M, M.transpose()), psmc::tol::symmetric) << model.name;
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M);
      EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << model.name << "\n" << M;
    }
  }
}

TEST(Dynamics, CrbaMatchesRneaColumns) {
  // column j of M is RNEA(q, q̇ = 0, q̈ = e_j) without gravity
  double worst = 0.0;
  for (const psmc::Model& model : test_models()) {
    psmc::Data data(model), ref(model);
    const int k = model.k;
    std::mt19937_64 rng(9);
    for (int s = 0; s < 50; ++s) {
      const Eigen::VectorXd q = rand_vec(rng, k, M_PI);
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(k);
      Eigen::MatrixXd M_rnea(k, k);
      for (int j = 0; j < k; ++j) M_rnea.col(j) = psmc::rnea(model, ref, q, zero, Eigen::VectorXd::Unit(k, j), false);
      const double e = rel_err(psmc::crba(model, data, q), M_rnea);
      worst = std::max(worst, e);
      EXPECT_LE(e, psmc::tol::crba_vs_rnea) << model.name;
    }
  }
  std::printf("max CRBA vs RNEA columns (relative): %.3e\n", worst);
}

TEST(Dynamics, RneaIsMqddPlusNonlinearEffects) {
  // τ = M q̈ + c + g, and c + g from nonlinear_effects, g from gravity
  for (const psmc::Model& model : test_models()) {
    psmc::Data data(model);
    const int k = model.k;
    std::mt19937_64 rng(13);
    for (int s = 0; s < 50; ++s) {
      const Eigen::VectorXd q = rand_vec(rng, k, M_PI), dq = rand_vec(rng, k, 2.0), ddq = rand_vec(rng, k, 5.0);
      const Eigen::VectorXd tau = psmc::rnea(model, data, q, dq, ddq, true);
      const Eigen::MatrixXd M = psmc::crba(model, data, q);
      const Eigen::VectorXd nle = psmc::nonlinear_effects(model, data, q, dq);
      EXPECT_LE(rel_err(M * ddq + nle, tau), psmc::tol::crba_vs_rnea) << model.name;
      // without velocity and acceleration, RNEA is gravity
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(k);
      const Eigen::VectorXd g_rnea = psmc::rnea(model, data, q, zero, zero, true);
      EXPECT_LE(rel_err(psmc::gravity(model, data, q), g_rnea), psmc::tol::gravity_vs_rnea) << model.name;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Closed-form planar 2-link arm

/// Two revolute joints about y, links along −z: link 1 (length l1) has its CoM at (0, 0, −a1),
/// link 2 its CoM at (0, 0, −a2) from joint 2, which sits at (0, 0, −l1) in body 1's frame.
struct TwoLink {
  double m1 = 1.7, m2 = 0.9, l1 = 0.45, a1 = 0.21, a2 = 0.17, I1 = 0.031, I2 = 0.012, g = 9.81;

  psmc::Model model() const {
    psmc::Model m;
    m.name = "planar2";
    m.k = 2;
    m.links.resize(2);
    for (int i = 0; i < 2; ++i) m.links[i].axis = Eigen::Vector3d::UnitY();
    m.links[0].mass = m1;
    m.links[0].com = Eigen::Vector3d(0, 0, -a1);
    // inertia about the CoM: only Iyy enters the planar dynamics; the others are arbitrary but valid
    m.links[0].inertia = Eigen::Vector3d(0.03, I1, 0.004).asDiagonal();
    m.links[1].p0 = Eigen::Vector3d(0, 0, -l1);
    m.links[1].mass = m2;
    m.links[1].com = Eigen::Vector3d(0, 0, -a2);
    m.links[1].inertia = Eigen::Vector3d(0.011, I2, 0.002).asDiagonal();
    m.gravity = Eigen::Vector3d(0, 0, -g);
    return m;
  }
  // Hand derivation: CoM positions x = −l sin q, z = −l cos q (rotation about y);
  // T = ½ Σ (m v² + I ω²), U = Σ m g z.
  Eigen::Matrix2d M(const Eigen::Vector2d& q) const {
    const double c2 = std::cos(q[1]);
    Eigen::Matrix2d out;
    out(0, 0) = I1 + m1 * a1 * a1 + I2 + m2 * (l1 * l1 + a2 * a2 + 2.0 * l1 * a2 * c2);
    out(0, 1) = out(1, 0) = I2 + m2 * (a2 * a2 + l1 * a2 * c2);
    out(1, 1) = I2 + m2 * a2 * a2;
    return out;
  }
  Eigen::Vector2d c(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const {
    const double h = m2 * l1 * a2 * std::sin(q[1]);
    return Eigen::Vector2d(-h * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]), h * dq[0] * dq[0]);
  }
  Eigen::Vector2d grav(const Eigen::Vector2d& q) const {
    const double s1 = std::sin(q[0]), s12 = std::sin(q[0] + q[1]);
    return Eigen::Vector2d(m1 * g * a1 * s1 + m2 * g * (l1 * s1 + a2 * s12), m2 * g * a2 * s12);
  }
  double U(const Eigen::Vector2d& q) const {
    return -m1 * g * a1 * std::cos(q[0]) - m2 * g * (l1 * std::cos(q[0]) + a2 * std::cos(q[0] + q[1]));
  }
};

TEST(Dynamics, PlanarTwoLinkClosedForm) {
  const TwoLink arm;
  const psmc::Model model = arm.model();
  psmc::Data data(model);
  std::mt19937_64 rng(17);
  double worst = 0.0, worst_aba = 0.0;
  for (int s = 0; s < 200; ++s) {
    const Eigen::Vector2d q = rand_vec(rng, 2, M_PI), dq = rand_vec(rng, 2, 3.0), ddq = rand_vec(rng, 2, 10.0);
    const Eigen::VectorXd qx = q, dqx = dq, ddqx = ddq;
    const double eM = rel_err(psmc::crba(model, data, qx), arm.M(q));
    const Eigen::VectorXd g_ours = psmc::gravity(model, data, qx);
    const double eg = rel_err(g_ours, arm.grav(q), 1.0);
    const Eigen::VectorXd c_ours = psmc::nonlinear_effects(model, data, qx, dqx) - g_ours;
    const double ec = rel_err(c_ours, arm.c(q, dq), 1.0);
    const Eigen::Vector2d tau_ref = arm.M(q) * ddq + arm.c(q, dq) + arm.grav(q);
    const double et = rel_err(psmc::rnea(model, data, qx, dqx, ddqx, true), tau_ref, 1.0);
    const double eU = std::abs(psmc::potential_energy(model, data, qx) - arm.U(q)) / std::max(1.0, std::abs(arm.U(q)));
    // the articulated-body algorithm given the hand-derived τ returns q̈
    const Eigen::VectorXd tau_x = tau_ref;
    const double ea = rel_err(psmc::aba(model, data, qx, dqx, tau_x), ddq, 1.0);
    worst = std::max({worst, eM, eg, ec, et, eU});
    worst_aba = std::max(worst_aba, ea);
    EXPECT_LE(ea, psmc::tol::closed_form);
    EXPECT_LE(eM, psmc::tol::closed_form);
    EXPECT_LE(eg, psmc::tol::closed_form);
    EXPECT_LE(ec, psmc::tol::closed_form);
    EXPECT_LE(et, psmc::tol::closed_form);
    EXPECT_LE(eU, psmc::tol::closed_form);
  }
  std::printf("max planar 2-link closed form error (relative): %.3e, ABA q̈ %.3e\n", worst, worst_aba);
}

// ---------------------------------------------------------------------------------------------
// Forward dynamics, flexible joints, energy

TEST(Dynamics, ForwardDynamicsInvertsRnea) {
  for (const psmc::Model& model : test_models()) {
    psmc::Data data(model), ref(model);
    const int k = model.k;
    std::mt19937_64 rng(19);
    for (int s = 0; s < 50; ++s) {
      const Eigen::VectorXd q = rand_vec(rng, k, M_PI), dq = rand_vec(rng, k, 2.0), tau = rand_vec(rng, k, 10.0);
      const Eigen::VectorXd ddq = psmc::forward_dynamics(model, data, q, dq, tau);
      // M q̈ + c + g = τ, evaluated by an independent RNEA call
      const Eigen::VectorXd tau_back = psmc::rnea(model, ref, q, dq, ddq, true);
      EXPECT_LE(rel_err(tau_back, tau, 1.0), psmc::tol::forward_inverse_roundtrip) << model.name;
    }
  }
}

// The articulated-body algorithm against the CRBA + Cholesky path (an independent algorithm:
// M formed, then solved) and against an independent RNEA, on random chains k = 2..64, and the
// dispatch of forward_dynamics at aba_min_joints.
TEST(Dynamics, AbaMatchesCrbaOnRandomChains) {
  double worst = 0.0, worst_back = 0.0;
  for (int k = 2; k <= 64; ++k) {
    // every k to 16, then every fourth (the algorithm has no size-dependent branch)
    if (k > 16 && k % 4 != 0) continue;
    const psmc::Model model = psmc::test::random_chain_unchecked(k, 4000 + static_cast<std::uint64_t>(k));
    psmc::Data data(model), ref(model);
    std::mt19937_64 rng(31 + static_cast<std::uint64_t>(k));
    for (int s = 0; s < 10; ++s) {
      const Eigen::VectorXd q = rand_vec(rng, k, M_PI), dq = rand_vec(rng, k, 2.0), tau = rand_vec(rng, k, 10.0);
      const Eigen::VectorXd ddq_crba = psmc::forward_dynamics_crba(model, ref, q, dq, tau);
      const Eigen::VectorXd ddq = psmc::aba(model, data, q, dq, tau);
      const double e = rel_err(ddq, ddq_crba, 1.0);
      // M q̈ + c + g = τ by an independent RNEA call
      const double e_back = rel_err(psmc::rnea(model, ref, q, dq, ddq, true), tau, 1.0);
      worst = std::max(worst, e);
      worst_back = std::max(worst_back, e_back);
      EXPECT_LE(e, psmc::tol::aba_vs_crba) << model.name << " sample " << s;
      EXPECT_LE(e_back, psmc::tol::forward_inverse_roundtrip) << model.name << " sample " << s;
      // forward_dynamics is the CRBA path below the crossover and the ABA from it on, bit for bit
      const Eigen::VectorXd& chosen = k >= psmc::aba_min_joints ? ddq : ddq_crba;
      EXPECT_TRUE(psmc::forward_dynamics(model, ref, q, dq, tau) == chosen) << model.name;
    }
  }
  std::printf("ABA vs CRBA + Cholesky, k = 2..64: max rel. error %.3e, RNEA round trip %.3e\n", worst, worst_back);
}

// The same with coordinate-axis joints at R0 = I and joints at their parent's origin (the
// plane-rotation and p0 = 0 branches of the ABA).
TEST(Dynamics, AbaMatchesCrbaWithCoordinateAxes) {
  for (int k : {3, 8, 24}) {
    psmc::Model model = psmc::test::random_chain_unchecked(k, 5000 + static_cast<std::uint64_t>(k));
    for (int i = 0; i < k; ++i) {
      psmc::Link& L = model.links[i];
      if (i % 3 != 2) L.R0 = Eigen::Matrix3d::Identity();
      L.axis = Eigen::Vector3d::Unit(i % 3) * ((i % 2) ? -1.0 : 1.0);
      if (i % 4 == 1) L.p0.setZero();
    }
    psmc::Data data(model), ref(model);
    std::mt19937_64 rng(37);
    for (int s = 0; s < 10; ++s) {
      const Eigen::VectorXd q = rand_vec(rng, k, M_PI), dq = rand_vec(rng, k, 2.0), tau = rand_vec(rng, k, 10.0);
      const Eigen::VectorXd ddq_crba = psmc::forward_dynamics_crba(model, ref, q, dq, tau);
      EXPECT_LE(rel_err(psmc::aba(model, data, q, dq, tau), ddq_crba, 1.0), psmc::tol::aba_vs_crba) << model.name;
    }
  }
}

TEST(Dynamics, PotentialEnergyGradientIsGravity) {
  for (const psmc::Model& model : test_models()) {
    psmc::Data data(model);
    const int k = model.k;
    std::mt19937_64 rng(29);
    for (int s = 0; s < 30; ++s) {
      const Eigen::VectorXd q = rand_vec(rng, k, M_PI);
      const Eigen::VectorXd g = psmc::gravity(model, data, q);
      Eigen::VectorXd grad(k);
      for (int j = 0; j < k; ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[j] += psmc::tol::fd_step;
        qm[j] -= psmc::tol::fd_step;
        grad[j] = (psmc::potential_energy(model, data, qp) - psmc::potential_energy(model, data, qm)) /
                  (2.0 * psmc::tol::fd_step);
      }
      EXPECT_LE(rel_err(grad, g, 1.0), psmc::tol::fd_jacobian) << model.name;
    }
  }
}

TEST(Dynamics, KineticEnergyIsHalfQdotMQdot) {
  // ½ q̇ᵀ M q̇ against the power identity q̇ᵀ (τ − g) = d/dt(T) at q̈ = 0: q̇ᵀ c = ½ q̇ᵀ Ṁ q̇
  const psmc::Model model = psmc::io::load_default_robot();
  psmc::Data data(model);
  std::mt19937_64 rng(37);
  const int k = model.k;
  for (int s = 0; s < 20; ++s) {
    const Eigen::VectorXd q = rand_vec(rng, k, M_PI), dq = rand_vec(rng, k, 2.0);
    const double h = 1e-6;
    // d/dt T along q(t) = q + t q̇ (q̈ = 0) by central differences
    const double dT = (psmc::kinetic_energy(model, data, q + h * dq, dq) - psmc::kinetic_energy(model, data, q - h * dq, dq)) / (2 * h);
    const Eigen::VectorXd c = psmc::nonlinear_effects(model, data, q, dq) - psmc::gravity(model, data, q);
    // with q̈ = 0: q̇ᵀ c = q̇ᵀ(C q̇) and skew-symmetry of Ṁ − 2C gives q̇ᵀ c = ½ q̇ᵀ Ṁ q̇ = dT/dt
    EXPECT_NEAR(dq.dot(c), dT, psmc::tol::coriolis_power_fd * std::max(1.0, std::abs(dT)));
  }
}

}  // namespace
