// `interaction:` of a scenario file → InteractionSpec, with every check before a run; and the
// "interaction" object of metrics.json.
#include "psmc/experiments/interaction_file.hpp"

#include <cmath>

#include "psmc/experiments/sim_output.hpp"

namespace psmc::io {

namespace {

// "shoulder, shoulder_yoke, …" for messages.
std::string body_names(const Model& model) {
  std::string s;
  for (int i = 0; i < model.k; ++i) {
    if (i) s.append(", ");
    s.append(model.links[i].body_name);
  }
  return s;
}

// A finite number ≥ 0 (> 0 when strict).
double non_negative(const YamlCursor& c, bool strict) {
  const double v = c.as_double();
  if (!std::isfinite(v) || v < 0.0 || (strict && v == 0.0))
    c.fail(strict ? "must be a finite value > 0" : "must be a finite value >= 0");
  return v;
}

Eigen::Vector3d vec3(const YamlCursor& c) {
  const Eigen::VectorXd v = c.as_vector(3, false);
  return v;
}

// [start, end] or {start, end}; end may be .inf.
TimeWindow parse_window(const YamlCursor& c, double duration) {
  TimeWindow w;
  if (c.node.IsSequence()) {
    if (c.node.size() != 2) c.fail("expected [start, end] in seconds (end may be .inf)");
    w.start = c[0].as_double();
    w.end = c[1].as_double();
  } else if (c.node.IsMap()) {
    c.only_keys({"start", "end"});
    if (c.has("start")) w.start = c["start"].as_double();
    if (c.has("end")) w.end = c["end"].as_double();
  } else {
    c.fail("expected [start, end] or {start, end} in seconds (end may be .inf)");
  }
  if (!std::isfinite(w.start)) c.fail("the start must be a finite time [s]");
  if (w.start < 0.0) c.fail("the window starts in the past (start < 0 s)");
  if (!(w.end > w.start)) c.fail("the window ends before it starts (end must be > start)");
  if (w.start >= duration) c.fail("the window starts at or after the end of the run (duration)");
  return w;
}

Interaction parse_item(const YamlCursor& c, const Model& model, double duration, std::size_t index) {
  c.require_map();
  Interaction it;
  const std::string type = c.required("type").as_string();
  if (type == "wall") {
    it.kind = InteractionKind::wall;
    c.only_keys({"type", "name", "body", "point", "window", "shape", "position", "normal", "radius", "stiffness",
                 "damping"});
  } else if (type == "push") {
    it.kind = InteractionKind::push;
    c.only_keys({"type", "name", "body", "point", "window", "force", "profile"});
  } else if (type == "clamp") {
    it.kind = InteractionKind::clamp;
    c.only_keys({"type", "name", "body", "point", "window", "stiffness", "damping"});
  } else {
    c["type"].fail("expected wall, push or clamp, got '" + type + "'");
  }
  if (c.has("name")) it.name = c["name"].as_string();
  else {
    it.name = type;
    if (index > 0) it.name.append(" ").append(std::to_string(index + 1));
  }
  // the body point
  it.point.body = c.required("body").as_string();
  it.point.link = find_body(model, it.point.body);
  if (it.point.link < 0)
    c["body"].fail("unknown body '" + it.point.body + "'; the moving links of this robot are: " + body_names(model));
  if (c.has("point")) it.point.r = vec3(c["point"]);
  // the window: the whole run unless given; a push and a clamp need an end
  if (c.has("window")) it.window = parse_window(c["window"], duration);
  if (it.kind != InteractionKind::wall && !c.has("window"))
    c.fail("a " + type + " needs window: [start, end] (when it acts)");
  if (it.kind != InteractionKind::wall && !std::isfinite(it.window.end))
    c["window"].fail("a " + type + " needs a finite end");
  switch (it.kind) {
    case InteractionKind::wall: {
      const std::string shape = c.has("shape") ? c["shape"].as_string() : "plane";
      if (shape == "plane") it.shape = WallShape::plane;
      else if (shape == "sphere") it.shape = WallShape::sphere;
      else c["shape"].fail("expected plane or sphere, got '" + shape + "'");
      it.position = vec3(c.required("position"));
      if (it.shape == WallShape::plane) {
        if (c.has("radius")) c["radius"].fail("a plane has no radius (shape: sphere has)");
        const Eigen::Vector3d n = vec3(c.required("normal"));
        if (!(n.norm() > 1e-12)) c["normal"].fail("the plane normal must be a non-zero vector");
        it.normal = n.normalized();
      } else {
        if (c.has("normal")) c["normal"].fail("a sphere has no normal (shape: plane has)");
        it.radius = non_negative(c.required("radius"), true);
      }
      it.stiffness = non_negative(c.required("stiffness"), true);
      it.damping = c.has("damping") ? non_negative(c["damping"], false) : 0.0;
      break;
    }
    case InteractionKind::push: {
      it.force = vec3(c.required("force"));
      const std::string prof = c.has("profile") ? c["profile"].as_string() : "constant";
      if (prof == "constant") it.profile = PushProfile::constant;
      else if (prof == "half_sine") it.profile = PushProfile::half_sine;
      else c["profile"].fail("expected constant or half_sine, got '" + prof + "'");
      break;
    }
    case InteractionKind::clamp:
      it.stiffness = non_negative(c.required("stiffness"), true);
      it.damping = c.has("damping") ? non_negative(c["damping"], false) : 0.0;
      break;
  }
  return it;
}

}  // namespace

InteractionSpec parse_interaction(const YamlCursor& c, const Model& model, double duration) {
  InteractionSpec spec;
  YamlCursor list = c;
  if (c.node.IsMap()) {
    c.only_keys({"settle_band", "items"});
    if (c.has("settle_band")) spec.settle_band = non_negative(c["settle_band"], true);
    list = c.required("items");
  }
  if (!list.node.IsSequence()) list.fail("expected a list of interactions ({type: wall|push|clamp, ...})");
  for (std::size_t i = 0; i < list.node.size(); ++i) spec.items.push_back(parse_item(list[i], model, duration, i));
  return spec;
}

}  // namespace psmc::io

// ---- metrics.json -------------------------------------------------------------------------

namespace psmc::io {

void write_interaction_metrics(JsonWriter& w, const InteractionMetrics& m) {
  w.begin_object();
  w.key("items").begin_array();
  for (const InteractionItemMetrics& it : m.items) {
    w.begin_object();
    w.field("name", it.name);
    w.field("type", to_string(it.kind));
    w.field("peak_force_N", it.peak_force_N);
    w.field("impulse_Ns", it.impulse_Ns);
    w.field("contact_start_s", it.contact_start_s);
    w.field("contact_end_s", it.contact_end_s);
    w.field("peak_penetration_m", it.peak_penetration_m);
    w.end_object();
  }
  w.end_array();
  w.field("settle_band_rad", m.settle_band_rad);
  w.field("release_time_s", m.release_time_s);
  w.field("transmission_energy_at_release_J", m.transmission_energy_at_release_J);
  w.field("peak_transmission_energy_J", m.peak_transmission_energy_J);
  w.field("peak_point_speed_after_release", m.peak_point_speed_after_release);
  w.field("peak_dq_after_release", m.peak_dq_after_release);
  w.field("peak_tau_m_after_release", m.peak_tau_m_after_release);
  w.field("peak_error_after_release_rad", m.peak_error_after_release_rad);
  w.field("overshoot_after_release_rad", m.overshoot_after_release_rad);
  w.field("settling_time_after_release_s", m.settling_time_after_release_s);
  w.key("joints").begin_array();
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    const InteractionJointMetrics& jm = m.joints[j];
    w.begin_object();
    w.field("joint", static_cast<int>(j + 1));
    w.field("error_at_release_rad", jm.error_at_release_rad);
    w.field("peak_error_after_release_rad", jm.peak_error_after_release_rad);
    w.field("peak_dq_after_release", jm.peak_dq_after_release);
    w.field("peak_tau_m_after_release", jm.peak_tau_m_after_release);
    w.field("overshoot_after_release_rad", jm.overshoot_after_release_rad);
    w.field("settling_time_after_release_s", jm.settling_time_after_release_s);
    w.end_object();
  }
  w.end_array();
  w.end_object();
}

}  // namespace psmc::io
