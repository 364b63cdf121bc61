#pragma once
// The simulated plant: the flexible-joint manipulator of docs/method.md §1 (eq. 3–5) with state
// x = [q; θ; q̇; θ̇] (4k), advanced over one controller sample with τ_m held (zero-order
// hold), by fixed-step RK4 (the default) or error-controlled Dormand–Prince (the reference).
#include <Eigen/Core>
#include <functional>

#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/integrators.hpp"

namespace psmc {

enum class Integrator { rk4, dopri5 };

struct IntegratorOptions {
  Integrator method = Integrator::rk4;
  /// RK4 steps per controller sample (h = T / substeps); 0 (the default): chosen from the
  /// model's fastest mode by auto_substeps(model, T) (resolve_integrator, docs/simulator.md).
  int substeps = 0;
  bool substeps_auto = false;  ///< set by resolve_integrator when it chose substeps
  double abs_tol = 1e-11;  ///< dopri5 absolute tolerance (per state component)
  double rel_tol = 1e-11;  ///< dopri5 relative tolerance
};

/// Largest |Im s| h of the default RK4 step h = T / substeps over the plant's modes s
/// (FastestMode::frequency): RK4's error per step on an oscillation is ≈ (|s| h)^5 / 120
/// of its amplitude and accumulates over the lightly damped mode's many periods; 0.1 keeps the
/// link positions within 1e-6 rad of a tight dopri5 run (tests/test_robots.cpp,
/// docs/simulator.md) and gives compact4 (|Im s| ≈ 103 rad/s) the 2 sub-steps it had at 1 ms.
inline constexpr double kRk4MaxFrequencyStep = 0.1;
/// Largest |s| h over every mode (FastestMode::rate), real decay rates included: RK4 is
/// stable to |s| h ≈ 2.8; 1 keeps a factor 2.8 from that, and the error of a mode that decays
/// within a few steps does not accumulate.
inline constexpr double kRk4MaxRateStep = 1.0;

/// Default RK4 sub-steps per sample of period T [s]:
///   max(1, ceil(ω T / kRk4MaxFrequencyStep), ceil(r T / kRk4MaxRateStep)),
/// ω and r the frequency and rate of find_fastest_mode(model).
int auto_substeps(const Model& model, double T);

/// opt with substeps = auto_substeps(model, T) and substeps_auto = true when opt.substeps is 0;
/// opt unchanged otherwise (an explicit `substeps:` is kept) or when T is not > 0.
IntegratorOptions resolve_integrator(const Model& model, double T, IntegratorOptions opt);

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
  /// steps (substeps 0: substeps(T)), no allocation; dopri5: adaptive steps ending exactly at t0 + T.
  void advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x);

  /// RK4 steps per sample of period T: options().substeps, or auto_substeps(model, T) when it is 0.
  int substeps(double T) const;

  /// Transmission torque of the state x: K_t φ + D_t φ̇ (eq. 5) into out [k].
  void transmission(const VecRef& x, Eigen::Ref<Eigen::VectorXd> out) const;

  detail::Rk4& rk4() { return rk4_; }
  detail::Dopri5& dopri5() { return dopri5_; }

 private:
  const Model* model_;
  IntegratorOptions opt_;
  FastestMode fastest_;      ///< the model's fastest modes (for substeps 0)
  Data data_;
  ExternalTorque tau_ext_fn_;
  Eigen::VectorXd tau_ext_;   ///< [k] τ_ext at the current stage
  Eigen::VectorXd tau_hold_;  ///< [k] the held τ_m of the current interval
  detail::Rk4 rk4_;
  detail::Dopri5 dopri5_;
};

}  // namespace psmc
