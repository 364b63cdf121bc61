#pragma once
// The sampled closed loop (docs/method.md §6): sensors → controller → τ_m held → plant, with the
// samples handed to recorders. One run, T = the controller's period (ControllerParams::T):
//   for n = 0..N (t_n = n T from the index, N = round(duration / T)):
//     sensors read x(t_n); q_d, q̇_d at sample n; the controller computes τ_m(n);
//     the sample is recorded; x is advanced to t_{n+1} with τ_m(n) held (n < N).
// A controller in continuous form with states (ContinuousForm, psmc/control/controller_forms.hpp)
// is instead integrated with the plant: y = [x; z], the controller is evaluated at every integrator
// stage with ideal sensors, and T only sets the output grid. Both steps are sim/closed_loop.hpp's.
//
// The plant is any psmc::Plant (sim/plant.hpp), made by make_plant from SimOptions::plant: ours
// (the default) or MuJoCo's. The loop does not know which.
#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/sim/plant.hpp"
#include "psmc/sim/recorder.hpp"
#include "psmc/sim/reference.hpp"
#include "psmc/sim/sensors.hpp"

namespace psmc {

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
  double duration = 1.0;      ///< run length [s]; N = round(duration / T) samples after t = 0
  PlantOptions plant;         ///< which plant, its integrator and sub-steps (make_plant)
  SensorParams sensors;       ///< default: ideal
  int log_every = 1;          ///< log row every log_every samples (sample 0 always)
  /// Keep the logged rows in SimResult::log (false: no in-memory log, e.g. when a recorder
  /// streams the rows to a file).
  bool keep_log = true;
  /// Keep every sample in SimResult::trace ([N+1] rows, ~130 bytes per sample for k = 4): for
  /// plots and analyses that need the samples. false: no trace (memory independent of the
  /// run length; the metrics are computed on the fly either way).
  bool keep_trace = true;
  /// Further recorders (not owned; they must outlive the run), handed every sample after the
  /// built-in log and trace, e.g. a LogStreamRecorder writing a CSV file as the run goes.
  std::vector<Recorder*> recorders;
  /// Divergence test applied to the plant state of every sample (RunHealth, RunStatus::diverged).
  DivergenceLimits divergence;
  /// Polled at every sample boundary: once it reads true the run ends after the current sample
  /// (RunHealth::interrupted; the metrics cover the samples run). A signal handler may set it.
  const std::atomic<bool>* stop = nullptr;
};

/// Outcome of a run (docs/simulator.md, "Run status"): ok; faulted (the controller latched a
/// fault, the plant stayed within its limits); diverged (the plant state became non-finite or left
/// the divergence limits of SimOptions::divergence, whether or not the controller noticed).
enum class RunStatus { ok, faulted, diverged };
/// "ok", "faulted", "diverged" (the metrics.json value).
const char* to_string(RunStatus s);

/// When and how a run failed; every field unset in a healthy run.
struct RunHealth {
  RunStatus status = RunStatus::ok;
  std::optional<long> fault_sample;         ///< first sample n whose update latched a controller fault
  std::optional<double> fault_time_s;       ///< its time t_n [s]
  std::optional<long> divergence_sample;    ///< first diverged sample n
  std::optional<double> divergence_time_s;  ///< its time t_n [s]
  std::string divergence;                   ///< what diverged first, e.g. "q3 = 4.5 rad outside [-3.14, 3.14] +- 1 rad"
  bool interrupted = false;                 ///< the run was stopped early (SimOptions::stop)
  long samples_run = 0;                     ///< samples computed (N + 1 unless interrupted)
};

struct SimResult {
  std::string controller;      ///< controller.name()
  SimLog log;                  ///< logged rows (SimOptions::keep_log; else 0 rows)
  SampleTrace trace;           ///< every sample (SimOptions::keep_trace; else 0 rows)
  Eigen::VectorXd x_final;     ///< [4k] plant state at t_N
  double wall_time_s = 0.0;    ///< the loop only (allocation of the result before, metrics after)
  int nr_iterations_max = 0;   ///< largest Newton–Raphson step count of any sample
  long non_finite_samples = 0; ///< samples with a non-finite q_d, q, q̇ or τ_m (0 in a healthy run)
  std::uint32_t faults = 0;    ///< controller fault bits latched at the end
  long integrator_steps = 0;   ///< dopri5 accepted steps (0 for RK4)
  RunHealth run_health;        ///< status, first fault, first divergence, interruption
  const RunHealth& health() const { return run_health; }
};

/// Owns the plant, the sensor model and every buffer of the loop for one model and options.
class Simulator {
 public:
  /// Throws InputError for invalid options (make_plant's included).
  Simulator(const Model& model, const SimOptions& opt);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;
  /// τ_ext(t, x) hook of the plant (contacts, pushes); empty: 0.
  void set_external_torque(ExternalTorque f) { plant_->set_external_torque(std::move(f)); }
  /// The plant in use (make_plant(model, options().plant)).
  Plant& plant() { return *plant_; }
  const SimOptions& options() const { return opt_; }

  /// Runs the closed loop from x0 [4k] at the controller's period T = controller.period();
  /// resets the controller first (controller.reset with the sensors at t = 0). Every sample goes
  /// to the recorders (the built-in log and trace, then SimOptions::recorders and `extra`, e.g. a
  /// MetricsRecorder) as it is produced. Throws InputError if ref.k() or x0 do not match the
  /// model, T is not > 0, or the continuous form is combined with non-ideal sensors or the
  /// MuJoCo plant.
  SimResult run(Controller& controller, const ReferenceTrajectory& ref, const VecRef& x0,
                const std::vector<Recorder*>& extra = {});

 private:
  const Model* model_;
  SimOptions opt_;
  std::unique_ptr<Plant> plant_;
  SensorModel sensors_;
};

/// The plant state at rest: x = [q0; θ0; 0; 0] with θ0 = q0 + K_t⁻¹ g(q0) (the spring holds
/// the link against gravity, so q̄(θ0) = q0, eq. 6). q0 [k]; returns [4k].
Eigen::VectorXd equilibrium_state(const Model& model, const VecRef& q0);

}  // namespace psmc
