#pragma once
// Helpers of the dynamics tests (test_rigid_body, test_cholesky, test_flexible_joint,
// test_equivalent_position, test_dynamics).
#include <Eigen/Core>
#include <algorithm>
#include <random>
#include <vector>

#include "psmc/io/robot_files.hpp"
#include "random_chain.hpp"

namespace psmc::test {

/// Uniform random vector in [−a, a]^k.
inline Eigen::VectorXd rand_vec(std::mt19937_64& rng, int k, double a) {
  std::uniform_real_distribution<double> u(-a, a);
  return Eigen::VectorXd::NullaryExpr(k, [&] { return u(rng); });
}

/// ‖a − b‖∞ / max(‖b‖∞, floor).
inline double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double floor = 1e-300) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), floor);
}

/// The models the property tests run on: compact4 and two random chains.
inline std::vector<psmc::Model> test_models() {
  return {psmc::io::load_default_robot(), psmc::test::random_chain(5, 11), psmc::test::random_chain(7, 23)};
}

}  // namespace psmc::test
