#pragma once
// The sampled closed loop (docs/method.md §6): sensors → controller → τ_m held → plant integrator, with
// a preallocated log. One run:
//   for n = 0..N (t_n = n T from the index, N = round(duration / T)):
//     sensors read x(t_n); q_d, q̇_d at sample n; the controller computes τ_m(n);
//     the sample is recorded; x is advanced to t_{n+1} with τ_m(n) held (n < N).
// A controller in continuous form with states (ContinuousForm, psmc/control/controller_forms.hpp)
// is instead integrated with the plant: y = [x; z], the controller is evaluated at every integrator stage with ideal
// sensors, and T only sets the output grid.
//
// The plant is our own (psmc::Plant, the default) or MuJoCo's (psmc::MujocoPlant, SimOptions::plant
// = PlantKind::mujoco): the loop is the same, only the call that advances x over a sample differs.
#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/sim/metrics.hpp"
#include "psmc/sim/mujoco_model.hpp"
#include "psmc/sim/plant.hpp"
#include "psmc/sim/reference.hpp"
#include "psmc/sim/sensors.hpp"

namespace psmc {

class MujocoPlant;

/// Which implementation integrates eq. (3)–(5): ours (psmc::Plant) or MuJoCo (psmc::MujocoPlant).
enum class PlantKind { own, mujoco };

/// When a plant state counts as diverged (docs/simulator.md, "Run status"): any entry of
/// x = [q; θ; q̇; θ̇] non-finite, q_i or θ_i outside [q_min,i − range_margin, q_max,i + range_margin],
/// or |q̇_i| or |θ̇_i| above max_speed. The defaults are ControllerParams' (run_scenario copies the
/// scenario's controller.range_margin and controller.max_speed), so with ideal sensors a discrete
/// controller's sensor_out_of_range fault and the divergence fall on the same sample, and the
/// divergence is found whether or not the controller looked.
struct DivergenceLimits {
  double range_margin = 1.0;  ///< [rad] beyond the model's joint range
  double max_speed = 100.0;   ///< [rad/s]
};

/// Index of the first entry of x [4k] that makes it diverged under `lim`, or −1. No allocation.
int diverged_entry(const Model& model, const DivergenceLimits& lim, const VecRef& x);

struct SimOptions {
  double T = 1e-3;            ///< controller sample period [s]
  double duration = 1.0;      ///< run length [s]; N = round(duration / T) samples after t = 0
  IntegratorOptions integrator;
  SensorParams sensors;       ///< default: ideal
  int log_every = 1;          ///< log row every log_every samples (sample 0 always)
  PlantKind plant = PlantKind::own;  ///< own: psmc::Plant; mujoco: psmc::MujocoPlant (discrete controllers, RK4 only)
  /// MJCF of the MuJoCo plant (plant = mujoco; timestep replaced by T / integrator.substeps).
  /// Obstacles for interaction runs go in mujoco.extra_worldbody (with mujoco.contacts = true);
  /// `psmc export-mjcf --scenario` writes the same model.
  sim::MjcfOptions mujoco;
  /// Keep every sample in SimResult::trace ([N+1] rows, ~130 bytes per sample for k = 4): for
  /// plots and analyses that need the samples. false: no trace (memory independent of the
  /// run length; the metrics are computed on the fly either way).
  bool keep_trace = true;
  /// Where the logged rows go: empty (default) keeps them in SimResult::log; set, each row
  /// [1 + 10k] is handed to it as soon as it is computed and SimResult::log stays empty (a long
  /// run streamed to a file). Called from the loop: it may allocate or throw (the run stops).
  std::function<void(const double* row, int cols)> log_sink;
  /// Divergence test applied to the plant state of every sample (RunHealth, RunStatus::diverged).
  DivergenceLimits divergence;
  /// Polled at every sample boundary: once it reads true the run ends after the current sample
  /// (RunHealth::interrupted; the metrics cover the samples run). A signal handler may set it.
  const std::atomic<bool>* stop = nullptr;
};

/// Logged rows, row-major [rows × (1 + 10k)]: t, then per joint i
/// qd q dq theta dtheta qbar p tau_r tau_t tau_m (log_columns()).
struct SimLog {
  int k = 0;
  long rows = 0;
  std::vector<double> values;  ///< [rows·cols]
  int cols() const { return 1 + 10 * k; }
  double at(long row, int col) const { return values[static_cast<std::size_t>(row * cols() + col)]; }
  /// Column index of signal s (0 = qd … 9 = tau_m) of joint j (0-based).
  static int column(int j, int s) { return 1 + 10 * j + s; }
};

/// Column names: "t", then qd{i} q{i} dq{i} theta{i} dtheta{i} qbar{i} p{i} tau_r{i} tau_t{i} tau_m{i}, i = 1..k.
std::vector<std::string> log_columns(int k);

struct SimResult {
  std::string controller;      ///< controller.name()
  SimLog log;                  ///< logged rows (empty when SimOptions::log_sink is set)
  SampleTrace trace;           ///< every sample (SimOptions::keep_trace; else 0 rows)
  RunMetrics metrics;          ///< docs/method.md §9 on every sample (wall_time_s set), for the MetricsSpec given to run()
  Eigen::VectorXd x_final;     ///< [4k] plant state at t_N
  double wall_time_s = 0.0;    ///< the loop only (allocation of the result before, metrics after)
  int nr_iterations_max = 0;   ///< largest Newton–Raphson step count of any sample
  long non_finite_samples = 0; ///< samples with a non-finite q_d, q, q̇ or τ_m (0 in a healthy run)
  std::uint32_t faults = 0;    ///< controller fault bits latched at the end
  long integrator_steps = 0;   ///< dopri5 accepted steps (0 for RK4)
  /// Status, first fault, first divergence, interruption (metrics.health).
  const RunHealth& health() const { return metrics.health; }
};

/// Owns the plant, the sensor model and every buffer of the loop for one model and options.
class Simulator {
 public:
  /// Throws InputError for invalid options, or plant = mujoco with integrator dopri5.
  Simulator(const Model& model, const SimOptions& opt);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;
  /// τ_ext(t, x) hook of the plant in use (contacts, pushes); empty: 0.
  void set_external_torque(ExternalTorque f);
  /// Our plant (used when options().plant == own).
  Plant& plant() { return plant_; }
  /// The MuJoCo plant (null unless options().plant == mujoco).
  MujocoPlant* mujoco_plant() { return mujoco_.get(); }
  const SimOptions& options() const { return opt_; }

  /// Runs the closed loop from x0 [4k]; resets the controller first (controller.reset with
  /// the sensors at t = 0). The metrics of `metrics` are computed on every sample as it is
  /// produced. Throws InputError if ref.k() or x0 do not match the model, or the continuous
  /// form is combined with non-ideal sensors or the MuJoCo plant.
  SimResult run(Controller& controller, const ReferenceTrajectory& ref, const VecRef& x0,
                const MetricsSpec& metrics = {});

 private:
  const Model* model_;
  SimOptions opt_;
  Plant plant_;
  std::unique_ptr<MujocoPlant> mujoco_;  ///< set when opt.plant == mujoco
  SensorModel sensors_;
};

/// The plant state at rest: x = [q0; θ0; 0; 0] with θ0 = q0 + K_t⁻¹ g(q0) (the spring holds
/// the link against gravity, so q̄(θ0) = q0, eq. 6). q0 [k]; returns [4k].
Eigen::VectorXd equilibrium_state(const Model& model, const VecRef& q0);

}  // namespace psmc
