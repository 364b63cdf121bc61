// URDF chain + actuator YAML → Model.
#include "psmc/io/robot_files.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/paths.hpp"
#include "psmc/io/yaml_util.hpp"

namespace psmc::io {

std::string models_dir() { return data_dir("PSMC_MODELS_DIR", "models", "compact4.urdf"); }
std::string default_urdf() { return models_dir() + "/compact4.urdf"; }
std::string default_actuators() { return models_dir() + "/compact4.yaml"; }

namespace {

// Collects urdfdom's console messages so they can be put into our error.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};

Eigen::Matrix3d rotation(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}
Eigen::Vector3d vec(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

// A rigid body accumulated in some frame: mass, centre of mass, inertia about the CoM.
struct Body {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

// Inertial of a URDF link expressed in a frame (R, p) relative to which the link frame sits.
// Each link must be physically sane on its own: mass >= 0 and finite, inertia finite, positive
// semi-definite and satisfying the triangle inequality. Zero mass, zero inertia (a `tool0`
// frame) and a point mass are accepted here; whether the body a moving joint carries after the
// merge is valid is decided by the caller (check_merged_body) and by require_valid_model (M(q) > 0).
Body link_body(const urdf::Link& link, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, const std::string& file) {
  Body b;
  if (!link.inertial) return b;
  const urdf::Inertial& in = *link.inertial;
  const std::string where = "link '" + link.name + "' <inertial>";
  if (!std::isfinite(in.mass) || in.mass < 0.0)
    throw InputError(file, where + " <mass>", "mass must be a finite number >= 0 [kg], got " + std::to_string(in.mass));
  Eigen::Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!I.allFinite()) throw InputError(file, where + " <inertia>", "inertia entries must be finite numbers");
  // principal moments must be >= 0 (round-off allowed) and satisfy the triangle inequality
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = es.eigenvalues();
  const double slack = 1e-12 * ev.cwiseAbs().sum();
  if (ev.minCoeff() < -slack) {
    std::ostringstream s;
    s << "inertia must be positive semi-definite (principal moments >= 0 [kg m^2]); principal moments are "
      << ev.transpose();
    throw InputError(file, where + " <inertia>", s.str());
  }
  if (ev[0] + ev[1] < ev[2] - slack) {
    std::ostringstream s;
    s << "principal moments " << ev.transpose() << " violate the triangle inequality (I1 + I2 >= I3)";
    throw InputError(file, where + " <inertia>", s.str());
  }
  const Eigen::Matrix3d R_in = rotation(in.origin.rotation);
  b.mass = in.mass;
  b.com = p + R * vec(in.origin.position);
  b.inertia = R * R_in * I * R_in.transpose() * R.transpose();
  return b;
}

// b += c, both in the same frame (parallel-axis theorem about the new centre of mass). A
// massless c adds its inertia only; two massless bodies keep b's reference point.
void lump(Body& b, const Body& c) {
  const double m = b.mass + c.mass;
  if (m <= 0.0) {
    b.inertia += c.inertia;
    return;
  }
  const Eigen::Vector3d com = (b.mass * b.com + c.mass * c.com) / m;
  auto shift = [](const Body& x, const Eigen::Vector3d& o) {
    const Eigen::Vector3d d = x.com - o;
    return Eigen::Matrix3d(x.inertia + x.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  b.inertia = shift(b, com) + shift(c, com);
  b.mass = m;
  b.com = com;
}

// The body a moving joint carries after its fixed descendants are merged: with no mass and no
// inertia the joint's row of M(q) is zero, so M is singular and eq. (3) has no solution.
void check_merged_body(const Body& b, const std::string& joint, const std::string& link, const std::string& file) {
  if (b.mass > 0.0 || !b.inertia.isZero(0.0)) return;
  throw InputError(file, "joint '" + joint + "'",
                   "the body this joint moves (link '" + link +
                       "' with the links fixed to it) has no mass and no inertia, so the mass matrix M(q) would be "
                       "singular; expected an <inertial> with mass > 0 on link '" + link +
                       "' or on a link fixed to it");
}

// URDF numbers that urdfdom reads without a word when they are unreadable: an <inertia>
// attribute such as ixx="nan" turns the whole inertia into zeros, which is now a valid value.
// Every <mass value> and <inertia> attribute present must therefore be a finite number.
void check_inertial_numbers(const TiXmlElement* robot, const std::string& file) {
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const TiXmlElement* in = l->FirstChildElement("inertial");
    if (!in) continue;
    const char* lname = l->Attribute("name");
    const std::string where = std::string("link '") + (lname ? lname : "") + "' <inertial>";
    auto check = [&](const TiXmlElement* e, const char* element, const char* attr) {
      const char* v = e ? e->Attribute(attr) : nullptr;
      if (!v) return;
      char* end = nullptr;
      const double x = std::strtod(v, &end);
      while (end && (*end == ' ' || *end == '\t' || *end == '\n' || *end == '\r')) ++end;
      if (end == v || (end && *end != '\0') || !std::isfinite(x))
        throw InputError(file, where + " <" + element + "> " + attr,
                         std::string("expected a finite number, got '") + v + "'");
    };
    check(in->FirstChildElement("mass"), "mass", "value");
    for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) check(in->FirstChildElement("inertia"), "inertia", a);
  }
}

// Offset of the first byte that is NUL or not part of well-formed UTF-8, npos if there is none.
// TinyXML 2.6.2 (urdfdom's parser) steps over a multi-byte character by its lead byte alone, so a
// sequence cut short by the end of the text makes it read past the end (found by fuzz_urdf).
std::size_t bad_utf8_at(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == 0) return i;
    if (c < 0x80) {
      ++i;
      continue;
    }
    // continuation bytes after the lead byte, and the allowed range of the first one
    std::size_t n = 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c >= 0xC2 && c <= 0xDF) n = 1;
    else if (c == 0xE0) n = 2, lo = 0xA0;
    else if (c >= 0xE1 && c <= 0xEF) n = 2, hi = c == 0xED ? 0x9F : 0xBF;
    else if (c == 0xF0) n = 3, lo = 0x90;
    else if (c >= 0xF1 && c <= 0xF4) n = 3, hi = c == 0xF4 ? 0x8F : 0xBF;
    else return i;
    if (i + n >= s.size()) return i;
    for (std::size_t j = 1; j <= n; ++j) {
      const auto b = static_cast<unsigned char>(s[i + j]);
      if (b < (j == 1 ? lo : 0x80) || b > (j == 1 ? hi : 0xBF)) return i;
    }
    i += n + 1;
  }
  return std::string::npos;
}

// The joints' parent → child links must form a tree. A joint whose child is its own parent, or
// a loop of joints, leaves urdfdom's links owning each other through shared pointers (leaked on
// every such file, found by fuzz_urdf), so the graph is checked on TinyXML's parse first.
void check_joint_graph(const std::string& text, const std::string& file) {
  TiXmlDocument doc;
  doc.Parse(text.c_str());
  const TiXmlElement* robot = doc.Error() ? nullptr : doc.FirstChildElement("robot");
  // XML errors and missing elements are left to urdfdom, which names them
  if (!robot) return;
  check_inertial_numbers(robot, file);
  std::map<std::string, std::string> parent_of;  // child link → parent link
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const TiXmlElement* pe = j->FirstChildElement("parent");
    const TiXmlElement* ce = j->FirstChildElement("child");
    const char* parent = pe ? pe->Attribute("link") : nullptr;
    const char* child = ce ? ce->Attribute("link") : nullptr;
    if (!parent || !child) continue;
    const char* name = j->Attribute("name");
    const std::string where = std::string("<joint name=\"") + (name ? name : "") + "\">";
    if (std::string(parent) == child)
      throw InputError(file, where, std::string("link '") + child + "' is both its parent and its child");
    if (!parent_of.emplace(child, parent).second)
      throw InputError(file, where,
                       std::string("link '") + child + "' is already the child of another joint (a URDF is a tree)");
  }
  // from each link up through its parents: a loop comes back to it within parent_of.size() steps
  for (const auto& [child, parent] : parent_of) {
    std::string at = parent;
    for (std::size_t n = 0; n < parent_of.size(); ++n) {
      if (at == child)
        throw InputError(file, "<link name=\"" + child + "\">", "the joints form a loop through this link (a URDF is a tree)");
      const auto up = parent_of.find(at);
      if (up == parent_of.end()) break;
      at = up->second;
    }
  }
}

}  // namespace

Model parse_urdf_chain(const std::string& text, const std::string& file) {
  // only well-formed text reaches the XML parser
  if (const std::size_t at = bad_utf8_at(text); at != std::string::npos) {
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n');
    throw InputError(file, "<robot>",
                     "not a valid URDF: line " + std::to_string(line) + " has " +
                         (text[at] == '\0' ? std::string("a NUL byte") : "a byte that is not UTF-8 text") +
                         " (byte " + std::to_string(at + 1) + ")");
  }
  check_joint_graph(text, file);
  // urdfdom reports problems through console_bridge; capture them for our message
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  CaptureHandler capture;
  console_bridge::useOutputHandler(&capture);
  urdf::ModelInterfaceSharedPtr urdf;
  try {
    urdf = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    capture.messages += (capture.messages.empty() ? "" : "; ") + std::string(e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  if (!urdf)
    throw InputError(file, "<robot>", "not a valid URDF" + (capture.messages.empty() ? "" : ": " + capture.messages));

  Model model;
  model.name = urdf->getName();
  model.source = file;
  urdf::LinkConstSharedPtr link = urdf->getRoot();
  if (!link) throw InputError(file, "<robot>", "no root link");
  // pending transform from the current moving body's frame to the current URDF link's frame
  Eigen::Matrix3d R_pend = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_pend = Eigen::Vector3d::Zero();
  Body body;  // body of the current moving link (world when there is none yet)
  bool moving = false;
  // the merged body of the current moving joint is complete: check it and store it
  auto close_body = [&]() {
    if (!moving) return;
    Link& L = model.links.back();
    check_merged_body(body, L.joint_name, L.body_name, file);
    L.mass = body.mass;
    L.com = body.com;
    L.inertia = body.inertia;
  };
  while (true) {
    if (link->child_joints.size() > 1) {
      std::string names;
      for (const auto& j : link->child_joints) names += (names.empty() ? "" : ", ") + j->name;
      throw InputError(file, "link '" + link->name + "'",
                       "the robot must be a single serial chain, but this link has " +
                           std::to_string(link->child_joints.size()) + " child joints (" + names + ")");
    }
    if (link->child_joints.empty()) break;
    const urdf::Joint& J = *link->child_joints.front();
    const std::string where = "joint '" + J.name + "'";
    const Eigen::Matrix3d R_J = rotation(J.parent_to_joint_origin_transform.rotation);
    const Eigen::Vector3d p_J = vec(J.parent_to_joint_origin_transform.position);
    if (!R_J.allFinite() || !p_J.allFinite()) throw InputError(file, where + " <origin>", "origin must be finite");
    // child link frame relative to the current moving body
    const Eigen::Matrix3d R_c = R_pend * R_J;
    const Eigen::Vector3d p_c = p_pend + R_pend * p_J;
    urdf::LinkConstSharedPtr child = urdf->getLink(J.child_link_name);
    if (!child) throw InputError(file, where, "child link '" + J.child_link_name + "' does not exist");
    if (J.type == urdf::Joint::FIXED) {
      // lump the child into the current body (ignored while still attached to the world)
      if (moving) lump(body, link_body(*child, R_c, p_c, file));
      R_pend = R_c;
      p_pend = p_c;
    } else if (J.type == urdf::Joint::REVOLUTE || J.type == urdf::Joint::CONTINUOUS) {
      close_body();
      Link L;
      L.joint_name = J.name;
      L.body_name = child->name;
      L.R0 = R_c;
      L.p0 = p_c;
      const Eigen::Vector3d axis = vec(J.axis);
      if (!axis.allFinite() || axis.norm() < 1e-9) throw InputError(file, where + " <axis>", "axis must be a non-zero vector");
      L.axis = axis.normalized();
      model.links.push_back(L);
      // default range: the URDF limit for revolute joints, [−π, π] for continuous ones
      moving = true;
      body = link_body(*child, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), file);
      R_pend.setIdentity();
      p_pend.setZero();
    } else {
      throw InputError(file, where, "unsupported joint type; expected revolute, continuous or fixed");
    }
    link = child;
  }
  close_body();
  model.k = static_cast<int>(model.links.size());
  if (model.k == 0) throw InputError(file, "<robot>", "the chain has no revolute joint");
  // ranges from the URDF until the actuator file overrides them
  model.q_min = Eigen::VectorXd::Constant(model.k, -M_PI);
  model.q_max = Eigen::VectorXd::Constant(model.k, M_PI);
  for (int i = 0; i < model.k; ++i) {
    const auto J = urdf->getJoint(model.links[i].joint_name);
    if (J->type == urdf::Joint::REVOLUTE && J->limits && J->limits->upper > J->limits->lower) {
      model.q_min[i] = J->limits->lower;
      model.q_max[i] = J->limits->upper;
    }
  }
  return model;
}

Model load_urdf_chain(const std::string& path) {
  const std::optional<std::string> text = read_text_file(path);
  if (!text) throw InputError(path, "", "cannot open URDF file");
  return parse_urdf_chain(*text, path);
}

namespace {

void actuators_from(Model& model, const YamlCursor& root) {
  root.only_keys({"name", "description", "actuators"});
  const YamlCursor list = root.required("actuators");
  list.require_sequence();
  const int k = model.k;
  model.K_t.setConstant(k, NAN);
  model.D_t.setConstant(k, NAN);
  model.B.setConstant(k, NAN);
  model.D_m.setConstant(k, NAN);
  model.Gamma.setConstant(k, NAN);
  // actuator limits are optional: +∞ where not given
  model.tau_m_max.setConstant(k, INFINITY);
  model.dtheta_max.setConstant(k, INFINITY);
  model.dtheta_knee.setConstant(k, INFINITY);
  std::set<std::string> seen;
  for (std::size_t e = 0; e < list.node.size(); ++e) {
    const YamlCursor a = list[e];
    a.only_keys({"joint", "K_t", "D_t", "B", "D_m", "torque_limit", "range", "motor_torque_limit", "motor_speed_limit",
                 "motor_speed_knee"});
    const std::string joint = a.required("joint").as_string();
    int i = -1;
    for (int j = 0; j < k; ++j)
      if (model.links[j].joint_name == joint) i = j;
    if (i < 0) {
      std::string names;
      for (const auto& L : model.links) names += (names.empty() ? "" : ", ") + L.joint_name;
      a["joint"].fail("no revolute joint named '" + joint + "' in the URDF (extra actuator entry); joints are: " + names);
    }
    if (!seen.insert(joint).second) a["joint"].fail("second actuator entry for joint '" + joint + "'");
    // each value must be a finite number with the sign the physics needs
    auto positive = [&](const char* key) {
      const double v = a.required(key).as_double();
      if (!std::isfinite(v) || v <= 0.0) a[key].fail("must be a positive finite number, got " + std::to_string(v));
      return v;
    };
    auto non_negative = [&](const char* key) {
      const double v = a.required(key).as_double();
      if (!std::isfinite(v) || v < 0.0) a[key].fail("must be a finite number >= 0, got " + std::to_string(v));
      return v;
    };
    model.K_t[i] = positive("K_t");
    model.D_t[i] = non_negative("D_t");
    model.B[i] = positive("B");
    model.D_m[i] = non_negative("D_m");
    model.Gamma[i] = positive("torque_limit");
    // peak motor torque; no-load speed with the knee of the linear derating (docs/model.md)
    if (a.has("motor_torque_limit")) model.tau_m_max[i] = positive("motor_torque_limit");
    if (a.has("motor_speed_limit")) {
      model.dtheta_max[i] = positive("motor_speed_limit");
      model.dtheta_knee[i] = 0.5 * model.dtheta_max[i];
    }
    if (a.has("motor_speed_knee")) {
      if (!a.has("motor_speed_limit")) a["motor_speed_knee"].fail("needs motor_speed_limit (the no-load speed) in the same entry");
      const double knee = a["motor_speed_knee"].as_double();
      if (!std::isfinite(knee) || knee < 0.0 || knee >= model.dtheta_max[i])
        a["motor_speed_knee"].fail("expected a value in [0, motor_speed_limit = " + std::to_string(model.dtheta_max[i]) +
                                   "), got " + std::to_string(knee));
      model.dtheta_knee[i] = knee;
    }
    if (a.has("range")) {
      const Eigen::VectorXd r = a["range"].as_vector(2, false);
      if (!r.allFinite() || !(r[0] < r[1])) a["range"].fail("expected [lower, upper] with lower < upper (radians)");
      model.q_min[i] = r[0];
      model.q_max[i] = r[1];
    }
  }
  for (int i = 0; i < k; ++i)
    if (!seen.count(model.links[i].joint_name))
      list.fail("missing actuator entry for joint '" + model.links[i].joint_name + "'");
}

}  // namespace

void parse_actuators(Model& model, const std::string& text, const std::string& name) {
  actuators_from(model, load_yaml_string(text, name));
}

void load_actuators(Model& model, const std::string& path) {
  actuators_from(model, load_yaml_file(path));
  model.source += " + " + path;
}

Model load_robot(const std::string& urdf_path, const std::string& actuators_path) {
  Model model = load_urdf_chain(urdf_path);
  load_actuators(model, actuators_path);
  require_valid_model(model);
  return model;
}

Model load_default_robot() {
  // parsed and validated once per process (the uniqueness check alone samples ∂g/∂q at 4096
  // configurations); read again when the files' path or text changes
  struct Cached {
    std::string urdf_path, actuators_path, urdf_text, actuators_text;
    Model model;
  };
  static std::mutex mutex;
  static std::optional<Cached> cached;
  const std::string urdf = default_urdf(), actuators = default_actuators();
  // an unreadable file reads as "": load_robot then names it
  const std::string urdf_text = read_text_file(urdf).value_or(""), actuators_text = read_text_file(actuators).value_or("");
  std::lock_guard<std::mutex> lock(mutex);
  if (!cached || cached->urdf_path != urdf || cached->actuators_path != actuators || cached->urdf_text != urdf_text ||
      cached->actuators_text != actuators_text)
    cached = Cached{urdf, actuators, urdf_text, actuators_text, load_robot(urdf, actuators)};
  return cached->model;
}

}  // namespace psmc::io
