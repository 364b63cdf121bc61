// Metrics of docs/method.md §9.
#include "psmc/analysis/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "psmc/sim/reference.hpp"

namespace psmc {

MetricsAccumulator::MetricsAccumulator(const MetricsSpec& spec, double T, int k)
    : spec_(spec), T_(T), joints_(static_cast<std::size_t>(k)) {
  has_event_ = spec.event_time >= 0.0;
  n_e_ = has_event_ ? event_sample(spec.event_time, T) : 0;
  n_w_end_ = has_event_ ? n_e_ + std::lround(spec.window / T) : 0;
  for (int j = 0; j < k; ++j) joints_[static_cast<std::size_t>(j)].J = spec.jump.size() > j ? spec.jump[j] : 0.0;
  for (Joint& m : joints_) m.d_abs.assign(static_cast<std::size_t>(std::max(1, spec.chatter_samples + 1)), 0.0);
}

void MetricsAccumulator::add(const VecRef& q_d, const VecRef& q, const VecRef& dq, const VecRef& tau_m,
                             const VecRef& tau_m_cmd, int nr_iterations) {
  // a non-finite sample is the divergence; from n_d on samples are only counted
  if (n_d_ < 0 && !(q_d.allFinite() && q.allFinite() && dq.allFinite() && tau_m.allFinite() && tau_m_cmd.allFinite()))
    n_d_ = n_;
  if (n_d_ >= 0) {
    ++n_;
    return;
  }
  nr_max_ = std::max(nr_max_, nr_iterations);
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const Eigen::Index i = static_cast<Eigen::Index>(j);
    add_joint(joints_[j], n_, q_d[i], q[i], dq[i], tau_m[i], tau_m_cmd[i]);
  }
  ++n_;
}

void MetricsAccumulator::add_joint(Joint& m, long n, double q_d, double q, double dq, double tau_m,
                                   double tau_cmd) const {
  // whole-run metrics; the rate and the chatter of the commanded torque
  const double e = q_d - q;
  m.se += e * e;
  m.peak_tau = std::max(m.peak_tau, std::abs(tau_m));
  m.peak_cmd = std::max(m.peak_cmd, std::abs(tau_cmd));
  m.saturated += tau_m != tau_cmd;
  if (n > 0) m.peak_dtau = std::max(m.peak_dtau, std::abs(tau_cmd - m.tau_prev) / T_);
  if (n > 0) add_chatter(m, n, tau_cmd - m.tau_prev);
  m.tau_prev = tau_cmd;
  if (!has_event_ || n < n_e_) return;
  const bool in_W = n < n_w_end_;
  if (in_W) {
    // W-based metrics: peak |q̇| and sign changes outside the deadband
    m.peak_dq = std::max(m.peak_dq, std::abs(dq));
    if (std::abs(dq) > spec_.dq_deadband) {
      const int s = dq > 0 ? 1 : -1;
      if (m.last_sign != 0 && s != m.last_sign) ++m.changes;
      m.last_sign = s;
    }
  }
  if (m.J == 0.0) return;
  // J-based metrics
  const double absJ = std::abs(m.J), sgn = m.J > 0 ? 1.0 : -1.0;
  if (in_W) m.over = std::max(m.over, (q - q_d) * sgn / absJ * 100.0);
  if (std::abs(q - q_d) > spec_.settle_band * absJ) m.last_out = n;
  // progress against the moving reference, p = 1 − (q_d − q)/J; crossings interpolated linearly
  const double p = 1.0 - (q_d - q) / m.J;
  auto crossing = [&](long n0, double level) {
    if (n == n0) return static_cast<double>(n) * T_;
    const double s = (m.p_prev < level && p > m.p_prev) ? (level - m.p_prev) / (p - m.p_prev) : 1.0;
    return (static_cast<double>(n - 1) + s) * T_;
  };
  if (m.rise == Rise::before_10 && p >= 0.1) {
    m.t10 = crossing(n_e_, 0.1);
    // the 90 % search starts at the sample of the 10 % crossing (n − 1 or n)
    m.n0_90 = std::max(n_e_, static_cast<long>(std::floor(m.t10 / T_ + 1e-9)));
    m.rise = Rise::before_90;
    if (m.n0_90 < n && m.p_prev >= 0.9) {
      m.t90 = static_cast<double>(m.n0_90) * T_;
      m.rise = Rise::done;
    }
  }
  if (m.rise == Rise::before_90 && p >= 0.9) {
    m.t90 = crossing(m.n0_90, 0.9);
    m.rise = Rise::done;
  }
  m.p_prev = p;
}

void MetricsAccumulator::add_chatter(Joint& m, long n, double d) const {
  // tau_m_chatter_amplitude: the last L + 1 changes all alternate → min |d| / 2 over them
  const std::size_t L1 = m.d_abs.size();
  m.d_abs[static_cast<std::size_t>(n) % L1] = std::abs(d);
  m.run = d * m.d_prev < 0.0 ? m.run + 1 : 0;
  m.d_prev = d;
  if (spec_.chatter_samples > 0 && m.run >= spec_.chatter_samples)
    m.chatter = std::max(m.chatter, 0.5 * *std::min_element(m.d_abs.begin(), m.d_abs.end()));
}

RunMetrics MetricsAccumulator::result() const {
  RunMetrics out;
  out.nr_iterations_max = nr_max_;
  out.joints.resize(joints_.size());
  const long N = n_;  // number of samples
  const bool diverged = n_d_ >= 0;
  // W reaches the divergence sample (W is clipped to the run)
  const bool w_diverged = diverged && n_d_ < n_w_end_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const Joint& a = joints_[j];
    JointMetrics& m = out.joints[j];
    // whole-run metrics: not defined once a sample diverged
    m.rms_error_rad = diverged ? nan : N > 0 ? std::sqrt(a.se / static_cast<double>(N)) : 0.0;
    m.peak_tau_m = diverged ? nan : a.peak_tau;
    m.peak_tau_m_commanded = diverged ? nan : a.peak_cmd;
    m.saturated_samples = a.saturated;
    m.peak_dtau_m = diverged ? nan : a.peak_dtau;
    m.tau_m_chatter_amplitude = diverged ? nan : a.chatter;
    if (!has_event_ || n_e_ >= N || (diverged && n_d_ <= n_e_)) continue;
    if (!w_diverged) {
      m.peak_dq_after_event = a.peak_dq;
      m.dq_sign_changes_after_event = a.changes;
    }
    if (a.J == 0.0) continue;
    if (!w_diverged) m.overshoot_pct = a.over;
    // the 90 % crossing was searched on the samples before n_d only
    if (a.rise == Rise::done) m.rise_time_s = a.t90 - a.t10;
    // settling: 0 if never outside the band, null if still outside at the final sample (or diverged)
    if (diverged) continue;
    if (a.last_out < 0) m.settling_time_s = 0.0;
    else if (a.last_out < N - 1) m.settling_time_s = static_cast<double>(a.last_out + 1 - n_e_) * T_;
  }
  return out;
}

RunMetrics compute_metrics(const SampleTrace& tr, const MetricsSpec& spec) {
  MetricsAccumulator acc(spec, tr.T, tr.k());
  for (long n = 0; n < tr.samples(); ++n)
    acc.add(tr.q_d.row(n).transpose(), tr.q.row(n).transpose(), tr.dq.row(n).transpose(), tr.tau_m.row(n).transpose(),
            tr.tau_m_cmd.row(n).transpose(), tr.nr_iterations[static_cast<std::size_t>(n)]);
  return acc.result();
}

void MetricsRecorder::begin(const RunLayout& run) { acc_ = MetricsAccumulator(spec_, run.T, run.k); }

void MetricsRecorder::record(const SampleRecord& s) {
  const int k = static_cast<int>(s.reference.q_d.size());
  // the loop's divergence first, so that the sample it was found at is n_d
  if (s.diverged) acc_.diverge();
  acc_.add(s.reference.q_d, s.x.segment(0, k), s.x.segment(2 * k, k), s.tau_m_applied, s.command.tau_m,
           s.command.nr_iterations);
}

RunMetrics MetricsRecorder::result(const SimResult& run) const {
  RunMetrics m = acc_.result();
  m.health = run.health();
  m.wall_time_s = run.wall_time_s;
  m.faults = run.faults;
  m.non_finite_samples = run.non_finite_samples;
  return m;
}

}  // namespace psmc
