// The equivalent link position q̄ (eq. 6–9): Newton–Raphson convergence, the reuse of the last
// factor, M(q̄) for the torque loop, warm starts, q̄̇ against finite differences, r_max.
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
      if (e[j] < psmc::tol::qbar_quadratic_floor || e[j + 1] < psmc::tol::qbar_converged) break;
      const double C = e[j + 1] / (e[j] * e[j]);
      worst_C = std::max(worst_C, C);
      EXPECT_LE(C, 1.0) << "sample " << s << " iteration " << j << ": e_j = " << e[j] << ", e_j+1 = " << e[j + 1];
    }
    // and it reaches round-off in a few steps
    EXPECT_LE(e[4], psmc::tol::qbar_converged) << "sample " << s;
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

}  // namespace
