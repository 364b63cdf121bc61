#pragma once
// The plant of docs/method.md §1 (eq. 3–5) integrated by MuJoCo 2.2.2 instead of our own dynamics: the
// independent check of the simulator (docs/mujoco.md, "The MuJoCo plant"). Same interface as
// psmc::Plant for the discrete loop: state x = [q; θ; q̇; θ̇] (4k), advance over one sample with
// τ_m held (ZOH), an external joint torque hook τ_ext(t, x).
#include <Eigen/Core>
#include <exception>

#include "psmc/model/model.hpp"
#include "psmc/sim/mujoco_model.hpp"
#include "psmc/sim/plant.hpp"

namespace psmc {

/// MuJoCo's integration of eq. (3)–(5): the model of sim::mjcf_from_model, `substeps` calls of
/// mj_step per controller sample (timestep T / substeps, MuJoCo's RK4 unless the MJCF options
/// say otherwise), ctrl = τ_m held over the sample.
///
/// τ_ext(t, x) is evaluated at every integrator stage, like in psmc::Plant: a MuJoCo passive
/// force callback (mjcb_passive) adds it to qfrc_passive of the link dofs, with the stage's time
/// and state. The callback is process-wide but dispatches through a thread_local pointer to the
/// plant being advanced, so plants on different threads do not interfere, and MuJoCo models
/// that are not being advanced by a MujocoPlant see no change.
class MujocoPlant {
 public:
  /// Compiles the MJCF of `model` (kept by reference: it must outlive the plant) with
  /// `mjcf` (its timestep is replaced by T / substeps). Throws InputError for substeps < 1 or
  /// T ≤ 0, psmc::Error if MuJoCo rejects the model.
  MujocoPlant(const Model& model, double T, int substeps, const sim::MjcfOptions& mjcf = {});

  int k() const { return model_->k; }
  int state_size() const { return 4 * model_->k; }
  int substeps() const { return substeps_; }
  const Model& model() const { return *model_; }
  /// The compiled MuJoCo model and data (for inspection; the plant overwrites qpos, qvel,
  /// ctrl and time at every advance).
  sim::MjModelHandle& handle() { return mj_; }

  /// Sets τ_ext(t, x) [k] (empty function: τ_ext = 0). Must not allocate for the loop to stay
  /// allocation-free; an exception it throws is rethrown by advance() after the MuJoCo step.
  void set_external_torque(ExternalTorque f) { tau_ext_fn_ = std::move(f); }

  /// Advances x [4k] from t0 to t0 + T with τ_m [k] held: qpos/qvel ← x, ctrl ← τ_m,
  /// time ← t0, `substeps` mj_step calls of T / substeps, x ← qpos/qvel. If MuJoCo reports a
  /// bad qpos, qvel or qacc (it then resets its state and goes on) or a bad ctrl (|τ_m| > 1e10
  /// or NaN: it zeroes it), x is set to NaN instead.
  /// No heap allocation.
  void advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x);

  /// Transmission torque of the state x: K_t φ + D_t φ̇ (eq. 5) into out [k].
  void transmission(const VecRef& x, Eigen::Ref<Eigen::VectorXd> out) const;

  /// Called by the MuJoCo passive callback at each stage: adds τ_ext(d->time, x_stage) to
  /// qfrc_passive of the link dofs. Internal.
  void apply_external_torque();

 private:
  const Model* model_;
  sim::MjModelHandle mj_;
  int substeps_;
  ExternalTorque tau_ext_fn_;
  Eigen::VectorXd x_stage_;  ///< [4k] state at the current stage (callback)
  Eigen::VectorXd tau_ext_;  ///< [k] τ_ext at the current stage
  std::exception_ptr hook_error_;
};

}  // namespace psmc
