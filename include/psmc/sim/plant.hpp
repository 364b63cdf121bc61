#pragma once
// The plant interface of the closed loop: the flexible-joint manipulator of docs/method.md §1
// (eq. 3–5) with state x = [q; θ; q̇; θ̇] (4k), advanced over one controller sample with τ_m held
// (zero-order hold). Two implementations, chosen by make_plant: our own integration of eq. (3)–(5)
// (FlexibleJointPlant, sim/flexible_joint_plant.hpp: fixed-step RK4 by default, error-controlled
// Dormand–Prince as the reference) and MuJoCo's (MujocoPlant, sim/mujoco/mujoco_plant.hpp), the
// independent check. The simulator and the stability analysis see only this interface.
#include <Eigen/Core>
#include <functional>
#include <memory>

#include "psmc/fwd.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"

namespace psmc {

enum class Integrator { rk4, dopri5 };

struct IntegratorOptions {
  Integrator method = Integrator::rk4;
  /// RK4 steps per controller sample (h = T / substeps); 0 (the default): chosen from the
  /// model's fastest mode by auto_substeps(model, T) (resolve_integrator, docs/simulator.md).
  int substeps = 0;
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

/// opt with substeps = auto_substeps(model, T) when opt.substeps is 0 (what a plant advanced over
/// T would choose; computed once for tools that build many plants, and for display); opt
/// unchanged otherwise (an explicit `substeps:` is kept) or when T is not > 0.
IntegratorOptions resolve_integrator(const Model& model, double T, IntegratorOptions opt);

/// External joint torque τ_ext(t, x) of eq. (3) [k], e.g. a contact or a push; x is the
/// plant state [4k]. Called at every integrator stage; must not allocate for RK4 runs to
/// stay allocation-free.
using ExternalTorque = std::function<void(double t, const VecRef& x, VecMut tau_ext)>;

/// Which implementation integrates eq. (3)–(5): ours (FlexibleJointPlant) or MuJoCo's (MujocoPlant).
enum class PlantKind { own, mujoco };

/// Everything make_plant needs besides the model. The sample period is not here: it is the
/// controller's (ControllerParams::T), handed to advance() at every sample.
struct PlantOptions {
  PlantKind kind = PlantKind::own;
  IntegratorOptions integrator;  ///< own: RK4 or dopri5; mujoco: RK4 sub-steps (MuJoCo's integrator)
  /// MJCF of the MuJoCo plant (kind = mujoco; its timestep is replaced by T / substeps).
  /// Obstacles for interaction runs go in mujoco.extra_worldbody (with mujoco.contacts = true);
  /// `psmc export-mjcf --scenario` writes the same model.
  sim::MjcfOptions mujoco;
};

/// The plant of the closed loop: x = [q; θ; q̇; θ̇] [4k], τ_m [k], τ_ext(t, x) [k] (eq. 3–5).
/// Keeps a reference to the model (it must outlive the plant).
class Plant {
 public:
  virtual ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  int k() const { return model_->k; }
  int state_size() const { return 4 * model_->k; }
  const Model& model() const { return *model_; }
  const IntegratorOptions& options() const { return opt_; }

  /// Sets τ_ext(t, x) (empty function: τ_ext = 0, the paper's case), evaluated at every
  /// integrator stage with the stage's time and state.
  void set_external_torque(ExternalTorque f) { tau_ext_fn_ = std::move(f); }

  /// dx = [q̇; θ̇; q̈; θ̈] of eq. (3)–(5) at (t, x) with τ_m and τ_ext(t, x). x, dx [4k]; tau_m [k].
  virtual void derivative(double t, const VecRef& x, const VecRef& tau_m, VecMut dx) = 0;

  /// Advances x [4k] from t0 to t0 + T with τ_m [k] held constant (ZOH). A state the integrator
  /// cannot continue from comes back as NaN (never a silent reset). No heap allocation with RK4.
  virtual void advance(double t0, double T, const VecRef& tau_m, Eigen::VectorXd& x) = 0;

  /// Adaptive steps accepted since construction (dopri5; 0 for fixed-step integration).
  virtual long integrator_steps() const { return 0; }

  /// Sub-steps per sample of period T: options().substeps, or auto_substeps(model, T) when it is
  /// 0 (the model's fastest modes are found once, at construction).
  int substeps(double T) const;

 protected:
  Plant(const Model& model, const IntegratorOptions& opt);
  /// τ_ext(t, x) into out [k] (0 without a hook).
  void external_torque(double t, const VecRef& x, VecMut out) {
    if (tau_ext_fn_) tau_ext_fn_(t, x, out);
    else out.setZero();
  }
  bool has_external_torque() const { return static_cast<bool>(tau_ext_fn_); }

 private:
  const Model* model_;
  IntegratorOptions opt_;
  FastestMode fastest_;  ///< the model's fastest modes (automatic sub-steps)
  ExternalTorque tau_ext_fn_;
};

/// The plant of `opt.kind` for `model` (kept by reference). Throws InputError for an explicit
/// substeps < 1, or kind = mujoco with integrator dopri5 (MuJoCo steps with its own integrator at
/// T / substeps); psmc::Error if MuJoCo rejects the model.
std::unique_ptr<Plant> make_plant(const Model& model, const PlantOptions& opt = {});

}  // namespace psmc
