// Contact and force models on link points as τ_ext = Jᵀ F, and the safety metrics of a run.
#include "psmc/sim/interaction.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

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

std::string obstacles_mjcf(const Model& model, const InteractionSpec& spec, const VecRef& q) {
  Data d(model);
  forward_kinematics(model, d, q);
  auto v3 = [](const Eigen::Vector3d& v) {
    char b[96];
    std::snprintf(b, sizeof b, "%.9g %.9g %.9g", v.x(), v.y(), v.z());
    return std::string(b);
  };
  std::string x;
  for (std::size_t i = 0; i < spec.items.size(); ++i) {
    const Interaction& it = spec.items[i];
    const std::string name = "obstacle" + std::to_string(i + 1);
    const std::string visual = "\" contype=\"0\" conaffinity=\"0\"/>\n";
    if (it.kind == InteractionKind::wall && it.shape == WallShape::plane) {
      // a 1.2 m square, 2 cm thick, on the obstacle's side of the plane
      const Eigen::Vector3d n = it.normal.normalized();
      x += "    <geom name=\"" + name + "\" type=\"box\" size=\"0.6 0.6 0.01\" pos=\"" + v3(it.position - 0.01 * n) +
           "\" zaxis=\"" + v3(n) + "\" rgba=\"0.3 0.5 0.8 0.5" + visual;
    } else if (it.kind == InteractionKind::wall) {
      x += "    <geom name=\"" + name + "\" type=\"sphere\" size=\"" + std::to_string(it.radius) + "\" pos=\"" +
           v3(it.position) + "\" rgba=\"0.3 0.5 0.8 0.5" + visual;
    } else {
      // the hand of a clamp or a push, where the point is at q
      const Eigen::Vector3d p = point_position(d, it.point);
      x += "    <geom name=\"" + name + "\" type=\"sphere\" size=\"0.04\" pos=\"" + v3(p) + "\" rgba=\"0.9 0.7 0.6 0.8" + visual;
      if (it.kind == InteractionKind::push && it.force.norm() > 0.0) {
        const Eigen::Vector3d from = p - 0.25 * it.force.normalized();
        x += "    <geom name=\"" + name + "_push\" type=\"capsule\" size=\"0.01\" fromto=\"" + v3(from) + " " + v3(p) +
             "\" rgba=\"0.9 0.3 0.2 0.8" + visual;
      }
    }
  }
  return x;
}

}  // namespace psmc
