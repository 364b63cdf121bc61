#pragma once
// The flexible-joint manipulator, eq. (3)–(5):
//   M(q) q̈ + c(q, q̇) + g(q) = τ_t + τ_ext
//   B θ̈ + D_m θ̇ + τ_t = τ_m
//   τ_t = K_t φ + D_t φ̇,   φ = θ − q
#include <Eigen/Core>

#include "psmc/fwd.hpp"
#include "psmc/dynamics/rigid_body.hpp"

namespace psmc {

/// State of the plant, x = [q, θ, q̇, θ̇] (4k); blocks addressed by the helpers below.
struct FlexState {
  Eigen::VectorXd q, theta, dq, dtheta;  ///< [k] each
  explicit FlexState(int k = 0) : q(Eigen::VectorXd::Zero(k)), theta(Eigen::VectorXd::Zero(k)),
                                  dq(Eigen::VectorXd::Zero(k)), dtheta(Eigen::VectorXd::Zero(k)) {}
};

/// Transmission torque of joint i, τ_t,i = K_t,i (θ_i − q_i) + D_t,i (θ̇_i − q̇_i)   (eq. 5).
inline double transmission_torque(const Model& model, int i, double q, double theta, double dq, double dtheta) {
  return model.K_t[i] * (theta - q) + model.D_t[i] * (dtheta - dq);
}

/// Transmission torque τ_t = K_t (θ − q) + D_t (θ̇ − q̇)   (eq. 5), into out [k]. No allocation.
void transmission_torque(const Model& model, const VecRef& q, const VecRef& theta, const VecRef& dq,
                         const VecRef& dtheta, VecMut out);

/// The motor torque range [lo, hi] joint i's actuator can deliver at motor speed θ̇ [rad/s]
/// (docs/model.md, "Actuator limits"): ±tau_m_max, and in the motoring direction (τ_m of the
/// sign of θ̇) the linear torque–speed derating tau_m_max (dtheta_max − |θ̇|)/(dtheta_max −
/// dtheta_knee) above the knee, 0 beyond the no-load speed; braking keeps the full tau_m_max.
/// Unlimited (±∞) for a model without limits.
struct MotorTorqueRange {
  double lo, hi;  ///< [N m]
};
MotorTorqueRange motor_torque_range(const Model& model, int i, double dtheta);

/// True when the model limits τ_m anywhere (a finite motor_torque_limit or motor_speed_limit).
bool has_motor_limits(const Model& model);

/// The applied motor torque: τ_cmd [k] clamped to motor_torque_range(θ̇_i) per joint, into
/// tau_applied [k] (may alias tau_cmd); a value inside the range passes bit for bit. Returns the
/// number of joints clamped. No allocation.
int apply_motor_limits(const Model& model, const VecRef& dtheta, const VecRef& tau_cmd, VecMut tau_applied);

/// The motor position that holds the link at q at rest, θ = q + K_t⁻¹ g(q) (eq. 6 with q̄ = q),
/// into theta [k]; g(q) is left in data.g and returned. q [k]. No allocation.
const Eigen::VectorXd& static_motor_position(const Model& model, Data& data, const VecRef& q,
                                             VecMut theta);

/// Accelerations of the flexible-joint model (eq. 3–5) into data.ddq, data.ddtheta
/// (data.tau_t holds τ_t). tau_ext [k] is the external joint torque (0 in the paper).
void flexible_joint_accelerations(const Model& model, Data& data, const VecRef& q, const VecRef& theta,
                                  const VecRef& dq, const VecRef& dtheta, const VecRef& tau_m,
                                  const VecRef& tau_ext);

/// State derivative for x = [q; θ; q̇; θ̇] (4k): dx = [q̇; θ̇; q̈; θ̈].
void flexible_joint_derivative(const Model& model, Data& data, const VecRef& x, const VecRef& tau_m,
                               const VecRef& tau_ext, VecMut dx);

/// Total mechanical energy: ½q̇ᵀMq̇ + ½θ̇ᵀBθ̇ + U(q) + ½φᵀK_tφ [J].
double flexible_joint_energy(const Model& model, Data& data, const VecRef& x);

}  // namespace psmc
