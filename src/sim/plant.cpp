// The simulated plant (spec §1) with zero-order hold on τ_m (spec §6).
#include "psmc/sim/plant.hpp"

namespace psmc {

Plant::Plant(const Model& model, const IntegratorOptions& opt)
    : model_(&model), opt_(opt), data_(model), tau_ext_(Eigen::VectorXd::Zero(model.k)),
      tau_hold_(Eigen::VectorXd::Zero(model.k)) {
  rk4_.resize(4 * model.k);
  dopri5_.abs_tol = opt.abs_tol;
  dopri5_.rel_tol = opt.rel_tol;
}

void Plant::derivative(double t, const VecRef& x, const VecRef& tau_m, Eigen::Ref<Eigen::VectorXd> dx) {
  // τ_ext(t, x), 0 without a hook
  if (tau_ext_fn_) tau_ext_fn_(t, x, tau_ext_);
  else tau_ext_.setZero();
  flexible_joint_derivative(*model_, data_, x, tau_m, tau_ext_, dx);
}

void Plant::advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x) {
  tau_hold_ = tau_m;
  auto f = [this](double t, const detail::ConstVec& y, detail::MutVec dy) { derivative(t, y, tau_hold_, dy); };
  if (opt_.method == Integrator::rk4) rk4_.interval(f, t0, T, opt_.substeps, x);
  else dopri5_.interval(f, t0, T, x);
}

void Plant::transmission(const VecRef& x, Eigen::Ref<Eigen::VectorXd> out) const {
  const int k = model_->k;
  transmission_torque(*model_, x.segment(0, k), x.segment(k, k), x.segment(2 * k, k), x.segment(3 * k, k), out);
}

}  // namespace psmc
