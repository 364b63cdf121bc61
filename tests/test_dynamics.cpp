// Core numerics of the dynamics: analytic ∂g/∂q, properties of M, CRBA against RNEA, a
// hand-derived planar 2-link arm, forward dynamics, the flexible-joint equations (3)–(5),
// the potential energy, the Newton–Raphson solver for q̄ (eq. 7–9) and the no-allocation
// guarantee of the hot-path functions.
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

#include "psmc/dynamics/cholesky.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"
#include "random_chain.hpp"
#include "support/allocation_counter.hpp"
#include "tolerances.hpp"


namespace {

/// Uniform random vector in [−a, a]^k.
Eigen::VectorXd rand_vec(std::mt19937_64& rng, int k, double a) {
  std::uniform_real_distribution<double> u(-a, a);
  return Eigen::VectorXd::NullaryExpr(k, [&] { return u(rng); });
}

/// ‖a − b‖∞ / max(‖b‖∞, floor).
double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double floor = 1e-300) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), floor);
}

/// The models the property tests run on: compact4 and two random chains.
std::vector<psmc::Model> test_models() {
  return {psmc::io::load_default_robot(), psmc::test::random_chain(5, 11), psmc::test::random_chain(7, 23)};
}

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
      EXPECT_LE(rel_err(M * ddq + nle, tau), 1e-12) << model.name;
      // without velocity and acceleration, RNEA is gravity
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(k);
      const Eigen::VectorXd g_rnea = psmc::rnea(model, data, q, zero, zero, true);
      EXPECT_LE(rel_err(psmc::gravity(model, data, q), g_rnea), 1e-12) << model.name;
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
  double worst = 0.0;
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
    worst = std::max({worst, eM, eg, ec, et, eU});
    EXPECT_LE(eM, psmc::tol::closed_form);
    EXPECT_LE(eg, psmc::tol::closed_form);
    EXPECT_LE(ec, psmc::tol::closed_form);
    EXPECT_LE(et, psmc::tol::closed_form);
    EXPECT_LE(eU, psmc::tol::closed_form);
  }
  std::printf("max planar 2-link closed form error (relative): %.3e\n", worst);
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
      EXPECT_LE(rel_err(tau_back, tau, 1.0), 1e-11) << model.name;
    }
  }
}

TEST(Dynamics, SmallCholeskyMatchesEigenLlt) {
  std::mt19937_64 rng(71);
  for (int n = 1; n <= 8; ++n) {
    psmc::SmallCholesky chol(n);
    for (int s = 0; s < 200; ++s) {
      // random SPD matrix with condition up to ~1e6: Q diag(λ) Qᵀ
      const Eigen::MatrixXd G = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return std::normal_distribution<>(0, 1)(rng); });
      const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(G).householderQ();
      Eigen::VectorXd lam(n);
      for (int i = 0; i < n; ++i) lam[i] = std::pow(10.0, std::uniform_real_distribution<>(-3, 3)(rng));
      const Eigen::MatrixXd A = Q * lam.asDiagonal() * Q.transpose();
      ASSERT_TRUE(chol.compute(A));
      // the factor reproduces A, and solves agree with Eigen's LLT
      const Eigen::MatrixXd L = chol.L().triangularView<Eigen::Lower>();
      EXPECT_LE((L * L.transpose() - A).norm() / A.norm(), 1e-14) << n;
      const Eigen::VectorXd b = rand_vec(rng, n, 1.0);
      Eigen::VectorXd x = b;
      chol.solve_in_place(x);
      const Eigen::VectorXd x_ref = A.llt().solve(b);
      EXPECT_LE((x - x_ref).norm() / x_ref.norm(), 1e-9) << n;  // cond ≤ 1e6 → ≤ ~1e-10 forward error
      EXPECT_LE((A * x - b).norm() / (A.norm() * x.norm()), 1e-14) << n;
    }
  }
}

TEST(Dynamics, SmallCholeskyRejectsIndefiniteAndNonFinite) {
  psmc::SmallCholesky chol(3);
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(3, 3);
  ASSERT_TRUE(chol.compute(A));
  // indefinite, singular, NaN and Inf entries: refused, and the solve gives NaN, not numbers
  Eigen::MatrixXd bad[5] = {A, A, A, A, A};
  bad[0](2, 2) = -1.0;
  bad[1](1, 1) = 0.0;
  bad[2](2, 1) = std::nan("");
  bad[3](0, 0) = std::numeric_limits<double>::infinity();
  bad[4] << 1, 2, 0, 2, 1, 0, 0, 0, 1;  // leading minor 1·1 − 2·2 < 0
  for (const Eigen::MatrixXd& B : bad) {
    EXPECT_FALSE(chol.compute(B)) << B;
    EXPECT_FALSE(chol.ok());
    Eigen::VectorXd x = Eigen::VectorXd::Ones(3);
    chol.solve_in_place(x);
    EXPECT_TRUE(x.array().isNaN().all());
  }
  // every size (the unrolled 2–7 and the general loops): a bad last pivot or a NaN below it
  for (int n = 1; n <= 8; ++n) {
    psmc::SmallCholesky c(n);
    Eigen::MatrixXd B = Eigen::MatrixXd::Identity(n, n);
    ASSERT_TRUE(c.compute(B)) << n;
    B(n - 1, n - 1) = -1e-12;
    EXPECT_FALSE(c.compute(B)) << n;
    B(n - 1, n - 1) = 1.0;
    B(n - 1, 0) = std::nan("");
    EXPECT_FALSE(c.compute(B)) << n;
    Eigen::VectorXd x = Eigen::VectorXd::Ones(n);
    c.solve_in_place(x);
    EXPECT_TRUE(x.array().isNaN().all()) << n;
  }
}

TEST(Dynamics, FlexibleJointEquationsResiduals) {
  for (const psmc::Model& model : {psmc::io::load_default_robot(), psmc::test::random_chain(5, 31)}) {
    psmc::Data data(model), ref(model);
    const int k = model.k;
    std::mt19937_64 rng(23);
    for (int s = 0; s < 50; ++s) {
      psmc::FlexState x(k);
      x.q = rand_vec(rng, k, M_PI);
      x.theta = x.q + rand_vec(rng, k, 0.1);
      x.dq = rand_vec(rng, k, 2.0);
      x.dtheta = rand_vec(rng, k, 2.0);
      const Eigen::VectorXd tau_m = rand_vec(rng, k, 20.0), tau_ext = rand_vec(rng, k, 3.0);
      psmc::flexible_joint_accelerations(model, data, x.q, x.theta, x.dq, x.dtheta, tau_m, tau_ext);
      // eq. (5) written out here
      const Eigen::VectorXd tau_t = (model.K_t.array() * (x.theta - x.q).array() +
                                     model.D_t.array() * (x.dtheta - x.dq).array()).matrix();
      EXPECT_LE(rel_err(data.tau_t, tau_t, 1.0), 1e-15);
      // eq. (3): M q̈ + c + g − τ_t − τ_ext = 0
      const Eigen::VectorXd r3 = psmc::rnea(model, ref, x.q, x.dq, data.ddq, true) - tau_t - tau_ext;
      EXPECT_LE(r3.cwiseAbs().maxCoeff(), 1e-11 * std::max(1.0, tau_t.cwiseAbs().maxCoeff())) << model.name;
      // eq. (4): B θ̈ + D_m θ̇ + τ_t − τ_m = 0
      const Eigen::VectorXd r4 = (model.B.array() * data.ddtheta.array() + model.D_m.array() * x.dtheta.array() +
                                  tau_t.array() - tau_m.array()).matrix();
      EXPECT_LE(r4.cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, tau_m.cwiseAbs().maxCoeff())) << model.name;
      // the stacked derivative [q̇; θ̇; q̈; θ̈]
      Eigen::VectorXd xv(4 * k), dx(4 * k);
      xv << x.q, x.theta, x.dq, x.dtheta;
      psmc::flexible_joint_derivative(model, ref, xv, tau_m, tau_ext, dx);
      EXPECT_EQ((dx.segment(0, k) - x.dq).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_EQ((dx.segment(k, k) - x.dtheta).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_LE(rel_err(dx.segment(2 * k, k), data.ddq, 1.0), 1e-13);
      EXPECT_LE(rel_err(dx.segment(3 * k, k), data.ddtheta, 1.0), 1e-13);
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
    EXPECT_NEAR(dq.dot(c), dT, 1e-7 * std::max(1.0, std::abs(dT)));
  }
}

// ---------------------------------------------------------------------------------------------
// Equivalent link position q̄ (eq. 6–9)

/// q̄* for θ: Newton–Raphson to the tightest stop rule, many iterations allowed.
Eigen::VectorXd qbar_reference(const psmc::Model& model, const Eigen::VectorXd& theta) {
  psmc::QbarData qd(model);
  psmc::reset_qbar(qd, theta);
  psmc::QbarOptions opt;
  opt.r_max = 50;
  opt.tolerance = 0.0;
  opt.residual_tolerance = 0.0;
  psmc::solve_qbar(model, qd, theta, Eigen::VectorXd::Zero(model.k), opt);
  return qd.qbar;
}

TEST(EquivalentPosition, ColdStartConvergesQuadratically) {
  double worst_C = 0.0;
  for (const psmc::Model& model : {psmc::io::load_default_robot(), psmc::test::random_chain(4, 43)}) {
  const int k = model.k;
  std::mt19937_64 rng(41);
  for (int s = 0; s < 20; ++s) {
    const Eigen::VectorXd theta = rand_vec(rng, k, M_PI);
    const Eigen::VectorXd q_star = qbar_reference(model, theta);
    // q̄* really solves g(q̄) = K_t(θ − q̄)
    psmc::Data data(model);
    const Eigen::VectorXd r = psmc::gravity(model, data, q_star) - (model.K_t.array() * (theta - q_star).array()).matrix();
    ASSERT_LE(r.cwiseAbs().maxCoeff(), psmc::tol::qbar_residual);
    // e_j = ‖q̄_j − q̄*‖∞ after j iterations from the cold start q̄_0 = θ
    std::vector<double> e{(theta - q_star).lpNorm<Eigen::Infinity>()};
    for (int j = 1; j <= 6; ++j) {
      psmc::QbarData qd(model);
      psmc::reset_qbar(qd, theta);
      psmc::QbarOptions opt;
      opt.r_max = j;
      opt.tolerance = 0.0;
      opt.residual_tolerance = 0.0;
      psmc::solve_qbar(model, qd, theta, Eigen::VectorXd::Zero(k), opt);
      ASSERT_EQ(qd.iterations, j);
      e.push_back((qd.qbar - q_star).lpNorm<Eigen::Infinity>());
    }
    // quadratic while above round-off: e_{j+1} ≤ C e_j², C of the order of ‖∂²g‖/(2 λ_min(J_U))
    for (size_t j = 0; j + 1 < e.size(); ++j) {
      if (e[j] < 1e-7 || e[j + 1] < 1e-14) break;
      const double C = e[j + 1] / (e[j] * e[j]);
      worst_C = std::max(worst_C, C);
      EXPECT_LE(C, 1.0) << "sample " << s << " iteration " << j << ": e_j = " << e[j] << ", e_j+1 = " << e[j + 1];
    }
    // and it reaches round-off in a few steps
    EXPECT_LE(e[4], 1e-14) << "sample " << s;
    if (s == 0) {
      std::printf("%s cold start errors e_j:", model.name.c_str());
      for (double v : e) std::printf(" %.2e", v);
      std::printf("\n");
    }
  }
  }
  std::printf("largest e_{j+1}/e_j^2 observed: %.3g\n", worst_C);
}

TEST(EquivalentPosition, ReusedFactorGivesTheSameBitsAsAFreshSolve) {
  // A solver kept across samples reuses g(q̄) and the J_U factor of its last call; a fresh
  // solver started from the same q̄ evaluates them again. Both must agree to the last bit,
  // along a moving θ, while θ is held (no Newton step), and after q̄ is edited by hand.
  for (const psmc::Model& model : {psmc::io::load_default_robot(), psmc::test::random_chain(4, 53)}) {
    const int k = model.k;
    std::mt19937_64 rng(59);
    Eigen::VectorXd theta = rand_vec(rng, k, 1.0), dtheta = rand_vec(rng, k, 1.0);
    psmc::QbarData kept(model);
    psmc::reset_qbar(kept, theta);
    int zero_step_samples = 0;
    for (int n = 0; n < 400; ++n) {
      // samples 100–199: θ held; sample 300: q̄ moved by hand (the reuse must not apply)
      if (n < 100 || n >= 200) theta += 1e-3 * dtheta;
      if (n == 300) kept.qbar.array() += 1e-4;
      psmc::QbarData fresh(model);
      fresh.qbar = kept.qbar;
      const bool ok_kept = psmc::solve_qbar(model, kept, theta, dtheta);
      const bool ok_fresh = psmc::solve_qbar(model, fresh, theta, dtheta);
      ASSERT_EQ(ok_kept, ok_fresh) << model.name << " sample " << n;
      ASSERT_EQ(kept.iterations, fresh.iterations) << model.name << " sample " << n;
      ASSERT_TRUE(kept.qbar == fresh.qbar) << model.name << " sample " << n;
      ASSERT_TRUE(kept.dqbar == fresh.dqbar) << model.name << " sample " << n;
      ASSERT_TRUE(kept.g == fresh.g) << model.name << " sample " << n;
      ASSERT_EQ(kept.residual_norm, fresh.residual_norm) << model.name << " sample " << n;
      if (kept.iterations == 0) ++zero_step_samples;
    }
    // the held θ really exercised the path without a Newton step
    EXPECT_GE(zero_step_samples, 90) << model.name;
  }
}

TEST(EquivalentPosition, MassFactorAtQbarIsMOfTheReturnedQbar) {
  // factor_mass_at_qbar (the M⁻¹(q̄) of eq. 31) is M at the returned q̄, bit for bit, on every
  // path of the solver (Newton steps, no step with θ held, reuse, q̄ edited by hand, r_max
  // reached) and without a solve (after a reset, q̄ = θ)
  for (const psmc::Model& model : {psmc::io::load_default_robot(), psmc::test::random_chain(4, 61)}) {
    const int k = model.k;
    std::mt19937_64 rng(67);
    Eigen::VectorXd theta = rand_vec(rng, k, 1.0), dtheta = rand_vec(rng, k, 1.0);
    psmc::QbarData qd(model);
    psmc::Data ref(model);
    psmc::reset_qbar(qd, theta);
    int not_converged = 0;
    const Eigen::VectorXd b = rand_vec(rng, k, 1.0);
    auto check = [&](int n) {
      const Eigen::MatrixXd M_ref = psmc::crba(model, ref, qd.qbar);
      const psmc::SmallCholesky& M = psmc::factor_mass_at_qbar(model, qd);
      ASSERT_TRUE(qd.dyn.M == M_ref) << model.name << " sample " << n;
      Eigen::VectorXd x = b;
      M.solve_in_place(x);
      // a backward-stable solve: residual at round-off relative to ‖M‖ ‖x‖
      ASSERT_LT((M_ref * x - b).norm(), psmc::tol::closed_form * M_ref.norm() * x.norm()) << model.name << " sample " << n;
    };
    check(-1);
    for (int n = 0; n < 300; ++n) {
      if (n < 100 || n >= 150) theta += 1e-3 * dtheta;
      if (n == 200) qd.qbar.array() -= 1e-3;
      if (n == 250) {
        psmc::reset_qbar(qd, theta);
        check(n);
      }
      psmc::QbarOptions opt;
      if (n % 37 == 0) {
        // a jump that one Newton step cannot close
        theta += rand_vec(rng, k, 0.3);
        opt.r_max = 1;
      }
      if (!psmc::solve_qbar(model, qd, theta, dtheta, opt)) ++not_converged;
      check(n);
    }
    EXPECT_GE(not_converged, 3) << model.name;
  }
}

TEST(EquivalentPosition, WarmStartAlongTrajectory) {
  // θ moves at 1 rad/s per joint (signs alternate), sampled at T = 1 ms; warm start from the previous q̄
  const psmc::Model model = psmc::io::load_default_robot();
  const int k = model.k;
  const double T = 1e-3;
  Eigen::VectorXd dtheta(k);
  for (int i = 0; i < k; ++i) dtheta[i] = (i % 2 == 0) ? 1.0 : -1.0;
  Eigen::VectorXd theta = Eigen::VectorXd::LinSpaced(k, 0.3, -0.4);
  psmc::QbarData qd(model);
  psmc::reset_qbar(qd, theta);
  ASSERT_TRUE(psmc::solve_qbar(model, qd, theta, dtheta));
  int max_it = 0;
  double max_res = 0.0;
  psmc::Data data(model);
  for (int n = 1; n <= 3000; ++n) {
    theta += T * dtheta;
    ASSERT_TRUE(psmc::solve_qbar(model, qd, theta, dtheta)) << "sample " << n;
    max_it = std::max(max_it, qd.iterations);
    // residual recomputed here, independently of the solver's own report
    const Eigen::VectorXd r = psmc::gravity(model, data, qd.qbar) - (model.K_t.array() * (theta - qd.qbar).array()).matrix();
    max_res = std::max(max_res, r.lpNorm<Eigen::Infinity>());
    EXPECT_LE(qd.iterations, 2) << "sample " << n;
    EXPECT_LE(r.lpNorm<Eigen::Infinity>(), psmc::tol::qbar_residual) << "sample " << n;
    EXPECT_LE(qd.residual_norm, psmc::tol::qbar_residual) << "sample " << n;
  }
  std::printf("warm start over 3000 samples: max iterations %d, max residual %.3e N m\n", max_it, max_res);
}

TEST(EquivalentPosition, QbarDotMatchesFiniteDifferences) {
  // eq. (9): q̄̇ = J_U^{-1} K_t θ̇ against (q̄(θ + h θ̇) − q̄(θ − h θ̇)) / 2h
  for (const psmc::Model& model : {psmc::io::load_default_robot(), psmc::test::random_chain(4, 43)}) {
    const int k = model.k;
    std::mt19937_64 rng(47);
    double worst = 0.0;
    for (int s = 0; s < 20; ++s) {
      const Eigen::VectorXd theta = rand_vec(rng, k, M_PI), dtheta = rand_vec(rng, k, 2.0);
      psmc::QbarData qd(model);
      psmc::reset_qbar(qd, theta);
      psmc::QbarOptions opt;
      opt.r_max = 50;
      ASSERT_TRUE(psmc::solve_qbar(model, qd, theta, dtheta, opt));
      const double h = psmc::tol::fd_step;
      const Eigen::VectorXd fd = (qbar_reference(model, theta + h * dtheta) - qbar_reference(model, theta - h * dtheta)) / (2 * h);
      const double e = rel_err(qd.dqbar, fd, 1.0);
      worst = std::max(worst, e);
      EXPECT_LE(e, psmc::tol::fd_jacobian) << model.name << " analytic " << qd.dqbar.transpose() << " FD " << fd.transpose();
    }
    std::printf("%s: max |dqbar − FD| %.3e\n", model.name.c_str(), worst);
  }
}

TEST(EquivalentPosition, ReportsNonConvergenceWithinRmax) {
  // one iteration from a cold start cannot meet the tolerance: reported as not converged
  const psmc::Model model = psmc::io::load_default_robot();
  Eigen::VectorXd theta(4);
  theta << 1.0, 0.5, -0.3, 1.2;
  psmc::QbarData qd(model);
  psmc::reset_qbar(qd, theta);
  psmc::QbarOptions opt;
  opt.r_max = 1;
  EXPECT_FALSE(psmc::solve_qbar(model, qd, theta, Eigen::VectorXd::Zero(4), opt));
  EXPECT_EQ(qd.iterations, 1);
  EXPECT_GT(qd.residual_norm, psmc::tol::qbar_residual);
}

// ---------------------------------------------------------------------------------------------
// No heap allocation in the hot path.
//
// Two guards. (1) Eigen's EIGEN_RUNTIME_NO_MALLOC switch: the tests link psmc_checked, the library
// compiled with that macro and without NDEBUG, so an Eigen allocation inside
// set_is_malloc_allowed(false) aborts. (2) A count of every heap call of the thread while the
// region is open (tests/support/allocation_counter.hpp), which also catches allocations that do
// not go through Eigen (std::vector, std::string, ...).

TEST(Dynamics, EigenNoMallocGuardIsActive) {
  // the Eigen guard must be able to fail in this binary
#if defined(EIGEN_RUNTIME_NO_MALLOC) && !defined(NDEBUG)
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(1000);
        v.setOnes();
        std::printf("%g\n", v.sum());
      },
      "heap allocation is forbidden");
#else
  GTEST_SKIP() << "Eigen's malloc guard is compiled out (NDEBUG or no EIGEN_RUNTIME_NO_MALLOC)";
#endif
}

TEST(Dynamics, AllocationCounterDetectsAllocations) {
  // the guard itself must be able to fail
  if (!psmc::test::heap_calls_counted()) GTEST_SKIP() << "malloc counting disabled in this build (sanitizer)";
  psmc::test::start_counting_heap_calls();
  Eigen::VectorXd v(1000);
  v.setOnes();
  const long n = psmc::test::stop_counting_heap_calls().allocations;
  EXPECT_GE(n, 1);
  EXPECT_EQ(v.sum(), 1000.0);
  // and allocations made inside the library (Data's constructor, compiled in src/)
  const psmc::Model model = psmc::io::load_default_robot();
  psmc::test::start_counting_heap_calls();
  {
    psmc::Data data(model);
    EXPECT_EQ(data.k, 4);
  }
  EXPECT_GE(psmc::test::stop_counting_heap_calls().allocations, 1);
}

TEST(Dynamics, HotPathDoesNotAllocate) {
  for (const psmc::Model& model : {psmc::io::load_default_robot(), psmc::test::random_chain(6, 53)}) {
    const int k = model.k;
    psmc::Data data(model);
    psmc::QbarData qd(model);
    std::mt19937_64 rng(59);
    const Eigen::VectorXd q = rand_vec(rng, k, 1.0), dq = rand_vec(rng, k, 1.0), ddq = rand_vec(rng, k, 1.0);
    const Eigen::VectorXd tau = rand_vec(rng, k, 5.0), tau_ext = Eigen::VectorXd::Zero(k);
    Eigen::VectorXd x(4 * k), dx(4 * k);
    x << q, q + rand_vec(rng, k, 0.05), dq, dq;
    Eigen::VectorXd theta = q, dtheta = dq;
    psmc::reset_qbar(qd, theta);
    // warm up once with allocation allowed
    psmc::rnea(model, data, q, dq, ddq, true);
    psmc::crba(model, data, q);
    psmc::gravity_and_jacobian(model, data, q);
    psmc::forward_dynamics(model, data, q, dq, tau);
    psmc::flexible_joint_derivative(model, data, x, tau, tau_ext, dx);
    psmc::solve_qbar(model, qd, theta, dtheta);
    double sink = 0.0;
    psmc::test::start_counting_heap_calls();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int n = 0; n < 10; ++n) {
      theta[0] += 1e-3;
      sink += psmc::rnea(model, data, q, dq, ddq, true)[0];
      sink += psmc::rnea(model, data, q, dq, ddq, false)[0];
      sink += psmc::nonlinear_effects(model, data, q, dq)[0];
      sink += psmc::crba(model, data, q)(0, 0);
      sink += psmc::gravity(model, data, q)[0];
      psmc::gravity_and_jacobian(model, data, q);
      sink += data.dgdq(0, 0);
      sink += psmc::forward_dynamics(model, data, q, dq, tau)[0];
      psmc::flexible_joint_derivative(model, data, x, tau, tau_ext, dx);
      sink += dx[0];
      psmc::solve_qbar(model, qd, theta, dtheta);
      sink += qd.qbar[0];
      // a cold start as well (more Newton iterations)
      psmc::reset_qbar(qd, theta);
      psmc::solve_qbar(model, qd, theta, dtheta);
      sink += qd.qbar[0];
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(psmc::test::stop_counting_heap_calls().total(), 0) << model.name << ": heap calls in the hot path";
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
