#pragma once
// The real-time controller interface (ros2_control style): configure validates and
// allocates, reset sets the internal state, update computes one sample — noexcept, no
// allocation, no locks. The same object runs in the simulator, a benchmark or a robot loop.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "psmc/control/lq_design.hpp"
#include "psmc/control/psmc_law.hpp"
#include "psmc/control/safety.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/model/model.hpp"

namespace psmc {

/// What the controller reads each sample (docs/method.md §6). All [k].
struct Sensors {
  Eigen::VectorXd theta, dtheta;  ///< motor position θ [rad] and velocity θ̇ [rad/s]
  Eigen::VectorXd q, dq;          ///< link position q [rad] and velocity q̇ [rad/s] (φ = θ − q)
  explicit Sensors(int k = 0)
      : theta(Eigen::VectorXd::Zero(k)), dtheta(Eigen::VectorXd::Zero(k)), q(Eigen::VectorXd::Zero(k)),
        dq(Eigen::VectorXd::Zero(k)) {}
};

/// Desired link motion at the sample time. All [k].
struct Reference {
  Eigen::VectorXd q_d, dq_d;  ///< q_d [rad], q̇_d [rad/s]
  explicit Reference(int k = 0) : q_d(Eigen::VectorXd::Zero(k)), dq_d(Eigen::VectorXd::Zero(k)) {}
};

/// Fault flags (bit mask). Any flag latches the controller into its safe state until reset().
enum Fault : std::uint32_t {
  kFaultNone = 0,
  kFaultSensorNonFinite = 1u << 0,    ///< a sensor value is NaN or ±Inf
  kFaultSensorOutOfRange = 1u << 1,   ///< |θ|, |q| beyond range + margin, or a speed beyond max_speed
  kFaultReferenceNonFinite = 1u << 2, ///< q_d or q̇_d is NaN or ±Inf
  kFaultQbarNotConverged = 1u << 3,   ///< Newton–Raphson did not converge within r_max (docs/method.md §2)
  kFaultOutputNonFinite = 1u << 4,    ///< the computed torque was not finite (never sent)
  kFaultOscillation = 1u << 5,        ///< τ_m alternated at sample rate above its threshold (OscillationDetector)
  kFaultSizeMismatch = 1u << 6,       ///< a Sensors, Reference or Command vector is not of size k
};

/// Names of the set fault bits in bit order ("sensor_non_finite", "sensor_out_of_range",
/// "reference_non_finite", "qbar_not_converged", "output_non_finite", "oscillation", "size_mismatch";
/// "unknown_bit_N" for
/// others); empty when no bit is set. Used in metrics.json and the CLI summary.
std::vector<std::string> fault_names(std::uint32_t faults);

/// One sample's output: the motor torque and the internals worth logging. All [k].
struct Command {
  Eigen::VectorXd tau_m;   ///< motor torque τ_m sent to the actuators [N m]
  Eigen::VectorXd qbar;    ///< equivalent link position q̄ (eq. 7) [rad]
  Eigen::VectorXd dqbar;   ///< q̄̇ (eq. 9) [rad/s]
  Eigen::VectorXd p;       ///< proxy position p (PSMC); q_d for PD and Tomei [rad]
  Eigen::VectorXd tau_r;   ///< reference transmission torque τ_r = τ_c + g(q̄) (eq. 19) [N m]
  Eigen::VectorXd tau_c;   ///< position-loop torque, |τ_c| ≤ Γ [N m]
  Eigen::VectorXd tau_t;   ///< measured transmission torque K_t φ + D_t φ̇ (eq. 5) [N m]
  Eigen::VectorXd tau_I;   ///< torque-error integral τ̃_I (eq. 26) [N m s]; 0 with the passive torque loop
  int nr_iterations = 0;   ///< Newton–Raphson steps of this sample
  double nr_residual = 0;  ///< ‖g(q̄) − K_t(θ − q̄)‖∞ [N m]
  std::uint32_t faults = kFaultNone;  ///< latched Fault bits
  bool period_mismatch = false;       ///< this sample's period was outside T (1 ± period_tolerance)
  explicit Command(int k = 0);
};

/// Parameters of every controller (docs/method.md §3–5, §7); defaults are the paper's.
struct ControllerParams {
  enum class Kind { psmc, pd, tomei };
  enum class Form { discrete, continuous };
  /// The torque loop under PSMC and PD (docs/controllers.md, "Torque loops"): the paper's
  /// feedback linearisation + LQ of eq. (31), or the passive torque feedback (motor inertia
  /// shaping) that keeps the loop stable against any passive environment.
  enum class TorqueLoop { fl_lq, passive };
  Kind kind = Kind::psmc;
  Form form = Form::discrete;  ///< continuous: states integrated by the simulator (eq. 18)
  TorqueLoop torque_loop = TorqueLoop::fl_lq;
  double T = 1e-3;             ///< sample period [s]
  Eigen::VectorXd K_P, K_I, K_D;  ///< [k] position-loop gains (PSMC coupling, PD, Tomei's motor PD)
  Eigen::VectorXd Gamma;       ///< [k] torque limit Γ [N m] (default: the model's)
  Eigen::VectorXd lambda;      ///< [k] sliding time constant Λ [s]
  Eigen::VectorXd D_a;         ///< [k] active damping of eq. (31) [N m s/rad]
  /// [k] torque feedback gain K_T of the passive torque loop (dimensionless, ≥ 0; the motor's
  /// inertia appears as B / (1 + K_T)); empty: passive_torque_gain(model, T, D_a).
  Eigen::VectorXd K_T;
  LqWeights lq;                ///< Q, R, μ of eq. (29)–(30)
  QbarOptions qbar;            ///< Newton–Raphson tolerance and r_max (docs/method.md §2)
  double max_speed = 100.0;    ///< |θ̇|, |q̇| above this [rad/s] are implausible → fault
  double range_margin = 1.0;   ///< |θ|, |q| beyond [q_min − margin, q_max + margin] → fault [rad]
  double period_tolerance = 0.1;  ///< update()'s period outside T (1 ± this) is reported (0 < it < 1)
  /// Sample-rate chatter of τ_m → kFaultOscillation (discrete form; docs/controllers.md). The
  /// amplitude is a fraction of Γ_i (of the model's torque limit where Γ_i is infinite).
  OscillationOptions oscillation;
};

/// The paper's parameters for its 4-joint arm (Kashiri et al. 2014 §4.2; compact4, docs/model.md):
/// K_P = 200, 200, 100, 100, K_D = 50, 50, 20, 20, K_I = 0, D_a = 20, 20, 10, 10, Γ from the
/// model, λ = 0.1, T = 1 ms. Throws InputError for a model with k ≠ 4: the gains of any other
/// robot come from the gain design (default_params in psmc/analysis/gain_design.hpp, docs/gain_design.md).
ControllerParams paper_params(const Model& model);

/// The one validator of ControllerParams, called by make_controller, set_gains and the YAML
/// reader (io::parse_controller_params). Throws InputError (key named, as written in YAML) if
/// sizes, signs or finiteness are wrong for the chosen kind and form: D_a ≥ 0, T
/// (validate_sample_period), qbar (validate_qbar_options), max_speed > 0, range_margin ≥ 0,
/// period_tolerance in (0, 1), oscillation (validate_oscillation), the gains
/// (validate_gains, docs/method.md §3: K_A > 0 discrete; λ > 0, K_D > 0 continuous; Γ > 0; Tomei:
/// K_P > 0, K_D ≥ 0), then lq (validate_lq_weights), in that order.
void validate_params(const Model& model, const ControllerParams& params);

/// The rule of ControllerParams::T: finite and > 0 [s]; InputError("", "T", …) otherwise.
void validate_sample_period(double T);

/// Largest default torque feedback gain of the passive torque loop: the motor's inertia is shaped
/// to at most a quarter of B. A step of τ_r reaches τ_m amplified by 1 + K_T, so a larger gain
/// mostly adds torque kicks; the free-space response barely changes (docs/controllers.md).
inline constexpr double kPassiveTorqueGainMax = 3.0;

/// Default torque feedback gain K_T [k] of the passive torque loop (docs/controllers.md,
/// "Torque loops"): the largest K_T ≤ 3 with which the sampled motor loop keeps
/// (D_a (1 + K_T) + K_T D_t + D_m) T / B ≤ 0.5 and √(K_t (1 + K_T) / B) T ≤ 0.5 per joint
/// (0 where even K_T = 0 breaks the first bound). D_a [k].
Eigen::VectorXd passive_torque_gain(const Model& model, double T, const Eigen::VectorXd& D_a);

/// The conditional integration of the torque loop's integral τ̃_I (eq. 26; docs/controllers.md,
/// "Anti-wind-up"): true when joint i's actuator cannot deliver τ_m,i at θ̇_i (motor_torque_range)
/// and the integral's change d pushes τ_m,i further out, its term push = −B_i K_τI,i d having the
/// sign of the excess; that change is then held.
bool integral_pushes_beyond_limit(const Model& model, int i, double dtheta, double tau_m, double push) noexcept;

/// Gains that may change while the controller runs (set_gains): the position loop's K_P, K_I, K_D,
/// Γ and Λ (the PsmcGains the per-sample laws take) and the active damping D_a of eq. (31). All [k].
struct ControllerGains : PsmcGains {
  Eigen::VectorXd D_a;  ///< [k] active damping of eq. (31) [N m s/rad]
};

/// The gains of `params` as a ControllerGains (copies).
ControllerGains gains_of(const ControllerParams& params);

/// The real-time controller interface: what a robot loop needs and nothing else. The
/// continuous form and the internal state used by the simulator and the stability analysis are
/// separate interfaces (psmc/control/controller_forms.hpp).
///
/// make_controller() is the configure step (validates, designs, allocates; may throw). After
/// it, reset() and update() are noexcept and allocation-free; sizes are checked on every call
/// by integer comparisons, and a mismatch latches kFaultSizeMismatch (docs/controllers.md).
class Controller {
 public:
  virtual ~Controller() = default;
  /// Number of joints.
  virtual int k() const noexcept = 0;
  /// Human-readable name, e.g. "psmc(discrete)" (allocates: not for the loop).
  virtual std::string name() const = 0;
  /// Sets the internal state: integrators and proxy to zero, q̄ cold-started from θ, faults
  /// cleared, staged gains taken. s [k] each (else kFaultSizeMismatch latches). No allocation.
  virtual void reset(const Sensors& s) noexcept = 0;
  /// One sample at time t [s], `period` [s] after the previous one (docs/method.md §6). The laws
  /// use the configured T: a period outside T (1 ± period_tolerance) is reported in
  /// out.period_mismatch and counted (period_mismatches()), not used. s, r, out sized [k]
  /// (Command(k)); otherwise kFaultSizeMismatch latches and τ_m is left as it was. Gains staged
  /// by set_gains() are taken at the start of the sample. noexcept, no allocation.
  virtual void update(double t, double period, const Sensors& s, const Reference& r, Command& out) noexcept = 0;

  /// Validates `gains` for this controller (InputError naming the key, as make_controller) and
  /// stages them; the next update() or reset() swaps them in at the sample boundary without
  /// allocating. Not real-time (validation allocates): call it from another thread or between
  /// samples, one caller at a time. Returns false (nothing staged) while an earlier set has not
  /// been taken yet.
  virtual bool set_gains(const ControllerGains& gains) = 0;
  /// The gains in use (those of the last sample; read them from the loop's thread).
  virtual const ControllerGains& gains() const noexcept = 0;

  /// Configured sample period T [s].
  virtual double period() const noexcept = 0;
  /// Samples whose period was outside T (1 ± period_tolerance) since reset().
  virtual long period_mismatches() const noexcept = 0;
  /// Latched fault bits (0 = healthy).
  virtual std::uint32_t faults() const noexcept = 0;
  /// [k] motor damping D of the safe state τ_m = g(q̄_last) − D θ̇: D_a capped by
  /// safe_state_damping() so that the sampled safe state is stable at T.
  virtual const Eigen::VectorXd& safe_damping() const noexcept = 0;
};

/// configure(): validates the parameters, designs the torque loop, allocates every buffer.
/// Throws InputError / DesignError. The result still needs reset() before the first update().
std::unique_ptr<Controller> make_controller(const Model& model, const ControllerParams& params);

}  // namespace psmc
