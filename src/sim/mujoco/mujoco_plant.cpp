// The plant of docs/method.md §1 integrated by MuJoCo (docs/mujoco.md, "The MuJoCo plant").
#include "psmc/sim/mujoco/mujoco_plant.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/errors.hpp"

namespace psmc {

namespace {

// The plant whose advance() is running on this thread (null otherwise).
thread_local MujocoPlant* t_active = nullptr;
// The passive callback that was installed before ours (chained, normally null).
mjfGeneric g_previous_passive = nullptr;

// MuJoCo's passive-force callback: τ_ext of the active plant, at every stage of every step.
void passive_callback(const mjModel* m, mjData* d) {
  if (g_previous_passive) g_previous_passive(m, d);
  if (t_active && t_active->handle().data == d) t_active->apply_external_torque();
}

// Installs passive_callback once per process (chaining whatever was there).
void install_passive_callback() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_previous_passive = mjcb_passive;
    mjcb_passive = passive_callback;
  });
}

// MuJoCo's count of bad qpos, qvel, qacc and ctrl so far (it resets or zeroes them and goes on).
int bad_state_warnings(const mjData* d) {
  return d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number + d->warning[mjWARN_BADQACC].number +
         d->warning[mjWARN_BADCTRL].number;
}

// Sets t_active for the duration of one advance(), also on exceptions.
struct ActiveGuard {
  MujocoPlant* previous;
  explicit ActiveGuard(MujocoPlant* p) : previous(t_active) { t_active = p; }
  ~ActiveGuard() { t_active = previous; }
  ActiveGuard(const ActiveGuard&) = delete;
  ActiveGuard& operator=(const ActiveGuard&) = delete;
};

// The MuJoCo plant steps with MuJoCo's integrator; our options only choose the sub-steps.
const IntegratorOptions& checked(const IntegratorOptions& opt) {
  if (opt.substeps < 0) throw InputError("", "substeps", "must be >= 1");
  if (opt.method != Integrator::rk4)
    throw InputError("", "integrator", "the MuJoCo plant steps with MuJoCo's integrator at T / substeps; use rk4");
  return opt;
}

}  // namespace

MujocoPlant::MujocoPlant(const Model& model, const IntegratorOptions& opt, const sim::MjcfOptions& mjcf)
    : Plant(model, checked(opt)), mj_(model, mjcf), x_stage_(Eigen::VectorXd::Zero(4 * model.k)),
      tau_ext_(Eigen::VectorXd::Zero(model.k)), acc_(Eigen::VectorXd::Zero(2 * model.k)),
      tau_hold_(Eigen::VectorXd::Zero(model.k)), tau_applied_(Eigen::VectorXd::Zero(model.k)),
      derated_(model.dtheta_max.size() && model.dtheta_max.array().isFinite().any()) {
  install_passive_callback();
}

void MujocoPlant::apply_external_torque() {
  if ((!has_external_torque() && !derated_) || hook_error_) return;
  mj_.get_state(x_stage_);
  const Model& m = model();
  const int k = m.k;
  if (derated_) {
    // MuJoCo applies clamp(τ_m, ±motor_torque_limit); the derating at this θ̇ adds the rest
    apply_motor_limits(m, x_stage_.segment(3 * k, k), tau_hold_, tau_applied_);
    for (int i = 0; i < k; ++i) {
      const double lim = m.tau_m_max.size() ? m.tau_m_max[i] : INFINITY;
      const double flat = std::isfinite(lim) ? std::clamp(tau_hold_[i], -lim, lim) : tau_hold_[i];
      mj_.data->qfrc_passive[mj_.index.theta_dof[i]] += tau_applied_[i] - flat;
    }
  }
  if (!has_external_torque()) return;
  try {
    external_torque(mj_.data->time, x_stage_, tau_ext_);
  } catch (...) {
    // exceptions must not cross MuJoCo's C frames: keep it for the caller
    hook_error_ = std::current_exception();
    return;
  }
  for (int i = 0; i < k; ++i) mj_.data->qfrc_passive[mj_.index.q_dof[i]] += tau_ext_[i];
}

template <class F>
void MujocoPlant::with_hook(F&& f) {
  {
    ActiveGuard guard(this);
    f();
  }
  if (hook_error_) {
    const std::exception_ptr e = hook_error_;
    hook_error_ = nullptr;
    std::rethrow_exception(e);
  }
}

void MujocoPlant::derivative(double t, const VecRef& x, const VecRef& tau_m, VecMut dx) {
  const int k = model().k;
  mj_.set_state(x);
  mj_.set_ctrl(tau_m);
  tau_hold_ = tau_m;
  mj_.data->time = t;
  with_hook([this] { mj_forward(mj_.model, mj_.data); });
  // dx = [q̇; θ̇; q̈; θ̈]
  mj_.get_accelerations(acc_);
  dx.head(2 * k) = x.tail(2 * k);
  dx.tail(2 * k) = acc_;
}

void MujocoPlant::advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x) {
  mjModel* m = mj_.model;
  mjData* d = mj_.data;
  const int n = substeps(T);
  m->opt.timestep = T / n;
  mj_.set_state(x);
  mj_.set_ctrl(tau_m);
  tau_hold_ = tau_m;
  d->time = t0;
  // MuJoCo resets mjData when a state goes bad (and zeroes a bad ctrl); its warning counters tell us
  const int bad0 = bad_state_warnings(d);
  with_hook([m, d, n] {
    for (int s = 0; s < n; ++s) mj_step(m, d);
  });
  const int bad1 = bad_state_warnings(d);
  if (bad1 != bad0) {
    x.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  mj_.get_state(x);
}

}  // namespace psmc
