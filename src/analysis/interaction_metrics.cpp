// The safety metrics of an interaction run (docs/interaction.md).
#include "psmc/analysis/interaction_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/rigid_body.hpp"

namespace psmc {

bool InteractionMetrics::finite() const {
  auto ok = [](const std::optional<double>& v) { return !v || std::isfinite(*v); };
  for (const auto& it : items)
    if (!std::isfinite(it.peak_force_N) || !std::isfinite(it.impulse_Ns) || !std::isfinite(it.peak_penetration_m) ||
        !ok(it.contact_start_s) || !ok(it.contact_end_s))
      return false;
  for (const auto& j : joints)
    if (!std::isfinite(j.error_at_release_rad) || !std::isfinite(j.peak_error_after_release_rad) ||
        !std::isfinite(j.peak_dq_after_release) ||
        !std::isfinite(j.peak_tau_m_after_release) || !ok(j.overshoot_after_release_rad) ||
        !ok(j.settling_time_after_release_s))
      return false;
  return std::isfinite(peak_transmission_energy_J) && ok(release_time_s) && ok(transmission_energy_at_release_J) &&
         ok(peak_point_speed_after_release) && ok(peak_dq_after_release) && ok(peak_tau_m_after_release) && ok(peak_error_after_release_rad) &&
         ok(overshoot_after_release_rad) && ok(settling_time_after_release_s);
}

InteractionMetrics compute_interaction_metrics(InteractionModel& model, const SampleTrace& tr) {
  InteractionMetrics out;
  const InteractionSpec& spec = model.spec();
  out.settle_band_rad = spec.settle_band;
  const long N = tr.samples();
  const int k = tr.k();
  const double T = tr.T;
  Eigen::VectorXd q(k), dq(k);
  // contact force of every item at every sample
  long n_release = -1;
  bool released = true;
  for (std::size_t i = 0; i < spec.items.size(); ++i) {
    const Interaction& it = spec.items[i];
    InteractionItemMetrics im;
    im.name = it.name;
    im.kind = it.kind;
    long first = -1, last = -1;
    const auto anchor = model.anchor(i);
    im.force_N.assign(static_cast<std::size_t>(N), 0.0);
    im.speed_mps.assign(static_cast<std::size_t>(N), 0.0);
    for (long n = 0; n < N; ++n) {
      const double t = static_cast<double>(n) * T;
      q = tr.q.row(n).transpose();
      dq = tr.dq.row(n).transpose();
      const double f = model.force(i, t, q, dq).norm();
      im.force_N[static_cast<std::size_t>(n)] = f;
      im.speed_mps[static_cast<std::size_t>(n)] = model.velocity(i, q, dq).norm();
      if (!(f == 0.0)) {  // NaN counts as contact, so that a diverged run is not reported as released
        if (first < 0) first = n;
        last = n;
      }
      im.peak_force_N = std::max(im.peak_force_N, f);
      if (std::isnan(f)) im.peak_force_N = f;
      im.impulse_Ns += f * T;
      // how deep the point went: into the obstacle, or away from the clamp anchor
      if (it.window.contains(t)) {
        const Eigen::Vector3d p = model.position(i, q);
        double depth = 0.0;
        if (it.kind == InteractionKind::wall)
          depth = it.shape == WallShape::plane ? it.normal.dot(it.position - p) : it.radius - (p - it.position).norm();
        else if (it.kind == InteractionKind::clamp && anchor)
          depth = (p - *anchor).norm();
        if (std::isnan(depth)) im.peak_penetration_m = depth;
        else im.peak_penetration_m = std::max(im.peak_penetration_m, depth);
      }
    }
    if (first >= 0) im.contact_start_s = static_cast<double>(first) * T;
    if (last >= 0 && last + 1 < N) {
      im.contact_end_s = static_cast<double>(last + 1) * T;
      n_release = std::max(n_release, last + 1);
    } else if (last >= 0) {
      released = false;  // still in contact at the end of the run
    }
    out.items.push_back(im);
  }
  // energy over the run
  const auto& E = model.energy_record();
  for (double e : E)
    if (std::isfinite(e)) out.peak_transmission_energy_J = std::max(out.peak_transmission_energy_J, e);
  if (!released || n_release < 0) return out;

  // after the release
  const double t_r = static_cast<double>(n_release) * T;
  out.release_time_s = t_r;
  if (n_release < static_cast<long>(E.size())) out.transmission_energy_at_release_J = E[static_cast<std::size_t>(n_release)];
  if (out.transmission_energy_at_release_J && std::isnan(*out.transmission_energy_at_release_J))
    out.transmission_energy_at_release_J.reset();
  out.joints.resize(static_cast<std::size_t>(k));
  double dq_max = 0.0, tau_max = 0.0, os_max = 0.0, settle_max = 0.0, err_max = 0.0;
  bool any_os = false, all_settle = true;
  for (int j = 0; j < k; ++j) {
    InteractionJointMetrics& jm = out.joints[static_cast<std::size_t>(j)];
    const double e_r = tr.q_d(n_release, j) - tr.q(n_release, j);
    jm.error_at_release_rad = e_r;
    double os = 0.0;
    long m_out = -1;
    for (long n = n_release; n < N; ++n) {
      jm.peak_dq_after_release = std::max(jm.peak_dq_after_release, std::abs(tr.dq(n, j)));
      jm.peak_tau_m_after_release = std::max(jm.peak_tau_m_after_release, std::abs(tr.tau_m(n, j)));
      const double e = tr.q_d(n, j) - tr.q(n, j);
      jm.peak_error_after_release_rad = std::max(jm.peak_error_after_release_rad, std::abs(e));
      // past the target: the error changed sign relative to the one at release
      os = std::max(os, e_r > 0 ? -e : e);
      if (!(std::abs(e) <= spec.settle_band)) m_out = n;
    }
    if (std::abs(e_r) > spec.settle_band) {
      jm.overshoot_after_release_rad = os;
      os_max = std::max(os_max, os);
      any_os = true;
    }
    if (m_out < 0) jm.settling_time_after_release_s = 0.0;
    else if (m_out + 1 < N) jm.settling_time_after_release_s = static_cast<double>(m_out + 1) * T - t_r;
    if (jm.settling_time_after_release_s) settle_max = std::max(settle_max, *jm.settling_time_after_release_s);
    else all_settle = false;
    dq_max = std::max(dq_max, jm.peak_dq_after_release);
    tau_max = std::max(tau_max, jm.peak_tau_m_after_release);
    err_max = std::max(err_max, jm.peak_error_after_release_rad);
  }
  out.peak_error_after_release_rad = err_max;
  out.peak_dq_after_release = dq_max;
  out.peak_tau_m_after_release = tau_max;
  if (any_os) out.overshoot_after_release_rad = os_max;
  if (all_settle) out.settling_time_after_release_s = settle_max;
  // Cartesian speed of the first item's point after the release
  if (!spec.items.empty()) {
    double vmax = 0.0;
    for (long n = n_release; n < N; ++n) {
      q = tr.q.row(n).transpose();
      dq = tr.dq.row(n).transpose();
      vmax = std::max(vmax, model.velocity(0, q, dq).norm());
    }
    out.peak_point_speed_after_release = vmax;
  }
  return out;
}

}  // namespace psmc
