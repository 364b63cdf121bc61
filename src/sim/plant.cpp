// The simulated plant (docs/method.md §1) with zero-order hold on τ_m (docs/method.md §6).
#include "psmc/sim/plant.hpp"

#include <algorithm>
#include <cmath>

namespace psmc {

namespace {

// The model's fastest modes (64 poses, once per plant or per choice of sub-steps).
FastestMode fastest_modes(const Model& model) { return find_fastest_mode(model); }

int substeps_for(const FastestMode& f, double T) {
  // the stricter of the oscillation and the decay-rate bounds, at least 1; a non-finite value
  // (an invalid model) leaves the choice to validation
  const double m = std::max(std::ceil(f.frequency * T / kRk4MaxFrequencyStep), std::ceil(f.rate * T / kRk4MaxRateStep));
  if (!std::isfinite(m) || m < 1.0) return 1;
  return m > 1e6 ? 1000000 : static_cast<int>(m);
}

}  // namespace

int auto_substeps(const Model& model, double T) { return substeps_for(fastest_modes(model), T); }

IntegratorOptions resolve_integrator(const Model& model, double T, IntegratorOptions opt) {
  if (opt.substeps != 0 || !(T > 0.0) || !std::isfinite(T)) return opt;
  opt.substeps = auto_substeps(model, T);
  opt.substeps_auto = true;
  return opt;
}

Plant::Plant(const Model& model, const IntegratorOptions& opt)
    : model_(&model), opt_(opt), fastest_(opt.substeps == 0 ? fastest_modes(model) : FastestMode{}), data_(model),
      tau_ext_(Eigen::VectorXd::Zero(model.k)), tau_hold_(Eigen::VectorXd::Zero(model.k)) {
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
  if (opt_.method == Integrator::rk4) rk4_.interval(f, t0, T, substeps(T), x);
  else dopri5_.interval(f, t0, T, x);
}

int Plant::substeps(double T) const { return opt_.substeps > 0 ? opt_.substeps : substeps_for(fastest_, T); }

void Plant::transmission(const VecRef& x, Eigen::Ref<Eigen::VectorXd> out) const {
  const int k = model_->k;
  transmission_torque(*model_, x.segment(0, k), x.segment(k, k), x.segment(2 * k, k), x.segment(3 * k, k), out);
}

}  // namespace psmc
