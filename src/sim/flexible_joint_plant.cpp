// Our own integration of eq. (3)–(5) with zero-order hold on τ_m (docs/method.md §6).
#include "psmc/sim/flexible_joint_plant.hpp"

#include "psmc/dynamics/flexible_joint.hpp"

namespace psmc {

FlexibleJointPlant::FlexibleJointPlant(const Model& model, const IntegratorOptions& opt)
    : Plant(model, opt), data_(model), tau_ext_(Eigen::VectorXd::Zero(model.k)),
      tau_hold_(Eigen::VectorXd::Zero(model.k)), tau_applied_(Eigen::VectorXd::Zero(model.k)),
      limited_(has_motor_limits(model)) {
  rk4_.resize(4 * model.k);
  dopri5_.abs_tol = opt.abs_tol;
  dopri5_.rel_tol = opt.rel_tol;
}

void FlexibleJointPlant::derivative(double t, const VecRef& x, const VecRef& tau_m, VecMut dx) {
  // τ_ext(t, x), 0 without a hook
  external_torque(t, x, tau_ext_);
  if (!limited_) return flexible_joint_derivative(model(), data_, x, tau_m, tau_ext_, dx);
  // the actuator delivers τ_m within its torque–speed envelope at this stage's θ̇
  apply_motor_limits(model(), x.segment(3 * k(), k()), tau_m, tau_applied_);
  flexible_joint_derivative(model(), data_, x, tau_applied_, tau_ext_, dx);
}

void FlexibleJointPlant::advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x) {
  tau_hold_ = tau_m;
  auto f = [this](double t, const detail::ConstVec& y, detail::MutVec dy) { derivative(t, y, tau_hold_, dy); };
  if (options().method == Integrator::rk4) rk4_.interval(f, t0, T, substeps(T), x);
  else dopri5_.interval(f, t0, T, x);
}

}  // namespace psmc
