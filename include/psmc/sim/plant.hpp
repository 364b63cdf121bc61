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
#include <vector>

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

/// auto_substeps(m, T) for the perturbed plants of a Monte Carlo study (docs/studies.md, "Per-run
/// overhead"), decided by bounds where they can, always the same count. The base model's 64 poses
/// are kept with, at each, M(q) and ∂g/∂q split by link: a model m that differs from the base only
/// by positive factors f_i on the link masses and b_i on the link inertias, and by its actuator
/// values (K_t, D_t, B, D_m, Γ, the limits), has at each pose
///   M'(q) = Σ_i f_i M_i^mass(q) + b_i M_i^rot(q),   ∂g'/∂q = Σ_i f_i ∂g_i/∂q        [k×k]
/// and the modes s of eq. (3)–(5) linearised at rest (find_fastest_mode) solve the quadratic
/// eigenvalue problem (s² M̄ + s D̄ + K̄) v = 0 [2k], M̄ = diag(M', B), K̄ = [K_t + ∂g'/∂q, −K_t;
/// −K_t, K_t], D̄ = [D_t, −D_t; −D_t, D_t + D_m] (symmetric, M̄ ≻ 0, D̄ ⪰ 0). With m = v*M̄v,
/// d = v*D̄v, κ = v*K̄v of the mode's v: m s² + d s + κ = 0, so a complex s has Re s = −d/(2m),
/// (Im s)² = κ/m − (d/2m)² ≤ (κ − α d)/m + α² for every α, and
///   (W² − α²) M̄ − K̄ + α D̄ ≻ 0 for some α   ⇒   |Im s| < W at that pose;
/// a complex s has |s|² = κ/m, a real one is a root of m s² + d s + κ, both of whose roots lie in
/// (−R, R) when it is positive at ±R and its vertex −d/(2m) is inside, so
///   R² M̄ − K̄ ≻ 0,  R² M̄ − R D̄ + K̄ ≻ 0,  2R M̄ − D̄ ≻ 0   ⇒   |s| < R at that pose.
/// Each is one Cholesky factorisation of 2k × 2k. substeps() solves the eigenvalues (as
/// find_fastest_mode does, the same values) at the pose where the base model needs the most
/// sub-steps, takes the count n they give, and proves at every other pose, in the order of the
/// base's need, that |Im s| < 0.1 n / T and |s| < n / T (kRk4MaxFrequencyStep, kRk4MaxRateStep);
/// a pose not proved is solved too (n can only grow). Any other model (another geometry, gravity, range, a non-finite value) is
/// auto_substeps itself. Thread-safe (substeps() keeps nothing).
class ScaledSubsteps {
 public:
  /// Samples the base model (k > 0, M(q) positive definite) at the 64 poses of find_fastest_mode.
  explicit ScaledSubsteps(const Model& base);
  /// What substeps() did: the poses whose eigenvalues were solved, and whether it fell back to
  /// auto_substeps (every pose solved).
  struct Stats {
    int solved = 0;
    bool full = false;
  };
  /// auto_substeps(m, T), the same value for every model and T.
  int substeps(const Model& m, double T, Stats* stats = nullptr) const;
  /// The factors f_i, b_i of `m` against the base [k], or false when `m` is not such a scaling.
  bool factors(const Model& m, Eigen::VectorXd& f, Eigen::VectorXd& b) const;

 private:
  struct Pose {
    Eigen::VectorXd q;                 // [k]
    std::vector<Eigen::MatrixXd> M_mass, M_rot, dgdq;  // [k] of k×k: link i's part of M(q), ∂g/∂q
    double sigma = 0.0;  // −Re s of the base model's fastest oscillation here (the α of its frequency bound)
    double need = 0.0;   // the base's max(|Im s| / kRk4MaxFrequencyStep, |s| / kRk4MaxRateStep) here [1/s]
  };
  Model base_;
  std::vector<Pose> poses_;  // empty: the base cannot be sampled (every model is auto_substeps itself)
  std::vector<int> order_;   // the poses by need, largest first
};

/// The ScaledSubsteps of a base model, built once per process for each distinct base (keyed by
/// every field it reads, bit for bit). Thread-safe.
std::shared_ptr<const ScaledSubsteps> scaled_substeps(const Model& base);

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
