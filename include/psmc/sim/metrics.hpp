#pragma once
// Metrics of spec §9, per joint and per run, computed on every controller sample (not only
// the logged rows).
#include <Eigen/Core>
#include <optional>
#include <vector>

namespace psmc {

/// Every controller sample of a run (n = 0..N, t_n = n T): the signals the metrics need.
struct SampleTrace {
  double T = 1e-3;             ///< sample period [s]
  Eigen::MatrixXd q_d;         ///< [(N+1)×k] reference q_d(t_n) [rad]
  Eigen::MatrixXd q;           ///< [(N+1)×k] link position q(t_n) of the plant [rad]
  Eigen::MatrixXd dq;          ///< [(N+1)×k] link velocity q̇(t_n) of the plant [rad/s]
  Eigen::MatrixXd tau_m;       ///< [(N+1)×k] motor torque τ_m(n) held on [t_n, t_{n+1}) [N m]
  std::vector<int> nr_iterations;  ///< [N+1] Newton–Raphson steps of each sample
  long samples() const { return static_cast<long>(q.rows()); }
  int k() const { return static_cast<int>(q.cols()); }
  void resize(long n_samples, int k);
};

/// The event the after-event metrics refer to (spec §9).
struct MetricsSpec {
  double event_time = -1.0;   ///< t_e [s]; < 0: no event (the W-based metrics are null)
  Eigen::VectorXd jump;       ///< [k] J per joint (0: no jump; the J-based metrics are null)
  double window = 1.5;        ///< length of W = [t_e, t_e + window) [s]
  double settle_band = 0.02;  ///< settling band as a fraction of |J|
  double dq_deadband = 1e-3;  ///< |q̇| below this is ignored when counting sign changes [rad/s]
};

/// Metrics of one joint; std::nullopt where spec §9 says null.
struct JointMetrics {
  std::optional<double> overshoot_pct;       ///< max_W (q − q_d) sign(J)/|J|·100, floored at 0
  std::optional<double> rise_time_s;         ///< 10 % → 90 % of the jump (linear interpolation between samples)
  std::optional<double> settling_time_s;     ///< from t_e until |q − q_d| ≤ band |J| to the end
  double rms_error_rad = 0.0;                ///< RMS of q_d − q over the run
  double peak_tau_m = 0.0;                   ///< max |τ_m|
  double peak_dtau_m = 0.0;                  ///< max |τ_m(n) − τ_m(n−1)| / T
  std::optional<double> peak_dq_after_event; ///< max_W |q̇|
  std::optional<int> dq_sign_changes_after_event;  ///< sign changes of q̇ over W outside the deadband
};

struct RunMetrics {
  std::vector<JointMetrics> joints;  ///< [k]
  int nr_iterations_max = 0;         ///< largest Newton–Raphson iteration count of the run
  double wall_time_s = 0.0;          ///< wall-clock time of the simulation loop (no I/O)
};

/// Spec §9 on the samples. The event sample is n_e = round(t_e / T); W holds the samples
/// n_e ≤ n < n_e + round(window / T). The progress of a jump is measured against the
/// moving reference: p(n) = 1 − (q_d(n) − q(n)) / J, so a constant pre-event reference gives
/// the usual (q − q_0)/J and a sine (spec §8 `sine`) is handled the same way. Rise time: from
/// the first crossing of p = 0.1 at or after n_e to the first later crossing of p = 0.9
/// (searched to the end of the run). Settling: t_{m+1} − t_e where m ≥ n_e is the last sample with
/// |q − q_d| > band·|J| (0 if none, null if m is the final sample).
RunMetrics compute_metrics(const SampleTrace& trace, const MetricsSpec& spec);

}  // namespace psmc
