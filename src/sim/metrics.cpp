// Metrics of spec §9.
#include "psmc/sim/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "psmc/sim/reference.hpp"

namespace psmc {

void SampleTrace::resize(long n_samples, int k) {
  q_d.setZero(n_samples, k);
  q.setZero(n_samples, k);
  dq.setZero(n_samples, k);
  tau_m.setZero(n_samples, k);
  nr_iterations.assign(static_cast<std::size_t>(n_samples), 0);
}

namespace {

// First time at or after sample n0 where the progress p(n) reaches level (interpolated); < 0 if never.
double crossing_time(const SampleTrace& tr, int j, double J, long n0, double level) {
  const long N = tr.samples();
  auto progress = [&](long n) { return 1.0 - (tr.q_d(n, j) - tr.q(n, j)) / J; };
  for (long n = n0; n < N; ++n) {
    const double p = progress(n);
    if (p >= level) {
      if (n == n0) return static_cast<double>(n) * tr.T;
      // linear interpolation between t_{n−1} and t_n
      const double p0 = progress(n - 1);
      const double s = (p0 < level && p > p0) ? (level - p0) / (p - p0) : 1.0;
      return (static_cast<double>(n - 1) + s) * tr.T;
    }
  }
  return -1.0;
}

}  // namespace

RunMetrics compute_metrics(const SampleTrace& tr, const MetricsSpec& spec) {
  RunMetrics out;
  const long N = tr.samples();
  const int k = tr.k();
  out.joints.resize(static_cast<std::size_t>(k));
  for (int v : tr.nr_iterations) out.nr_iterations_max = std::max(out.nr_iterations_max, v);
  const bool has_event = spec.event_time >= 0.0;
  const long n_e = has_event ? event_sample(spec.event_time, tr.T) : 0;
  const long n_w_end = has_event ? std::min(N, n_e + std::lround(spec.window / tr.T)) : 0;
  for (int j = 0; j < k; ++j) {
    JointMetrics& m = out.joints[static_cast<std::size_t>(j)];
    // whole-run metrics
    double se = 0.0;
    for (long n = 0; n < N; ++n) {
      const double e = tr.q_d(n, j) - tr.q(n, j);
      se += e * e;
      m.peak_tau_m = std::max(m.peak_tau_m, std::abs(tr.tau_m(n, j)));
      if (n > 0) m.peak_dtau_m = std::max(m.peak_dtau_m, std::abs(tr.tau_m(n, j) - tr.tau_m(n - 1, j)) / tr.T);
    }
    m.rms_error_rad = N > 0 ? std::sqrt(se / static_cast<double>(N)) : 0.0;
    if (!has_event || n_e >= N) continue;
    // W-based metrics: peak |q̇| and sign changes outside the deadband
    double peak = 0.0;
    int changes = 0, last_sign = 0;
    for (long n = n_e; n < n_w_end; ++n) {
      const double v = tr.dq(n, j);
      peak = std::max(peak, std::abs(v));
      if (std::abs(v) <= spec.dq_deadband) continue;
      const int s = v > 0 ? 1 : -1;
      if (last_sign != 0 && s != last_sign) ++changes;
      last_sign = s;
    }
    m.peak_dq_after_event = peak;
    m.dq_sign_changes_after_event = changes;
    // J-based metrics
    const double J = spec.jump.size() > j ? spec.jump[j] : 0.0;
    if (J == 0.0) continue;
    const double sgn = J > 0 ? 1.0 : -1.0;
    double over = 0.0;
    for (long n = n_e; n < n_w_end; ++n) over = std::max(over, (tr.q(n, j) - tr.q_d(n, j)) * sgn / std::abs(J) * 100.0);
    m.overshoot_pct = over;
    const double t10 = crossing_time(tr, j, J, n_e, 0.1);
    if (t10 >= 0.0) {
      const long n10 = static_cast<long>(std::floor(t10 / tr.T + 1e-9));
      const double t90 = crossing_time(tr, j, J, std::max(n_e, n10), 0.9);
      if (t90 >= 0.0) m.rise_time_s = t90 - t10;
    }
    long last_out = -1;
    for (long n = n_e; n < N; ++n)
      if (std::abs(tr.q(n, j) - tr.q_d(n, j)) > spec.settle_band * std::abs(J)) last_out = n;
    if (last_out < 0) m.settling_time_s = 0.0;
    else if (last_out < N - 1) m.settling_time_s = static_cast<double>(last_out + 1 - n_e) * tr.T;
  }
  return out;
}

}  // namespace psmc
