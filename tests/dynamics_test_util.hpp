#pragma once
// Helpers of the dynamics tests (test_rigid_body, test_cholesky, test_flexible_joint,
// test_equivalent_position, test_dynamics, test_specialised_kernels, test_compiled_kernels).
#include <Eigen/Core>
#include <algorithm>
#include <random>
#include <vector>

#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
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

/// The flexible-joint right-hand side (what RK4 evaluates four times a sample) of one model on two
/// workspaces (say, a kernel path and the generic one) at `states` random states: x, τ_ext in
/// [−2, 2], τ_m in [−10, 10]. Returns the worst ‖dx_a − dx_b‖∞ / ‖dx_b‖∞.
inline double worst_derivative_difference(const Model& model, Data& a, Data& b, int states, std::uint64_t seed) {
  const int k = model.k;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  double worst = 0.0;
  for (int s = 0; s < states; ++s) {
    Eigen::VectorXd x(4 * k), tau_m(k), tau_ext(k), dx_a(4 * k), dx_b(4 * k);
    for (int i = 0; i < 4 * k; ++i) x[i] = u(rng);
    for (int i = 0; i < k; ++i) tau_m[i] = 5.0 * u(rng), tau_ext[i] = u(rng);
    flexible_joint_derivative(model, a, x, tau_m, tau_ext, dx_a);
    flexible_joint_derivative(model, b, x, tau_m, tau_ext, dx_b);
    worst = std::max(worst, rel_err(dx_a, dx_b));
  }
  return worst;
}

}  // namespace psmc::test
