#pragma once
// Small models built in code, shared by the tests.
#include <Eigen/Core>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/model/model.hpp"

namespace psmc::test {

/// One link about z with gravity off: g(q) = 0, M = 0.05 constant, so q̄ = θ and the flexible
/// joint is the linear system
///   M q̈ = K(θ − q) + D(θ̇ − q̇),  B θ̈ = τ_m − D_m θ̇ − K(θ − q) − D(θ̇ − q̇)
/// with K = 100, D = 0.5, B = 0.2, D_m = 0.3 (Γ = 10, range ±3.14). Validated.
inline Model linear_sea() {
  Model m;
  m.name = "linear_sea";
  m.source = "linear_sea (test model)";
  m.k = 1;
  Link l;
  l.joint_name = "j";
  l.body_name = "b";
  l.mass = 1.0;
  l.inertia = Eigen::Vector3d(0.05, 0.05, 0.05).asDiagonal();
  m.links = {l};
  m.gravity.setZero();
  m.K_t = Eigen::VectorXd::Constant(1, 100.0);
  m.D_t = Eigen::VectorXd::Constant(1, 0.5);
  m.B = Eigen::VectorXd::Constant(1, 0.2);
  m.D_m = Eigen::VectorXd::Constant(1, 0.3);
  m.Gamma = Eigen::VectorXd::Constant(1, 10.0);
  m.q_min = Eigen::VectorXd::Constant(1, -3.14);
  m.q_max = Eigen::VectorXd::Constant(1, 3.14);
  require_valid_model(m);
  return m;
}

}  // namespace psmc::test
