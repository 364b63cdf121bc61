#pragma once
// The plant of docs/method.md §1 (eq. 3–5) integrated by MuJoCo 2.2.2 instead of our own dynamics: the
// independent check of the simulator (docs/mujoco.md, "The MuJoCo plant"). An implementation of
// psmc::Plant (sim/plant.hpp): state x = [q; θ; q̇; θ̇] (4k), advance over one sample with τ_m
// held (ZOH), the derivative from mj_forward, an external joint torque hook τ_ext(t, x).
#include <Eigen/Core>
#include <exception>

#include "psmc/fwd.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"
#include "psmc/sim/plant.hpp"

namespace psmc {

/// MuJoCo's integration of eq. (3)–(5): the model of sim::mjcf_from_model, substeps(T) calls of
/// mj_step per controller sample (timestep T / substeps(T), MuJoCo's RK4 unless the MJCF options
/// say otherwise), ctrl = τ_m held over the sample.
///
/// τ_ext(t, x) is evaluated at every integrator stage, like in FlexibleJointPlant: a MuJoCo passive
/// force callback (mjcb_passive) adds it to qfrc_passive of the link dofs, with the stage's time
/// and state. The callback is process-wide but dispatches through a thread_local pointer to the
/// plant being advanced, so plants on different threads do not interfere, and MuJoCo models
/// that are not being advanced by a MujocoPlant see no change.
class MujocoPlant final : public Plant {
 public:
  /// Compiles the MJCF of `model` (kept by reference: it must outlive the plant) with `mjcf`
  /// (its timestep is replaced by T / substeps(T) at every advance). Throws InputError for an
  /// explicit substeps < 1 or a method other than RK4, psmc::Error if MuJoCo rejects the model.
  MujocoPlant(const Model& model, const IntegratorOptions& opt = {}, const sim::MjcfOptions& mjcf = {});

  /// The compiled MuJoCo model and data (for inspection; the plant overwrites qpos, qvel,
  /// ctrl and time at every call).
  sim::MjModelHandle& handle() { return mj_; }

  /// [q̇; θ̇; q̈; θ̈] from mj_forward at (t, x) with ctrl = τ_m and τ_ext(t, x). No heap allocation.
  void derivative(double t, const VecRef& x, const VecRef& tau_m, VecMut dx) override;

  /// qpos/qvel ← x, ctrl ← τ_m, time ← t0, substeps(T) calls of mj_step of T / substeps(T),
  /// x ← qpos/qvel. If MuJoCo reports a bad qpos, qvel or qacc (it then resets its state and
  /// goes on) or a bad ctrl (|τ_m| > 1e10 or NaN: it zeroes it), x is set to NaN instead.
  /// No heap allocation.
  void advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x) override;

  /// Called by the MuJoCo passive callback at each stage: adds τ_ext(d->time, x_stage) to
  /// qfrc_passive of the link dofs and, for a motor with a speed limit, the torque–speed
  /// derating (apply_motor_limits at the stage's θ̇ minus MuJoCo's ctrlrange clamp) to its θ
  /// dof. Internal.
  void apply_external_torque();

 private:
  /// Runs f with this plant active for the passive callback; rethrows a hook's exception.
  template <class F>
  void with_hook(F&& f);

  sim::MjModelHandle mj_;
  Eigen::VectorXd x_stage_;  ///< [4k] state at the current stage (callback)
  Eigen::VectorXd tau_ext_;  ///< [k] τ_ext at the current stage
  Eigen::VectorXd acc_;      ///< [2k] [q̈; θ̈] of derivative()
  Eigen::VectorXd tau_hold_;     ///< [k] the commanded τ_m of the current call
  Eigen::VectorXd tau_applied_;  ///< [k] τ_m after the actuator limits at the current stage
  bool derated_;             ///< some motor has a finite motor_speed_limit
  std::exception_ptr hook_error_;
};

}  // namespace psmc
