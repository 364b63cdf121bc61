#pragma once
// Metrics of docs/method.md §9, per joint and per run, computed on every controller sample (not only
// the logged rows).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "psmc/fwd.hpp"
#include "psmc/sim/recorder.hpp"
#include "psmc/sim/simulation.hpp"

namespace psmc {

/// The event the after-event metrics refer to (docs/method.md §9).
struct MetricsSpec {
  double event_time = -1.0;   ///< t_e [s]; < 0: no event (the W-based metrics are null)
  Eigen::VectorXd jump;       ///< [k] J per joint (0: no jump; the J-based metrics are null)
  double window = 1.5;        ///< length of W = [t_e, t_e + window) [s]
  double settle_band = 0.02;  ///< settling band as a fraction of |J|
  double dq_deadband = 1e-3;  ///< |q̇| below this is ignored when counting sign changes [rad/s]
  int chatter_samples = 30;   ///< L of tau_m_chatter_amplitude (the oscillation detector's default samples)
};

/// Metrics of one joint; std::nullopt where docs/method.md §9 says null.
struct JointMetrics {
  std::optional<double> overshoot_pct;       ///< max_W (q − q_d) sign(J)/|J|·100, floored at 0
  std::optional<double> rise_time_s;         ///< 10 % → 90 % of the jump (linear interpolation between samples)
  std::optional<double> settling_time_s;     ///< from t_e until |q − q_d| ≤ band |J| to the end
  double rms_error_rad = 0.0;                ///< RMS of q_d − q over the run (NaN if the run diverged)
  double peak_tau_m = 0.0;                   ///< max |τ_m| applied by the actuator (NaN if the run diverged)
  double peak_tau_m_commanded = 0.0;         ///< max |τ_m| commanded by the controller (NaN if the run diverged)
  long saturated_samples = 0;                ///< samples whose commanded τ_m the actuator limits clamped
  double peak_dtau_m = 0.0;                  ///< max |τ_m(n) − τ_m(n−1)| / T, commanded (NaN if the run diverged)
  std::optional<double> peak_dq_after_event; ///< max_W |q̇|
  std::optional<int> dq_sign_changes_after_event;  ///< sign changes of q̇ over W outside the deadband
  /// Largest A such that τ_m alternated (d_n d_{n−1} < 0, d_n = τ_m(n) − τ_m(n−1)) with every
  /// |d| ≥ 2A at L = chatter_samples consecutive samples [N m]; 0 if never. The oscillation
  /// detector with samples = L fires exactly when this reaches its threshold A_i.
  double tau_m_chatter_amplitude = 0.0;
};

struct RunMetrics {
  std::vector<JointMetrics> joints;  ///< [k]
  RunHealth health;                  ///< status, first fault and first divergence (the simulator's)
  int nr_iterations_max = 0;         ///< largest Newton–Raphson iteration count of the run
  std::uint32_t faults = 0;          ///< controller fault bits latched at the end of the run (Fault)
  long non_finite_samples = 0;       ///< samples with a non-finite q_d, q, q̇ or τ_m
  double wall_time_s = 0.0;          ///< wall-clock time of the simulation loop (no I/O)
  int substeps = 0;                  ///< RK4 sub-steps per sample of the run (0: dopri5), set by run_scenario
};

/// docs/method.md §9 computed on the fly, one controller sample at a time, in O(k) memory: the
/// simulator feeds every sample n = 0..N to it, so a run of any length (the one-hour soak)
/// keeps no per-sample trace. Same definitions as compute_metrics() below (which feeds a
/// stored trace through it). add() does not allocate.
///
/// Divergence (docs/simulator.md, "Metrics of a failed run"): the first sample with a non-finite
/// q_d, q, q̇ or τ_m, or the sample declared by diverge(), is the divergence sample n_d. It and the
/// samples after it are counted but not used, and result() gives null (NaN for the whole-run
/// numbers rms_error_rad, peak_tau_m, peak_dtau_m) for every metric whose samples reach n_d:
/// the whole-run ones and settling always; overshoot and the W-based ones when W reaches n_d; the
/// rise time when its 90 % crossing was not found before n_d.
class MetricsAccumulator {
 public:
  MetricsAccumulator() = default;
  /// For k joints sampled at period T [s]; spec.jump may be empty (no jump on any joint).
  MetricsAccumulator(const MetricsSpec& spec, double T, int k);
  /// Sample n = samples(): q_d, q, q̇, the applied and the commanded τ_m [k] each, and its
  /// Newton–Raphson step count. The chatter and peak_dtau_m use the commanded τ_m (the
  /// controller's output, what the oscillation detector sees).
  void add(const VecRef& q_d, const VecRef& q, const VecRef& dq, const VecRef& tau_m,
           const VecRef& tau_m_cmd, int nr_iterations);
  long samples() const { return n_; }
  /// Declares the next sample (index samples()) the divergence sample, unless one is already set.
  void diverge() {
    if (n_d_ < 0) n_d_ = n_;
  }
  /// The divergence sample n_d; < 0 while the run has not diverged.
  long divergence_sample() const { return n_d_; }
  /// The metrics of the samples added so far (the last one added is the final sample N).
  RunMetrics result() const;

 private:
  /// Rise-time search of one joint: 10 % crossing, then 90 % crossing (docs/method.md §9).
  enum class Rise { before_10, before_90, done };
  struct Joint {
    double J = 0.0;             // jump (0: the J-based metrics are null)
    double se = 0.0;            // Σ (q_d − q)²
    double peak_tau = 0.0, peak_dtau = 0.0, tau_prev = 0.0;
    double peak_cmd = 0.0;      // max |τ_m commanded|
    long saturated = 0;         // samples with applied ≠ commanded
    double peak_dq = 0.0;       // max_W |q̇|
    int changes = 0, last_sign = 0;
    double over = 0.0;          // max_W (q − q_d) sgn(J)/|J|·100
    Rise rise = Rise::before_10;
    long n0_90 = 0;             // first sample of the 90 % search
    double t10 = 0.0, t90 = -1.0;
    double p_prev = 0.0;        // progress at the previous sample
    long last_out = -1;         // last sample n ≥ n_e outside the settling band
    double d_prev = 0.0;        // τ_m(n−1) − τ_m(n−2)
    long run = 0;               // consecutive alternations of τ_m ending at n
    std::vector<double> d_abs;  // [L + 1] ring of |τ_m(n) − τ_m(n−1)|
    double chatter = 0.0;       // tau_m_chatter_amplitude so far
  };
  void add_joint(Joint& jm, long n, double q_d, double q, double dq, double tau_m, double tau_cmd) const;
  void add_chatter(Joint& jm, long n, double d) const;
  MetricsSpec spec_;
  double T_ = 1e-3;
  bool has_event_ = false;
  long n_e_ = 0, n_w_end_ = 0;  // event sample, end of W (exclusive, before clipping to N + 1)
  long n_ = 0;                  // samples added
  long n_d_ = -1;               // divergence sample (< 0: none)
  int nr_max_ = 0;
  std::vector<Joint> joints_;   // [k]
};

/// docs/method.md §9 on the samples. The event sample is n_e = round(t_e / T); W holds the samples
/// n_e ≤ n < n_e + round(window / T). The progress of a jump is measured against the
/// moving reference: p(n) = 1 − (q_d(n) − q(n)) / J, so a constant pre-event reference gives
/// the usual (q − q_0)/J and a sine (docs/method.md §8 `sine`) is handled the same way. Rise time: from
/// the first crossing of p = 0.1 at or after n_e to the first later crossing of p = 0.9
/// (searched to the end of the run). Settling: t_{m+1} − t_e where m ≥ n_e is the last sample with
/// |q − q_d| > band·|J| (0 if none, null if m is the final sample).
RunMetrics compute_metrics(const SampleTrace& trace, const MetricsSpec& spec);

/// The metrics as a recorder of the run (sim/recorder.hpp): a MetricsAccumulator fed every sample
/// as the loop produces it, with the divergence the loop found.
class MetricsRecorder final : public Recorder {
 public:
  explicit MetricsRecorder(const MetricsSpec& spec) : spec_(spec) {}
  void begin(const RunLayout& run) override;
  void record(const SampleRecord& sample) override;
  /// The metrics of the samples recorded, with the run's health, faults, non-finite count and
  /// wall time from `run` (the result the loop returned).
  RunMetrics result(const SimResult& run) const;

 private:
  MetricsSpec spec_;
  MetricsAccumulator acc_;
};

}  // namespace psmc
