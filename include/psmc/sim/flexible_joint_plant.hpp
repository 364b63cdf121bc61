#pragma once
// Our own integration of the plant eq. (3)–(5) (docs/simulator.md): fixed-step RK4 with
// `substeps` equal steps per sample (the default), or error-controlled Dormand–Prince 5(4)
// integrating each sample interval to its end exactly (the reference).
#include <Eigen/Core>

#include "psmc/fwd.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/integrators.hpp"
#include "psmc/sim/plant.hpp"

namespace psmc {

class FlexibleJointPlant final : public Plant {
 public:
  /// Keeps a reference to model (it must outlive the plant); allocates every buffer.
  explicit FlexibleJointPlant(const Model& model, const IntegratorOptions& opt = {});

  /// eq. (3)–(5) by flexible_joint_derivative with τ_ext(t, x) and τ_m limited to what the
  /// actuator delivers at the stage's θ̇ (apply_motor_limits). No allocation.
  void derivative(double t, const VecRef& x, const VecRef& tau_m, VecMut dx) override;
  /// RK4: substeps(T) equal steps, no allocation; dopri5: adaptive steps ending exactly at t0 + T
  /// (the step size carries over between samples).
  void advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x) override;
  long integrator_steps() const override { return dopri5_.steps; }

  Data& data() { return data_; }

 private:
  Data data_;
  Eigen::VectorXd tau_ext_;   ///< [k] τ_ext at the current stage
  Eigen::VectorXd tau_hold_;  ///< [k] the held τ_m of the current interval
  Eigen::VectorXd tau_applied_;  ///< [k] τ_m after the actuator limits at the current stage
  bool limited_;              ///< the model has actuator limits (has_motor_limits)
  detail::Rk4 rk4_;
  detail::Dopri5 dopri5_;
};

}  // namespace psmc
