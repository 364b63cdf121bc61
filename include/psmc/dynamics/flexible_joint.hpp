#pragma once
// The flexible-joint manipulator, eq. (3)–(5):
//   M(q) q̈ + c(q, q̇) + g(q) = τ_t + τ_ext
//   B θ̈ + D_m θ̇ + τ_t = τ_m
//   τ_t = K_t φ + D_t φ̇,   φ = θ − q
#include <Eigen/Core>

#include "psmc/dynamics/rigid_body.hpp"

namespace psmc {

/// State of the plant, x = [q, θ, q̇, θ̇] (4k); blocks addressed by the helpers below.
struct FlexState {
  Eigen::VectorXd q, theta, dq, dtheta;  ///< [k] each
  explicit FlexState(int k = 0) : q(Eigen::VectorXd::Zero(k)), theta(Eigen::VectorXd::Zero(k)),
                                  dq(Eigen::VectorXd::Zero(k)), dtheta(Eigen::VectorXd::Zero(k)) {}
};

/// Transmission torque τ_t = K_t (θ − q) + D_t (θ̇ − q̇)   (eq. 5), into out [k].
void transmission_torque(const Model& model, const VecRef& q, const VecRef& theta, const VecRef& dq,
                         const VecRef& dtheta, Eigen::Ref<Eigen::VectorXd> out);

/// Accelerations of the flexible-joint model (eq. 3–5) into data.ddq, data.ddtheta
/// (data.tau_t holds τ_t). tau_ext [k] is the external joint torque (0 in the paper).
void flexible_joint_accelerations(const Model& model, Data& data, const VecRef& q, const VecRef& theta,
                                  const VecRef& dq, const VecRef& dtheta, const VecRef& tau_m,
                                  const VecRef& tau_ext);

/// State derivative for x = [q; θ; q̇; θ̇] (4k): dx = [q̇; θ̇; q̈; θ̈].
void flexible_joint_derivative(const Model& model, Data& data, const VecRef& x, const VecRef& tau_m,
                               const VecRef& tau_ext, Eigen::Ref<Eigen::VectorXd> dx);

/// Total mechanical energy: ½q̇ᵀMq̇ + ½θ̇ᵀBθ̇ + U(q) + ½φᵀK_tφ [J].
double flexible_joint_energy(const Model& model, Data& data, const VecRef& x);

}  // namespace psmc
