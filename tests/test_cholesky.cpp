// The small Cholesky factorisation of the hot path (dynamics/cholesky.hpp) against Eigen's LLT,
// and its refusal of indefinite and non-finite matrices.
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
      EXPECT_LE((L * L.transpose() - A).norm() / A.norm(), psmc::tol::cholesky_backward) << n;
      const Eigen::VectorXd b = rand_vec(rng, n, 1.0);
      Eigen::VectorXd x = b;
      chol.solve_in_place(x);
      const Eigen::VectorXd x_ref = A.llt().solve(b);
      EXPECT_LE((x - x_ref).norm() / x_ref.norm(), psmc::tol::cholesky_forward) << n;  // cond ≤ 1e6 → ≤ ~1e-10 forward error
      EXPECT_LE((A * x - b).norm() / (A.norm() * x.norm()), psmc::tol::cholesky_backward) << n;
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

}  // namespace
