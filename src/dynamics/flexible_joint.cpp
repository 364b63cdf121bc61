// The flexible-joint model, eq. (3)–(5).
#include "psmc/dynamics/flexible_joint.hpp"

#include <cmath>

namespace psmc {

void transmission_torque(const Model& model, const VecRef& q, const VecRef& theta, const VecRef& dq,
                         const VecRef& dtheta, VecMut out) {
  // τ_t = K_t φ + D_t φ̇   (eq. 5), joint by joint
  for (int i = 0; i < model.k; ++i) out[i] = transmission_torque(model, i, q[i], theta[i], dq[i], dtheta[i]);
}

const Eigen::VectorXd& static_motor_position(const Model& model, Data& data, const VecRef& q,
                                             VecMut theta) {
  // θ = q + K_t⁻¹ g(q)
  const Eigen::VectorXd& g = gravity(model, data, q);
  theta.array() = q.array() + g.array() / model.K_t.array();
  return g;
}

void flexible_joint_accelerations(const Model& model, Data& data, const VecRef& q, const VecRef& theta,
                                  const VecRef& dq, const VecRef& dtheta, const VecRef& tau_m,
                                  const VecRef& tau_ext) {
  const int k = model.k;
  // τ_t (eq. 5), and the link-side torque τ_t + τ_ext into ddtheta (a free buffer here);
  // element loops: for k ≈ 4, Eigen's expressions on Ref<> cost more in set-up than in flops
  for (int i = 0; i < k; ++i) {
    data.tau_t[i] = transmission_torque(model, i, q[i], theta[i], dq[i], dtheta[i]);
    data.ddtheta[i] = data.tau_t[i] + tau_ext[i];
  }
  // link side (eq. 3): M q̈ = τ_t + τ_ext − c − g
  forward_dynamics(model, data, q, dq, data.ddtheta);
  // motor side (eq. 4): B θ̈ = τ_m − D_m θ̇ − τ_t
  for (int i = 0; i < k; ++i)
    data.ddtheta[i] = (tau_m[i] - model.D_m[i] * dtheta[i] - data.tau_t[i]) / model.B[i];
}

void flexible_joint_derivative(const Model& model, Data& data, const VecRef& x, const VecRef& tau_m,
                               const VecRef& tau_ext, VecMut dx) {
  const int k = model.k;
  flexible_joint_accelerations(model, data, x.segment(0, k), x.segment(k, k), x.segment(2 * k, k),
                               x.segment(3 * k, k), tau_m, tau_ext);
  // dx = [q̇; θ̇; q̈; θ̈]
  for (int i = 0; i < k; ++i) {
    dx[i] = x[2 * k + i];
    dx[k + i] = x[3 * k + i];
    dx[2 * k + i] = data.ddq[i];
    dx[3 * k + i] = data.ddtheta[i];
  }
}

MotorTorqueRange motor_torque_range(const Model& model, int i, double dtheta) {
  const double tau_max = model.tau_m_max.size() ? model.tau_m_max[i] : INFINITY;
  const double w_max = model.dtheta_max.size() ? model.dtheta_max[i] : INFINITY;
  const double w = std::abs(dtheta);
  // motoring-direction fraction of tau_max: 1 up to the knee, linear to 0 at the no-load speed
  double f = 1.0;
  if (std::isfinite(w_max) && model.dtheta_knee.size()) {
    const double knee = model.dtheta_knee[i];
    if (w >= w_max) f = 0.0;
    else if (w > knee) f = (w_max - w) / (w_max - knee);
  }
  const double motoring = f >= 1.0 ? tau_max : (f <= 0.0 ? 0.0 : f * tau_max);
  if (dtheta > 0.0) return {-tau_max, motoring};
  if (dtheta < 0.0) return {-motoring, tau_max};
  return {-tau_max, tau_max};
}

bool has_motor_limits(const Model& model) {
  for (const Eigen::VectorXd* v : {&model.tau_m_max, &model.dtheta_max})
    for (Eigen::Index i = 0; i < v->size(); ++i)
      if (std::isfinite((*v)[i])) return true;
  return false;
}

int apply_motor_limits(const Model& model, const VecRef& dtheta, const VecRef& tau_cmd, VecMut tau_applied) {
  int clamped = 0;
  for (int i = 0; i < model.k; ++i) {
    const MotorTorqueRange r = motor_torque_range(model, i, dtheta[i]);
    const double t = tau_cmd[i];
    // inside the range the value passes unchanged (bit for bit); NaN passes too
    const bool above = t > r.hi, below = t < r.lo;
    clamped += above || below;
    tau_applied[i] = above ? r.hi : (below ? r.lo : t);
  }
  return clamped;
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
