// The flexible-joint model, eq. (3)–(5).
#include "psmc/dynamics/flexible_joint.hpp"

namespace psmc {

void transmission_torque(const Model& model, const VecRef& q, const VecRef& theta, const VecRef& dq,
                         const VecRef& dtheta, Eigen::Ref<Eigen::VectorXd> out) {
  // τ_t = K_t φ + D_t φ̇   (eq. 5)
  out.array() = model.K_t.array() * (theta - q).array() + model.D_t.array() * (dtheta - dq).array();
}

void flexible_joint_accelerations(const Model& model, Data& data, const VecRef& q, const VecRef& theta,
                                  const VecRef& dq, const VecRef& dtheta, const VecRef& tau_m,
                                  const VecRef& tau_ext) {
  transmission_torque(model, q, theta, dq, dtheta, data.tau_t);
  // link side (eq. 3): M q̈ = τ_t + τ_ext − c − g; ddtheta is a free buffer here
  data.ddtheta = data.tau_t + tau_ext;
  forward_dynamics(model, data, q, dq, data.ddtheta);
  // motor side (eq. 4): B θ̈ = τ_m − D_m θ̇ − τ_t
  data.ddtheta.array() = (tau_m.array() - model.D_m.array() * dtheta.array() - data.tau_t.array()) / model.B.array();
}

void flexible_joint_derivative(const Model& model, Data& data, const VecRef& x, const VecRef& tau_m,
                               const VecRef& tau_ext, Eigen::Ref<Eigen::VectorXd> dx) {
  const int k = model.k;
  flexible_joint_accelerations(model, data, x.segment(0, k), x.segment(k, k), x.segment(2 * k, k),
                               x.segment(3 * k, k), tau_m, tau_ext);
  // dx = [q̇; θ̇; q̈; θ̈]
  dx.segment(0, 2 * k) = x.segment(2 * k, 2 * k);
  dx.segment(2 * k, k) = data.ddq;
  dx.segment(3 * k, k) = data.ddtheta;
}

double flexible_joint_energy(const Model& model, Data& data, const VecRef& x) {
  const int k = model.k;
  const auto q = x.segment(0, k), theta = x.segment(k, k), dq = x.segment(2 * k, k), dtheta = x.segment(3 * k, k);
  // ½q̇ᵀMq̇ + ½θ̇ᵀBθ̇ + U(q) + ½φᵀK_tφ
  const double T_links = kinetic_energy(model, data, q, dq);
  const double T_motors = 0.5 * (model.B.array() * dtheta.array().square()).sum();
  const double U_spring = 0.5 * (model.K_t.array() * (theta - q).array().square()).sum();
  return T_links + T_motors + potential_energy(model, data, q) + U_spring;
}

}  // namespace psmc
