#pragma once
// Small-signal stability of the closed loop (docs/stability.md, docs/method.md §7), found numerically.
//
// Sampled loop. One controller period maps y_n = [x_n; c_{n−1}] to y_{n+1} = Φ(y_n):
//   sensors read x_n (ideal; with the one-sample delay, x_{n−1}, kept as an extra state);
//   the controller is reset from them, its internal state set to c_{n−1} (DiscreteState::set_discrete_state)
//   and updated once with the reference held at its t = 0 value → τ_m(n), c_n;
//   the plant is advanced over [0, T] with τ_m(n) held (the scenario's integrator).
// x = [q; θ; q̇; θ̇] (4k), c = the controller's discrete state (4k for the cascade controllers:
// [a_{n−1}; ȧ_{n−1}; τ̃_I; ∫e]; empty for Tomei). The Jacobian
//   A_d = ∂Φ/∂y (y0),  column j = (Φ(y0 + h_j e_j) − Φ(y0 − h_j e_j)) / (2 h_j),
//   h_j = step · max(1, |y0_j|),
// at the initial state y0 = [x0; c_reset] gives the local behaviour δy_{n+1} = A_d δy_n: the loop
// is locally asymptotically stable iff the spectral radius ρ(A_d) = max |z_i| < 1.
//
// Continuous-time loop. The same gains with the controller in continuous form: y = [x; z],
//   ẏ = f(y) = [plant(x, τ_m(x, z)); ż(x, z)],  z = [a; ȧ; τ̃_I; ∫e] (ContinuousForm::evaluate),
// A_c = ∂f/∂y (y0) by central differences; stable iff max Re s_i < 0.
//
// Decoupled states. A state that influences nothing else — column j of A equals A_jj e_j, e.g.
// ∫e of PSMC, a and ȧ of PD, ∫e when K_I = 0 — splits off with the eigenvalue A_jj (1 in the
// sampled map, 0 in continuous time): a pure integrator invisible to the plant. Such states are
// listed in `decoupled` and left out of the modes, the spectral radius and the verdict.
//
// Modes. Each eigenvalue z of A_d is reported with its equivalent continuous eigenvalue
// s = ln(z)/T (principal branch, so a negative real z has Im s = π/T, an oscillation at the
// Nyquist frequency), natural frequency ω_n = |s| and damping ratio ζ = −Re s / |s|; for A_c,
// s is the eigenvalue itself. Conjugate pairs are listed once (Im ≥ 0).
#include <Eigen/Core>
#include <complex>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/closed_loop.hpp"
#include "psmc/sim/reference.hpp"
#include "psmc/sim/simulation.hpp"

namespace psmc {

struct StabilityOptions {
  double step = 1e-6;          ///< relative finite-difference step (h_j = step · max(1, |y0_j|))
  bool drop_decoupled = true;  ///< split off the states that feed nothing (see above)
  /// Solve the controller state c (z) for the fixed point Φ([x0; c]) = [x0; c] (f([x0; z]) = 0)
  /// by Gauss–Newton before linearising, x0 kept: away from q = 0 the integrator τ̃_I that holds
  /// the arm against gravity is not 0. Off: c (z) stays at its reset value.
  bool equilibrate = true;
  /// Also linearise the continuous-time loop (off: `continuous.available` is false with the
  /// reason "not requested"; the sampled loop's results are the same either way).
  bool continuous = true;
};

/// One eigenvalue of a linearised loop (one of a conjugate pair).
struct Mode {
  std::complex<double> z;       ///< eigenvalue of A_d (sampled); equals s for the continuous loop
  double magnitude = 0.0;       ///< |z| (sampled) or |s| (continuous)
  std::complex<double> s;       ///< equivalent continuous eigenvalue ln(z)/T [1/s]
  double natural_frequency = 0; ///< ω_n = |s| [rad/s] (+∞ for z = 0)
  double damping_ratio = 0;     ///< ζ = −Re s / |s| (< 0: growing)
  std::string dominant_state;   ///< state with the largest eigenvector component, e.g. "theta3"
};

/// A state that splits off (column j of A = A_jj e_j).
struct DecoupledState {
  std::string name;
  double eigenvalue = 0.0;  ///< A_jj
};

/// The linearisation of one loop about y0.
struct LoopLinearisation {
  Eigen::MatrixXd jacobian;              ///< full A [n × n]
  std::vector<std::string> state_names;  ///< [n] q1… theta1… dq1… dtheta1… [qm1… dqm1 … delayed] a1… da1… tauI1… inte1…
  std::vector<int> kept;                 ///< indices of the states whose modes are reported
  std::vector<DecoupledState> decoupled; ///< the states split off
  std::vector<Mode> modes;               ///< eigenvalues of A restricted to `kept`, slowest first
  Eigen::VectorXd y0;                    ///< [n] the point linearised about
  double reset_residual = 0.0;           ///< ‖Φ(y) − y‖∞ (‖f(y)‖∞) with the controller state at reset
  double equilibrium_residual = 0.0;     ///< the same at y0 (after equilibrate)
  bool stable = false;
};

struct SampledLoopReport : LoopLinearisation {
  double T = 0.0;                ///< sample period [s]
  double spectral_radius = 0.0;  ///< max |z| over the modes; stable iff < 1
};

struct ContinuousLoopReport : LoopLinearisation {
  bool available = false;        ///< false if the gains have no continuous form (e.g. λ = 0)
  std::string unavailable_reason;
  double max_real_part = 0.0;    ///< max Re s over the modes [1/s]; stable iff < 0
};

struct StabilityReport {
  std::string controller;        ///< name of the discrete controller, e.g. "psmc(discrete)"
  int k = 0;
  Eigen::VectorXd q_d, dq_d;     ///< [k] the reference held (its value at t = 0)
  SampledLoopReport sampled;
  ContinuousLoopReport continuous;
  std::vector<std::string> notes;  ///< what the analysis left out (quantisation, noise, …)
};

/// The model a linearisation uses: `model` without its actuator limits (docs/model.md). At an
/// equilibrium inside the limits they are inactive and change no derivative; without them the
/// equilibration's Newton steps from a reset state (which may briefly ask for more) stay smooth.
Model small_signal_model(Model model);

/// The one-sample map Φ of the sampled loop (see the file comment). Owns a discrete-form copy of
/// the controller and a plant on small_signal_model(model); not thread-safe.
class SampledLoopMap {
 public:
  /// params.form is forced to discrete; T = params.T; from sim only the plant (make_plant) and
  /// the sensor delay flag are used. Throws InputError / DesignError like make_controller.
  SampledLoopMap(const Model& model, const ControllerParams& params, const ReferenceTrajectory& ref,
                 const SimOptions& sim, const VecRef& x0);
  /// Not copied or moved: the plant refers to the map's own model.
  SampledLoopMap(const SampledLoopMap&) = delete;
  SampledLoopMap& operator=(const SampledLoopMap&) = delete;
  int size() const { return static_cast<int>(y0_.size()); }
  /// y0 = [x0; (x0 with the delay); c at reset].
  const Eigen::VectorXd& initial() const { return y0_; }
  const std::vector<std::string>& state_names() const { return names_; }
  const Controller& controller() const { return *controller_; }
  /// Size of the controller state c (0 for a controller without one).
  int controller_state_size() const { return nc_; }
  /// y_next = Φ(y); y, y_next [size()]. Returns the controller fault bits of the sample.
  /// Φ is control() followed by advance(): the simulator's sample (sim/closed_loop.hpp).
  std::uint32_t map(const VecRef& y, Eigen::VectorXd& y_next);
  /// The controller half of Φ: the sample's τ_m [k] and the controller state c_n [size() − nx]
  /// from y [size()]. Returns the controller fault bits.
  std::uint32_t control(const VecRef& y, Eigen::VectorXd& tau_m, Eigen::VectorXd& c_next);
  /// The plant half of Φ: x_{n+1} [4k] from x_n [4k] with τ_m [k] held over T.
  void advance(const VecRef& x, const VecRef& tau_m, Eigen::VectorXd& x_next);
  /// Replaces the reference map() holds by q_d, q̇_d [k] (one map linearised at many poses;
  /// initial() is not changed).
  void hold_reference(const VecRef& q_d, const VecRef& dq_d);
  /// Sets the plant's external torque τ_ext(t, x) (Plant::set_external_torque), e.g. a clamp.
  void set_external_torque(ExternalTorque f);

 private:
  Model model_;  // the model without its actuator limits (small_signal_model)
  std::unique_ptr<Controller> controller_;
  DiscreteState* state_;  // controller_'s state access, nullptr when it has none
  std::unique_ptr<Plant> plant_;
  double T_;
  bool delay_;
  int nc_;
  LoopSignals io_;
  Eigen::VectorXd x_, c_, y0_;
  std::vector<std::string> names_;
};

/// The right-hand side f of the continuous-time loop (see the file comment). Owns a
/// continuous-form copy of the controller and a plant.
class ContinuousLoopField {
 public:
  /// params.form is forced to continuous; from sim only the plant is used. Throws InputError if
  /// the gains have no continuous form.
  ContinuousLoopField(const Model& model, const ControllerParams& params, const ReferenceTrajectory& ref,
                      const SimOptions& sim, const VecRef& x0);
  /// Not copied or moved: the plant refers to the field's own model.
  ContinuousLoopField(const ContinuousLoopField&) = delete;
  ContinuousLoopField& operator=(const ContinuousLoopField&) = delete;
  int size() const { return static_cast<int>(y0_.size()); }
  /// y0 = [x0; z at reset].
  const Eigen::VectorXd& initial() const { return y0_; }
  const std::vector<std::string>& state_names() const { return names_; }
  /// dy = f(y); y, dy [size()] (loop_field of sim/closed_loop.hpp after a fresh reset).
  /// Returns the controller fault bits.
  std::uint32_t rhs(const VecRef& y, Eigen::VectorXd& dy);

 private:
  Model model_;  // the model without its actuator limits (small_signal_model)
  std::unique_ptr<Controller> controller_;
  ContinuousForm* form_;  // controller_'s continuous form
  std::unique_ptr<Plant> plant_;
  int nz_;
  LoopSignals io_;
  Eigen::VectorXd y0_;
  std::vector<std::string> names_;
};

/// Vector function y ↦ f(y) for central_jacobian.
using VectorMap = std::function<void(const VecRef& y, Eigen::VectorXd& out)>;

/// Central finite-difference Jacobian of f at y0: column j = (f(y0 + h_j e_j) − f(y0 − h_j e_j))/(2 h_j),
/// h_j = step · max(1, |y0_j|). m = f's output size (taken from f(y0)).
Eigen::MatrixXd central_jacobian(const VectorMap& f, const VecRef& y0, double step);

/// Splits off the decoupled states of A (iteratively: column j off the diagonal exactly 0 within
/// 1e-14 ‖A‖_max) and returns the indices kept; the removed ones go to `decoupled` with A_jj.
std::vector<int> split_decoupled(const Eigen::MatrixXd& A, const std::vector<std::string>& names,
                                 std::vector<DecoupledState>& decoupled);

/// Modes of a sampled-loop matrix A_d (period T), sorted by |z| descending.
std::vector<Mode> sampled_modes(const Eigen::MatrixXd& A, double T, const std::vector<std::string>& names);
/// ρ(A_d) from the eigenvalues alone: the same value as the largest magnitude of sampled_modes
/// (Eigen's real Schur form takes the same steps with or without the Schur vectors), at about
/// 0.4 of its cost.
double sampled_spectral_radius(const Eigen::MatrixXd& A);
/// Modes of a continuous-loop matrix A_c, sorted by Re s descending.
std::vector<Mode> continuous_modes(const Eigen::MatrixXd& A, const std::vector<std::string>& names);

/// The `count` modes with the smallest damping ratio (ties: larger magnitude first).
std::vector<Mode> least_damped(const std::vector<Mode>& modes, std::size_t count);

/// Linearises the sampled and the continuous-time loop of (model, params) about x0 with the
/// reference held at its t = 0 value. sim supplies the integrator and the sensor delay (the
/// other sensor models are not linearisable and are noted and ignored); T = params.T.
StabilityReport analyze_stability(const Model& model, const ControllerParams& params,
                                  const ReferenceTrajectory& ref, const SimOptions& sim, const VecRef& x0,
                                  const StabilityOptions& opt = {});

/// The sampled loop of analyze_stability alone (no continuous loop): modes, ρ(A_d) and the verdict
/// about x0 with `ref` held at its t = 0 value. Throws Error if the controller faults there.
SampledLoopReport analyze_sampled_loop(const Model& model, const ControllerParams& params,
                                       const ReferenceTrajectory& ref, const SimOptions& sim, const VecRef& x0,
                                       const StabilityOptions& opt = {});

/// The linearisation of analyze_sampled_loop without its fault check: the controller fault bits
/// latched while Φ was evaluated go to `faults` (the report is meaningless when they are not 0);
/// the controller's name to *controller_name when given.
SampledLoopReport linearise_sampled_loop(const Model& model, const ControllerParams& params,
                                         const ReferenceTrajectory& ref, const SimOptions& sim, const VecRef& x0,
                                         const StabilityOptions& opt, std::uint32_t& faults,
                                         std::string* controller_name = nullptr);

/// The continuous loop of `field` linearised about its initial(): modes, max Re s and the verdict
/// into rep; the controller fault bits latched on the way to `faults`.
void linearise_continuous_loop(const Model& model, ContinuousLoopField& field, const StabilityOptions& opt,
                               std::uint32_t& faults, ContinuousLoopReport& rep);

/// The links held by joint springs, the clamped mode of the sampled-loop analysis (docs/stability.md,
/// "Clamped mode"): τ_ext = −K_c (q − q_c) − D_c q̇ on every joint, q_c the pose analysed.
struct JointClamp {
  double stiffness = 1e5;       ///< K_c [N m/rad], every joint
  double damping_ratio = 0.2;   ///< ζ_c of each joint's clamp mode: D_c,i = 2 ζ_c √(K_c M_ii(q_c)) [-]
};

/// Throws InputError(key "clamp") unless the stiffness is finite and > 0 and the damping ratio
/// finite and > 0 (an undamped clamp puts a mode on |z| = 1 whatever the controller).
void validate_joint_clamp(const JointClamp& clamp);

/// RK4 sub-steps that resolve the clamp's mode ω_c = √(K_c max_i (M⁻¹(q_c))_ii) at T like the
/// plant's own modes (kRk4MaxFrequencyStep), and never fewer than the plant would choose.
int clamped_substeps(const Model& model, const VecRef& q_c, double T, const JointClamp& clamp, int plant_substeps);

/// The sampled loop linearised with the links held at x0's q by `clamp` (the reference held at
/// that q): ρ(A_d) and the modes, like analyze_sampled_loop, with the plant's sub-steps raised to
/// clamped_substeps. Throws Error if the controller faults there.
SampledLoopReport analyze_clamped_loop(const Model& model, const ControllerParams& params, const SimOptions& sim,
                                       const VecRef& x0, const JointClamp& clamp, const StabilityOptions& opt = {});

/// Joint (1-based) of a state name of the linearisation ("theta3", "dq3_prev", "tauI3"); 0 if
/// the name carries no joint number ("c5" of a controller state of another layout).
int joint_of_state(const std::string& name, int k);

}  // namespace psmc
