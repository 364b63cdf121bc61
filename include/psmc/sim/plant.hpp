#pragma once
// The simulated plant: the flexible-joint manipulator of spec §1 (eq. 3–5) with state
// x = [q; θ; q̇; θ̇] (4k), advanced over one controller sample with τ_m held (zero-order
// hold), by fixed-step RK4 (the default) or error-controlled Dormand–Prince (the reference).
#include <Eigen/Core>
#include <functional>

#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/integrators.hpp"

namespace psmc {

enum class Integrator { rk4, dopri5 };

struct IntegratorOptions {
  Integrator method = Integrator::rk4;
  int substeps = 2;        ///< RK4 steps per controller sample (h = T / substeps)
  double abs_tol = 1e-11;  ///< dopri5 absolute tolerance (per state component)
  double rel_tol = 1e-11;  ///< dopri5 relative tolerance
};

/// External joint torque τ_ext(t, x) of eq. (3) [k], e.g. a contact or a push; x is the
/// plant state [4k]. Called at every integrator stage; must not allocate for RK4 runs to
/// stay allocation-free.
using ExternalTorque = std::function<void(double t, const VecRef& x, Eigen::Ref<Eigen::VectorXd> tau_ext)>;

class Plant {
 public:
  /// Keeps a reference to model (it must outlive the plant); allocates every buffer.
  explicit Plant(const Model& model, const IntegratorOptions& opt = {});

  int k() const { return model_->k; }
  int state_size() const { return 4 * model_->k; }
  const Model& model() const { return *model_; }
  const IntegratorOptions& options() const { return opt_; }
  Data& data() { return data_; }

  /// Sets τ_ext(t, x) (empty function: τ_ext = 0, the paper's case).
  void set_external_torque(ExternalTorque f) { tau_ext_fn_ = std::move(f); }

  /// dx = [q̇; θ̇; q̈; θ̈] from eq. (3)–(5) with τ_ext(t, x). x, dx [4k]; tau_m [k]. No allocation.
  void derivative(double t, const VecRef& x, const VecRef& tau_m, Eigen::Ref<Eigen::VectorXd> dx);

  /// Advances x [4k] from t0 to t0 + T with τ_m [k] held constant (ZOH). RK4: substeps equal
  /// steps, no allocation; dopri5: adaptive steps ending exactly at t0 + T.
  void advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x);

  /// Transmission torque of the state x: K_t φ + D_t φ̇ (eq. 5) into out [k].
  void transmission(const VecRef& x, Eigen::Ref<Eigen::VectorXd> out) const;

  detail::Rk4& rk4() { return rk4_; }
  detail::Dopri5& dopri5() { return dopri5_; }

 private:
  const Model* model_;
  IntegratorOptions opt_;
  Data data_;
  ExternalTorque tau_ext_fn_;
  Eigen::VectorXd tau_ext_;   ///< [k] τ_ext at the current stage
  Eigen::VectorXd tau_hold_;  ///< [k] the held τ_m of the current interval
  detail::Rk4 rk4_;
  detail::Dopri5 dopri5_;
};

}  // namespace psmc
