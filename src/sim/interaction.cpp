// Contact and force models on link points as τ_ext = Jᵀ F, and the safety metrics of a run.
#include "psmc/sim/interaction.hpp"

#include <algorithm>
#include <cmath>

namespace psmc {

int find_body(const Model& model, const std::string& name) {
  for (int i = 0; i < model.k; ++i)
    if (model.links[i].body_name == name) return i;
  return -1;
}

Eigen::Vector3d point_position(const Data& data, const BodyPoint& pt) {
  return data.p_w[pt.link] + data.R_w[pt.link] * pt.r;
}

void point_jacobian(const Model& model, const Data& data, const BodyPoint& pt, Eigen::Ref<Eigen::MatrixXd> J) {
  const Eigen::Vector3d p = point_position(data, pt);
  J.setZero();
  // joint i moves the point iff it lies between the base and the body (serial chain)
  for (int i = 0; i <= pt.link && i < model.k; ++i) J.col(i) = data.z_w[i].cross(p - data.p_w[i]);
}

void add_point_force(const Data& data, const BodyPoint& pt, const Eigen::Vector3d& p, const Eigen::Vector3d& F,
                     VecMut tau) {
  // τ_i += (z_i × (p − p_i))ᵀ F
  for (int i = 0; i <= pt.link; ++i) tau[i] += data.z_w[i].cross(p - data.p_w[i]).dot(F);
}

Eigen::Vector3d point_velocity(const Data& data, const BodyPoint& pt, const Eigen::Vector3d& p, const VecRef& dq) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  for (int i = 0; i <= pt.link; ++i) v += data.z_w[i].cross(p - data.p_w[i]) * dq[i];
  return v;
}

std::string to_string(InteractionKind k) {
  switch (k) {
    case InteractionKind::wall: return "wall";
    case InteractionKind::push: return "push";
    case InteractionKind::clamp: return "clamp";
  }
  return "?";
}

InteractionModel::InteractionModel(const Model& model, InteractionSpec spec, double T, long samples)
    : model_(&model),
      spec_(std::move(spec)),
      T_(T),
      data_(model),
      anchor_(spec_.items.size(), Eigen::Vector3d::Zero()),
      latched_(spec_.items.size(), 0),
      energy_(static_cast<std::size_t>(std::max(0L, samples)), std::numeric_limits<double>::quiet_NaN()) {}

void InteractionModel::reset() {
  std::fill(latched_.begin(), latched_.end(), 0);
  std::fill(energy_.begin(), energy_.end(), std::numeric_limits<double>::quiet_NaN());
}

Eigen::Vector3d InteractionModel::force_at(std::size_t i, double t, const Eigen::Vector3d& p,
                                           const Eigen::Vector3d& v) const {
  const Interaction& it = spec_.items[i];
  if (!it.window.contains(t)) return Eigen::Vector3d::Zero();
  switch (it.kind) {
    case InteractionKind::wall: {
      // penetration d and outward normal n of the obstacle
      double d = 0.0;
      Eigen::Vector3d n = it.normal;
      if (it.shape == WallShape::plane) {
        d = n.dot(it.position - p);
      } else {
        const Eigen::Vector3d rel = p - it.position;
        const double dist = rel.norm();
        if (dist <= 0.0) return Eigen::Vector3d::Zero();  // at the centre the normal is undefined
        n = rel / dist;
        d = it.radius - dist;
      }
      if (d <= 0.0) return Eigen::Vector3d::Zero();
      // Kelvin–Voigt normal force, never pulling (no adhesion)
      const double fn = std::max(0.0, it.stiffness * d - it.damping * n.dot(v));
      return fn * n;
    }
    case InteractionKind::push: {
      if (it.profile == PushProfile::constant) return it.force;
      const double s = std::sin(M_PI * (t - it.window.start) / (it.window.end - it.window.start));
      return it.force * s;
    }
    case InteractionKind::clamp: {
      if (!latched_[i]) return Eigen::Vector3d::Zero();
      return -it.stiffness * (p - anchor_[i]) - it.damping * v;
    }
  }
  return Eigen::Vector3d::Zero();
}

void InteractionModel::evaluate(double t, const VecRef& x, VecMut tau) {
  const Model& m = *model_;
  const int k = m.k;
  tau.setZero();
  const auto q = x.segment(0, k);
  const auto dq = x.segment(2 * k, k);
  forward_kinematics(m, data_, q);
  for (std::size_t i = 0; i < spec_.items.size(); ++i) {
    const Interaction& it = spec_.items[i];
    if (!it.window.contains(t)) continue;
    const Eigen::Vector3d p = point_position(data_, it.point);
    // the clamp holds the point where it was at the clamp start
    if (it.kind == InteractionKind::clamp && !latched_[i]) {
      anchor_[i] = p;
      latched_[i] = 1;
    }
    const Eigen::Vector3d v = point_velocity(data_, it.point, p, dq);
    add_point_force(data_, it.point, p, force_at(i, t, p, v), tau);
  }
  // transmission energy at the sample times: the last call at t_n is the sample state
  if (!energy_.empty() && T_ > 0.0) {
    const double r = t / T_;
    const long n = std::lround(r);
    if (n >= 0 && n < static_cast<long>(energy_.size()) && std::abs(r - static_cast<double>(n)) < 1e-9) {
      double e = 0.0;
      for (int j = 0; j < k; ++j) e += 0.5 * m.K_t[j] * (x[k + j] - x[j]) * (x[k + j] - x[j]);
      energy_[static_cast<std::size_t>(n)] = e;
    }
  }
}

Eigen::Vector3d InteractionModel::force(std::size_t i, double t, const VecRef& q, const VecRef& dq) {
  forward_kinematics(*model_, data_, q);
  const BodyPoint& pt = spec_.items[i].point;
  const Eigen::Vector3d p = point_position(data_, pt);
  return force_at(i, t, p, point_velocity(data_, pt, p, dq));
}

Eigen::Vector3d InteractionModel::position(std::size_t i, const VecRef& q) {
  forward_kinematics(*model_, data_, q);
  return point_position(data_, spec_.items[i].point);
}

Eigen::Vector3d InteractionModel::velocity(std::size_t i, const VecRef& q, const VecRef& dq) {
  forward_kinematics(*model_, data_, q);
  const BodyPoint& pt = spec_.items[i].point;
  return point_velocity(data_, pt, point_position(data_, pt), dq);
}

std::optional<Eigen::Vector3d> InteractionModel::anchor(std::size_t i) const {
  if (i >= spec_.items.size() || spec_.items[i].kind != InteractionKind::clamp || !latched_[i]) return std::nullopt;
  return anchor_[i];
}

ExternalTorque make_external_torque(std::shared_ptr<InteractionModel> model) {
  return [m = std::move(model)](double t, const VecRef& x, VecMut tau) { m->evaluate(t, x, tau); };
}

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
    for (long n = 0; n < N; ++n) {
      const double t = static_cast<double>(n) * T;
      q = tr.q.row(n).transpose();
      dq = tr.dq.row(n).transpose();
      const double f = model.force(i, t, q, dq).norm();
      im.force_N[static_cast<std::size_t>(n)] = f;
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
