// Scenario files: YAML → Scenario (docs/scenarios.md), with every check done before a run.
#include "psmc/experiments/scenario_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/io/controller_params.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "psmc/experiments/interaction_file.hpp"

namespace psmc::io {

ControllerParams parse_controller_with_defaults(const YamlCursor* node, const Model& model,
                                                const GainDesignOptions& design) {
  const double T = peek_sample_period(node);
  bool all_given = node != nullptr;
  for (const char* key : {"K_P", "K_D", "D_a", "lambda"}) all_given = all_given && node->has(key);
  ControllerParams base;
  if (all_given) {
    // the mapping sets every designed gain: sizes only, parse_controller_params fills them
    base.T = T;
    base.K_P = base.K_D = base.D_a = base.lambda = base.K_I = Eigen::VectorXd::Zero(model.k);
    base.Gamma = model.Gamma;
  } else {
    try {
      base = default_params(model, T, design);
    } catch (const DesignError& e) {
      // a mapping names its file; without one the caller (the scenario reader) does
      if (!node) throw;
      throw DesignError((node->file.empty() ? std::string() : node->file + ": ") + "controller: " + e.what());
    }
  }
  return node ? parse_controller_params(*node, model, base) : base;
}

const std::vector<std::string>& scenario_keys() {
  static const std::vector<std::string> keys = {"name",       "description", "model",   "controller", "reference",
                                                "duration",   "integrator",  "substeps", "tolerances", "initial",
                                                "sensors",    "output",      "event",      "plant",   "interaction", "plant_model"};
  return keys;
}

namespace {

std::string resolve(const std::string& base_dir, const std::string& p) {
  const std::filesystem::path path(p);
  if (path.is_absolute() || base_dir.empty()) return path.string();
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

// ---- model --------------------------------------------------------------------------------

// The robot from the command line (ScenarioReadOptions::urdf, actuators), checked like the
// scenario's own files but named by their options.
Model load_robot_from_options(const ScenarioReadOptions& read) {
  if (read.urdf.empty() != read.actuators.empty())
    throw InputError("", "--urdf/--actuators", "give both or neither (default: the scenario's robot)");
  for (auto [opt, file] : {std::pair{"--urdf", &read.urdf}, {"--actuators", &read.actuators}})
    if (!std::filesystem::exists(*file)) throw InputError("", opt, "file not found: " + *file);
  return load_robot(read.urdf, read.actuators);
}

Model parse_model(const YamlCursor& root, const std::string& base_dir, const ScenarioReadOptions& read) {
  const bool from_options = !read.urdf.empty() || !read.actuators.empty();
  if (!root.has("model")) return from_options ? load_robot_from_options(read) : load_default_robot();
  const YamlCursor m = root["model"];
  m.only_keys({"urdf", "actuators", "K_t", "D_t", "B", "D_m", "Gamma", "gravity", "motor_torque_limit",
               "motor_speed_limit", "motor_speed_knee"});
  if (m.has("urdf") != m.has("actuators")) m.fail("give both urdf and actuators, or neither (default: compact4)");
  Model model;
  if (from_options) {
    model = load_robot_from_options(read);
  } else if (m.has("urdf")) {
    const std::string urdf = resolve(base_dir, m["urdf"].as_string());
    const std::string act = resolve(base_dir, m["actuators"].as_string());
    if (!std::filesystem::exists(urdf)) m["urdf"].fail("file not found: " + urdf);
    if (!std::filesystem::exists(act)) m["actuators"].fail("file not found: " + act);
    model = load_robot(urdf, act);
  } else {
    model = load_default_robot();
  }
  // actuator overrides (one value for all joints or k values), then re-validation
  bool changed = false;
  for (auto [key, v] : {std::pair{"K_t", &model.K_t}, {"D_t", &model.D_t}, {"B", &model.B}, {"D_m", &model.D_m},
                        {"Gamma", &model.Gamma}, {"motor_torque_limit", &model.tau_m_max},
                        {"motor_speed_limit", &model.dtheta_max}, {"motor_speed_knee", &model.dtheta_knee}})
    if (m.has(key)) {
      *v = m[key].as_vector(model.k);
      changed = true;
    }
  // a new no-load speed without its own knee keeps the actuator file's rule: half of it
  if (m.has("motor_speed_limit") && !m.has("motor_speed_knee")) model.dtheta_knee = 0.5 * model.dtheta_max;
  if (m.has("gravity")) {
    model.gravity = m["gravity"].as_vector(3, false);
    changed = true;
  }
  if (changed) {
    try {
      require_valid_model(model);
    } catch (const Error& e) {
      m.fail(std::string("the overridden model is invalid: ") + e.what());
    }
  }
  return model;
}

// ---- plant_model --------------------------------------------------------------------------

// The keys of plant_model: those of model (without the robot files) plus the links' inertial data.
const std::vector<std::string>& plant_model_keys() {
  static const std::vector<std::string> keys = {"K_t",          "D_t",        "B",           "D_m",
                                                "Gamma",        "gravity",    "motor_torque_limit",
                                                "motor_speed_limit", "motor_speed_knee", "link_mass",
                                                "link_com",     "link_inertia"};
  return keys;
}

// {scale: s} with s one number or n numbers, each finite and >= 0; nullopt for a set value.
std::optional<Eigen::VectorXd> scale_of(const YamlCursor& c, int n) {
  if (!c.node.IsDefined() || !c.node.IsMap()) return std::nullopt;
  c.only_keys({"scale"});
  const Eigen::VectorXd s = c.required("scale").as_vector(n);
  if (!s.allFinite() || (s.array() < 0).any()) c["scale"].fail("expected finite factors >= 0 (one number or " + std::to_string(n) + ")");
  return s;
}

// k lists of `width` finite numbers (link_com: 3, link_inertia: 6).
std::vector<Eigen::VectorXd> per_link_rows(const YamlCursor& c, int k, int width, const std::string& what) {
  const std::string expected = "expected {scale: s} or " + std::to_string(k) + " lists (one per link) of " + what;
  if (!c.node.IsDefined() || !c.node.IsSequence() || static_cast<int>(c.node.size()) != k) c.fail(expected);
  std::vector<Eigen::VectorXd> rows;
  for (int i = 0; i < k; ++i) {
    const YamlCursor r = c[static_cast<std::size_t>(i)];
    if (!r.node.IsSequence()) r.fail(expected);
    const Eigen::VectorXd v = r.as_vector(width, false);
    if (!v.allFinite()) r.fail("expected finite numbers: " + what);
    rows.push_back(v);
  }
  return rows;
}

}  // namespace

// The plant's robot: the nominal model with the plant_model overrides (docs/scenarios.md), validated.
Model plant_model_from_yaml(const YamlCursor& p, const Model& nominal, const ScaledModelCheck* scaled) {
  p.require_map();
  p.only_keys(plant_model_keys());
  Model plant = nominal;
  const int k = plant.k;
  for (auto [key, v] : {std::pair{"K_t", &plant.K_t}, {"D_t", &plant.D_t}, {"B", &plant.B}, {"D_m", &plant.D_m},
                        {"Gamma", &plant.Gamma}, {"motor_torque_limit", &plant.tau_m_max},
                        {"motor_speed_limit", &plant.dtheta_max}, {"motor_speed_knee", &plant.dtheta_knee}}) {
    if (!p.has(key)) continue;
    const YamlCursor c = p[key];
    if (const auto s = scale_of(c, k)) {
      // a model built in code may have no limits (empty vectors): nothing to scale
      if (v->size() == k) *v = v->cwiseProduct(*s);
    } else {
      *v = c.as_vector(k);
    }
  }
  // a new no-load speed without its own knee keeps the actuator file's rule: half of it
  if (p.has("motor_speed_limit") && !p.has("motor_speed_knee") && plant.dtheta_max.size() == k)
    plant.dtheta_knee = 0.5 * plant.dtheta_max;
  if (p.has("gravity")) {
    if (const auto s = scale_of(p["gravity"], 3)) plant.gravity = plant.gravity.cwiseProduct(*s);
    else plant.gravity = p["gravity"].as_vector(3, false);
  }
  if (p.has("link_mass")) {
    const YamlCursor c = p["link_mass"];
    const auto s = scale_of(c, k);
    const Eigen::VectorXd m = s ? *s : c.as_vector(k);
    for (int i = 0; i < k; ++i) plant.links[static_cast<std::size_t>(i)].mass = s ? m[i] * plant.links[static_cast<std::size_t>(i)].mass : m[i];
  }
  if (p.has("link_com")) {
    const YamlCursor c = p["link_com"];
    if (const auto s = scale_of(c, k)) {
      for (int i = 0; i < k; ++i) plant.links[static_cast<std::size_t>(i)].com *= (*s)[i];
    } else {
      const auto rows = per_link_rows(c, k, 3, "[x, y, z] [m] in the body frame");
      for (int i = 0; i < k; ++i) plant.links[static_cast<std::size_t>(i)].com = rows[static_cast<std::size_t>(i)];
    }
  }
  if (p.has("link_inertia")) {
    const YamlCursor c = p["link_inertia"];
    if (const auto s = scale_of(c, k)) {
      for (int i = 0; i < k; ++i) plant.links[static_cast<std::size_t>(i)].inertia *= (*s)[i];
    } else {
      const auto rows = per_link_rows(c, k, 6, "[ixx, ixy, ixz, iyy, iyz, izz] [kg m^2] about the CoM (URDF order)");
      for (int i = 0; i < k; ++i) {
        const Eigen::VectorXd& r = rows[static_cast<std::size_t>(i)];
        Eigen::Matrix3d I;
        I << r[0], r[1], r[2], r[1], r[3], r[4], r[2], r[4], r[5];
        plant.links[static_cast<std::size_t>(i)].inertia = I;
      }
    }
  }
  try {
    require_valid_model(plant, 4096, scaled);
  } catch (const Error& e) {
    p.fail(std::string("the plant model is invalid: ") + e.what());
  }
  return plant;
}

// initial state: rest at q0 with θ0 = q0 + K_t⁻¹ g(q0) unless θ0 is given (the plant's K_t and
// g: the robot starts at rest)
Eigen::VectorXd initial_state_from_yaml(const YamlCursor& root, const Model& plant) {
  const int k = plant.k;
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(k);
  std::optional<Eigen::VectorXd> th0, dq0, dth0;
  if (root.has("initial")) {
    const YamlCursor c = root["initial"];
    c.only_keys({"q", "theta", "dq", "dtheta"});
    if (c.has("q")) q0 = c["q"].as_vector(k);
    if (c.has("theta")) th0 = c["theta"].as_vector(k);
    if (c.has("dq")) dq0 = c["dq"].as_vector(k);
    if (c.has("dtheta")) dth0 = c["dtheta"].as_vector(k);
  }
  Eigen::VectorXd x0 = equilibrium_state(plant, q0);
  if (th0) x0.segment(k, k) = *th0;
  if (dq0) x0.segment(2 * k, k) = *dq0;
  if (dth0) x0.segment(3 * k, k) = *dth0;
  return x0;
}

namespace {

// ---- reference ----------------------------------------------------------------------------

// reference values must be finite (an infinite step or amplitude would only surface as a fault)
double opt_finite(const YamlCursor& c, const char* key, double def) { return c.has(key) ? c[key].as_finite() : def; }

void parse_term(const YamlCursor& c, std::vector<ReferenceTerm>& out) {
  if (c.node.IsDefined() && c.node.IsScalar()) {
    out.push_back(ReferenceTerm::constant(c.as_finite()));
    return;
  }
  if (!c.node.IsDefined() || !c.node.IsMap())
    c.fail("expected a number (constant) or a term {type: constant|step|ramp|sine|piecewise, ...}");
  const std::string type = c.required("type").as_string();
  if (type == "constant") {
    c.only_keys({"type", "value"});
    out.push_back(ReferenceTerm::constant(c.required("value").as_finite()));
  } else if (type == "step") {
    c.only_keys({"type", "time", "size"});
    const double t = c.required("time").as_finite();
    if (t < 0) c["time"].fail("must be >= 0");
    out.push_back(ReferenceTerm::step(t, c.required("size").as_finite()));
  } else if (type == "ramp") {
    c.only_keys({"type", "start", "slope", "end"});
    const double t0 = opt_finite(c, "start", 0.0);
    const double t1 = c.has("end") ? c["end"].as_double() : 1e300;  // .inf: never ends
    if (t1 < t0) c["end"].fail("must be >= start");
    out.push_back(ReferenceTerm::ramp(t0, c.required("slope").as_finite(), t1));
  } else if (type == "sine") {
    c.only_keys({"type", "amplitude", "frequency", "phase", "start"});
    const double f = c.required("frequency").as_finite();
    if (!(f >= 0)) c["frequency"].fail("must be a finite value >= 0");
    out.push_back(ReferenceTerm::sine(c.required("amplitude").as_finite(), f, opt_finite(c, "phase", 0.0),
                                      opt_finite(c, "start", 0.0)));
  } else if (type == "piecewise") {
    // piecewise constant: `value` until the first time, then each level from its time on
    c.only_keys({"type", "value", "levels"});
    double prev = opt_finite(c, "value", 0.0);
    out.push_back(ReferenceTerm::constant(prev));
    const YamlCursor lv = c.required("levels");
    lv.require_sequence();
    double t_prev = -1.0;
    for (std::size_t i = 0; i < lv.node.size(); ++i) {
      const Eigen::VectorXd tv = lv[i].as_vector(2, false);
      if (!tv.allFinite()) lv[i].fail("expected finite numbers [time, value]");
      if (tv[0] < 0 || tv[0] <= t_prev) lv[i].fail("times must be >= 0 and increasing; expected [time, value]");
      t_prev = tv[0];
      out.push_back(ReferenceTerm::step(tv[0], tv[1] - prev));
      prev = tv[1];
    }
  } else {
    c["type"].fail("expected constant, step, ramp, sine or piecewise, got '" + type + "'");
  }
}

JointReference parse_joint(const YamlCursor& c) {
  JointReference jr;
  if (c.node.IsDefined() && c.node.IsSequence()) {
    // a sum of terms
    if (c.node.size() == 0) c.fail("expected at least one term");
    for (std::size_t i = 0; i < c.node.size(); ++i) parse_term(c[i], jr.terms);
  } else {
    parse_term(c, jr.terms);
  }
  return jr;
}

ReferenceTrajectory parse_reference(const YamlCursor& root, int k, const std::string& base_dir) {
  if (!root.has("reference")) return ReferenceTrajectory::zero(k);
  const YamlCursor r = root["reference"];
  const std::string forms =
      "expected a list of " + std::to_string(k) + " joint references, {all: JOINT_REFERENCE} or {csv: FILE}";
  if (r.node.IsSequence()) {
    if (static_cast<int>(r.node.size()) != k)
      r.fail("expected " + std::to_string(k) + " joint references (one per joint), got " +
             std::to_string(r.node.size()));
    std::vector<JointReference> joints;
    for (std::size_t i = 0; i < r.node.size(); ++i) joints.push_back(parse_joint(r[i]));
    return ReferenceTrajectory(std::move(joints));
  }
  if (!r.node.IsMap()) r.fail(forms);
  if (r.has("all")) {
    r.only_keys({"all"});
    return ReferenceTrajectory(std::vector<JointReference>(static_cast<std::size_t>(k), parse_joint(r["all"])));
  }
  if (r.has("csv")) {
    r.only_keys({"csv", "columns"});
    const std::string path = resolve(base_dir, r["csv"].as_string());
    if (!std::filesystem::exists(path)) r["csv"].fail("file not found: " + path);
    std::vector<std::string> cols;
    if (r.has("columns")) {
      const YamlCursor c = r["columns"];
      c.require_sequence();
      if (static_cast<int>(c.node.size()) != k) c.fail("expected " + std::to_string(k) + " column names");
      for (std::size_t i = 0; i < c.node.size(); ++i) cols.push_back(c[i].as_string());
    }
    try {
      return ReferenceTrajectory::from_table(load_reference_csv(path, k, cols));
    } catch (const InputError& e) {
      r["csv"].fail(e.what());
    }
  }
  r.fail(forms);
}

// Every value the reference takes over the run within the model's joint ranges (docs/scenarios.md):
// a table is checked at its rows inside [0, duration] and at both ends; a sum of terms first by a
// bound (constants, the running sums of its steps, the ramps' ends, ± |A| per sine), and where the
// bound leaves the range, sample by sample (the values the discrete loop sees). Throws InputError
// naming the joint, the value, the time and the range.
void check_reference_range(const YamlCursor& root, const Scenario& sc, double T) {
  const Model& m = sc.model;
  const int k = m.k;
  const double D = sc.sim.duration;
  const long N = std::lround(D / T);
  const ReferenceTrajectory& ref = sc.reference;
  auto refuse = [&](int j, double v, double t, const std::string& how) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "joint %d ('%s'): q_d %s %.6g rad at t = %.6g s, outside the joint range [%.6g, %.6g] rad of the "
                  "model (references are in radians)",
                  j + 1, m.links[static_cast<std::size_t>(j)].joint_name.c_str(), how.c_str(), v, t, m.q_min[j], m.q_max[j]);
    if (root.has("reference")) root["reference"].fail(buf);
    throw InputError(root.file, "reference", buf);
  };
  auto outside = [&](int j, double v) { return !(v >= m.q_min[j] && v <= m.q_max[j]); };
  std::vector<int> walk;  // joints whose bound leaves the range
  Reference r(k);
  for (int j = 0; j < k; ++j) {
    const JointReference& jr = ref.joints()[static_cast<std::size_t>(j)];
    if (jr.column >= 0 && ref.table()) {
      // linear interpolation between rows, ends held: the extremes are rows or the run's ends
      const ReferenceTable& tab = *ref.table();
      const auto& col = tab.columns[static_cast<std::size_t>(jr.column)];
      for (double t : {0.0, D}) {
        ref.evaluate(std::lround(t / T), t, T, r);
        if (outside(j, r.q_d[j])) refuse(j, r.q_d[j], t, "is");
      }
      for (std::size_t i = 0; i < tab.t.size(); ++i)
        if (tab.t[i] >= 0.0 && tab.t[i] <= D && outside(j, col[i])) refuse(j, col[i], tab.t[i], "reaches");
      continue;
    }
    // a bound of the sum of terms over samples 0..N
    double lo = 0.0, hi = 0.0;
    std::vector<std::pair<long, double>> steps;
    for (const ReferenceTerm& t : jr.terms) {
      switch (t.kind) {
        case ReferenceTerm::Kind::constant:
          lo += t.value;
          hi += t.value;
          break;
        case ReferenceTerm::Kind::step:
          if (event_sample(t.time, T) <= N) steps.emplace_back(event_sample(t.time, T), t.size);
          break;
        case ReferenceTerm::Kind::ramp: {
          // slope · (clamp(t, t_0, t_end) − t_0) runs from 0 to its value at min(t_end, D)
          const double u = std::max(0.0, std::min(t.end, D) - t.time);
          lo += std::min(0.0, t.slope * u);
          hi += std::max(0.0, t.slope * u);
          break;
        }
        case ReferenceTerm::Kind::sine:
          lo -= std::abs(t.amplitude);
          hi += std::abs(t.amplitude);
          break;
      }
    }
    // the steps: every running sum in the order they take effect
    std::stable_sort(steps.begin(), steps.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    double sum = 0.0, s_lo = 0.0, s_hi = 0.0;
    for (const auto& st : steps) {
      sum += st.second;
      s_lo = std::min(s_lo, sum);
      s_hi = std::max(s_hi, sum);
    }
    if (outside(j, lo + s_lo) || outside(j, hi + s_hi)) walk.push_back(j);
  }
  if (walk.empty()) return;
  // the bound leaves the range: the values themselves, sample by sample
  constexpr long kMaxWalk = 10'000'000;
  if (N > kMaxWalk) {
    const int j = walk.front();
    const std::string msg = "joint " + std::to_string(j + 1) + " ('" + m.links[static_cast<std::size_t>(j)].joint_name +
                            "'): the reference may leave the joint range [" + std::to_string(m.q_min[j]) + ", " +
                            std::to_string(m.q_max[j]) + "] rad (its terms' bound does, and the run has more than " +
                            std::to_string(kMaxWalk) + " samples to check one by one); reduce the amplitudes or steps";
    if (root.has("reference")) root["reference"].fail(msg);
    throw InputError(root.file, "reference", msg);
  }
  ReferenceSampler sampler(ref, T);
  for (long n = 0; n <= N; ++n) {
    sampler.at_sample(n, r);
    for (int j : walk)
      if (outside(j, r.q_d[j])) refuse(j, r.q_d[j], static_cast<double>(n) * T, "reaches");
  }
}

// ---- the rest -----------------------------------------------------------------------------

SensorParams parse_sensors(const YamlCursor& c) {
  SensorParams s;
  c.only_keys({"motor_counts_per_rev", "link_counts_per_rev", "motor_velocity_noise", "link_velocity_noise", "delay",
               "seed"});
  for (auto [key, v] : {std::pair{"motor_counts_per_rev", &s.motor_counts_per_rev},
                        {"link_counts_per_rev", &s.link_counts_per_rev},
                        {"motor_velocity_noise", &s.motor_velocity_noise},
                        {"link_velocity_noise", &s.link_velocity_noise}})
    if (c.has(key)) {
      *v = c[key].as_double();
      if (!(*v >= 0) || !std::isfinite(*v)) c[key].fail("must be a finite value >= 0");
    }
  if (c.has("delay")) s.delay = c["delay"].as_bool();
  if (c.has("seed")) {
    const int seed = c["seed"].as_int();
    if (seed < 0) c["seed"].fail("must be >= 0");
    s.seed = static_cast<std::uint64_t>(seed);
  }
  return s;
}

}  // namespace

Scenario scenario_from_yaml(const YamlCursor& root, const std::string& base_dir, const ScenarioReadOptions& read) {
  root.require_map();
  root.only_keys(scenario_keys());
  Scenario sc;
  sc.file = root.file;
  sc.name = root.has("name") ? root["name"].as_string()
                             : std::filesystem::path(root.file).stem().string();
  if (sc.name.empty() || sc.name.find_first_of("/\\") != std::string::npos)
    root["name"].fail("expected a non-empty name without path separators");
  // the name names the output files (NAME.csv, NAME_force.csv and their temporaries), which a
  // file system limits to 255 bytes: refused here rather than when the run's results are written
  if (sc.name.size() > kMaxScenarioName)
    root["name"].fail("expected at most " + std::to_string(kMaxScenarioName) + " bytes (it names the output files), got " +
                      std::to_string(sc.name.size()));
  if (std::any_of(sc.name.begin(), sc.name.end(), [](char ch) { return static_cast<unsigned char>(ch) < 0x20; }))
    root["name"].fail("expected a name without control characters (it names the output files)");
  if (root.has("description")) sc.description = root["description"].as_string();
  sc.model = parse_model(root, base_dir, read);
  const int k = sc.model.k;
  // the plant's robot, when it differs from the controller's (the controller keeps sc.model)
  if (root.has("plant_model")) sc.plant_model = plant_model_from_yaml(root["plant_model"], sc.model);
  sc.reference = parse_reference(root, k, base_dir);
  sc.sim.duration = root.required("duration").as_double();
  if (!(sc.sim.duration > 0) || !std::isfinite(sc.sim.duration)) root["duration"].fail("must be a finite time > 0 [s]");
  // the controller's sample period, read ahead: the reference check, the sub-steps and the gain
  // design depend on it (a bad reference is refused before any design runs)
  std::optional<YamlCursor> controller_node;
  if (root.has("controller")) controller_node = root["controller"];
  const YamlCursor* controller = controller_node ? &*controller_node : nullptr;
  const double T = peek_sample_period(controller);
  if (std::lround(sc.sim.duration / T) < 1) root["duration"].fail("shorter than one sample period");
  check_reference_range(root, sc, T);
  // integrator
  if (root.has("integrator")) {
    const std::string m = root["integrator"].as_string();
    if (m == "rk4") sc.sim.plant.integrator.method = Integrator::rk4;
    else if (m == "dopri5") sc.sim.plant.integrator.method = Integrator::dopri5;
    else root["integrator"].fail("expected rk4 or dopri5, got '" + m + "'");
  }
  if (root.has("substeps")) {
    sc.sim.plant.integrator.substeps = root["substeps"].as_int();
    if (sc.sim.plant.integrator.substeps < 1) root["substeps"].fail("must be >= 1");
  }
  // without `substeps:` (0) the plant chooses the RK4 sub-steps from the model's fastest mode and
  // the controller's T (docs/simulator.md)
  if (root.has("tolerances")) {
    const YamlCursor t = root["tolerances"];
    t.only_keys({"abs", "rel"});
    for (auto [key, v] : {std::pair{"abs", &sc.sim.plant.integrator.abs_tol}, {"rel", &sc.sim.plant.integrator.rel_tol}})
      if (t.has(key)) {
        *v = t[key].as_double();
        if (!(*v > 0) || !std::isfinite(*v)) t[key].fail("must be a finite value > 0");
      }
  }
  sc.x0 = initial_state_from_yaml(root, sc.plant());
  // controller: the robot's defaults at the scenario's T (designed for its initial pose and the
  // poses its reference visits unless the gains are all given), with the scenario's overrides
  {
    const YamlCursor* node = controller;
    GainDesignOptions design;
    design.integrator = resolve_integrator(sc.model, T, sc.sim.plant.integrator);
    design.extra_poses.push_back(sc.x0.head(k));
    Reference r(k);
    const long N = std::max(1L, std::lround(sc.sim.duration / T));
    for (long j = 0; j <= 16; ++j) {
      sc.reference.at_sample(N * j / 16, T, r);
      if (r.q_d.allFinite()) design.extra_poses.push_back(r.q_d);
    }
    if (!read.design_gains && !is_compact4(sc.model) &&
        !(node && node->has("K_P") && node->has("K_D") && node->has("D_a") && node->has("lambda")))
      throw InputError(root.file, "controller",
                       "this robot is not compact4 and the gain design is off: give K_P, K_D, D_a and lambda");
    try {
      sc.controller = parse_controller_with_defaults(node, sc.model, design);
    } catch (const DesignError& e) {
      if (node) throw;
      throw DesignError((root.file.empty() ? std::string() : root.file + ": ") + "controller: " + e.what());
    }
  }
  if (root.has("sensors")) sc.sim.sensors = parse_sensors(root["sensors"]);
  // plant: ours (default) or MuJoCo's (discrete controllers, RK4 at T / substeps)
  if (root.has("plant")) {
    const std::string p = root["plant"].as_string();
    if (p == "own") sc.sim.plant.kind = PlantKind::own;
    else if (p == "mujoco") sc.sim.plant.kind = PlantKind::mujoco;
    else root["plant"].fail("expected own or mujoco, got '" + p + "'");
    if (sc.sim.plant.kind == PlantKind::mujoco && sc.sim.plant.integrator.method != Integrator::rk4)
      root["plant"].fail("the MuJoCo plant steps with MuJoCo's RK4 at T / substeps; remove integrator: dopri5");
    if (sc.sim.plant.kind == PlantKind::mujoco && sc.controller.form == ControllerParams::Form::continuous)
      root["plant"].fail("the MuJoCo plant runs discrete-time controllers only; use controller.form: discrete");
  }
  if (sc.controller.form == ControllerParams::Form::continuous && !sc.sim.sensors.ideal())
    root["sensors"].fail("the continuous-form controller runs with ideal sensors; remove the sensor models or use form: discrete");
  if (root.has("output")) {
    const YamlCursor o = root["output"];
    o.only_keys({"every"});
    if (o.has("every")) {
      sc.sim.log_every = o["every"].as_int();
      if (sc.sim.log_every < 1) o["every"].fail("must be >= 1 (log every N samples)");
    }
  }
  // contacts and forces on link points (docs/interaction.md)
  if (root.has("interaction")) sc.interaction = parse_interaction(root["interaction"], sc.model, sc.sim.duration);
  // metrics event: declared, or the first step of the reference
  sc.metrics.event_time = sc.reference.first_step_time();
  if (root.has("event")) {
    const YamlCursor e = root["event"];
    e.only_keys({"time", "jump", "window", "settle_band", "dq_deadband"});
    if (e.has("time")) {
      sc.metrics.event_time = e["time"].as_double();
      if (sc.metrics.event_time < 0 || sc.metrics.event_time > sc.sim.duration)
        e["time"].fail("must lie within [0, duration]");
    }
    if (e.has("window")) sc.metrics.window = e["window"].as_double();
    if (e.has("settle_band")) sc.metrics.settle_band = e["settle_band"].as_double();
    if (e.has("dq_deadband")) sc.metrics.dq_deadband = e["dq_deadband"].as_double();
    if (!(sc.metrics.window > 0)) e["window"].fail("must be > 0 [s]");
    if (!(sc.metrics.settle_band > 0)) e["settle_band"].fail("must be > 0");
    if (!(sc.metrics.dq_deadband >= 0)) e["dq_deadband"].fail("must be >= 0 [rad/s]");
    if (e.has("jump")) sc.metrics.jump = e["jump"].as_vector(k);
  }
  if (sc.metrics.jump.size() != k)
    sc.metrics.jump = sc.metrics.event_time >= 0 ? sc.reference.jump_at(sc.metrics.event_time, sc.controller.T)
                                                 : Eigen::VectorXd::Zero(k);
  return sc;
}

void apply_override(YamlCursor& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(root.file, "--set", "expected key=value (dotted key, YAML value), got '" + assignment + "'");
  const std::string key = assignment.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw InputError(root.file, "--set " + key, "the value is not valid YAML: " + e.msg);
  }
  apply_override(root, key, value);
}

void apply_override(YamlCursor& root, const std::string& key, const YAML::Node& value) {
  if (!root.node.IsDefined() || root.node.IsNull()) root.node = YAML::Node(YAML::NodeType::Map);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw InputError(root.file, "--set " + key, "empty part in the dotted key");
    parts.push_back(p);
  }
  YAML::Node cur = root.node;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    const bool last = i + 1 == parts.size();
    const bool numeric = p.find_first_not_of("0123456789") == std::string::npos;
    if (cur.IsSequence()) {
      if (!numeric || std::stoul(p) >= cur.size())
        throw InputError(root.file, "--set " + key, "'" + p + "' is not an index of the list (size " +
                                                        std::to_string(cur.size()) + ")");
      const std::size_t idx = std::stoul(p);
      if (last) cur[idx] = value;
      else {
        YAML::Node next = cur[idx];
        cur.reset(next);
      }
      continue;
    }
    if (!cur.IsMap()) {
      // a scalar (or nothing) on the way becomes a mapping
      cur = YAML::Node(YAML::NodeType::Map);
    }
    if (last) {
      cur[p] = value;
    } else {
      if (!cur[p].IsDefined() || !(cur[p].IsMap() || cur[p].IsSequence())) cur[p] = YAML::Node(YAML::NodeType::Map);
      YAML::Node next = cur[p];
      cur.reset(next);
    }
  }
}

Scenario parse_scenario(const std::string& yaml_text, const std::string& name, const std::string& base_dir,
                        const std::vector<std::string>& overrides, const ScenarioReadOptions& read) {
  YamlCursor root = load_yaml_string(yaml_text, name);
  for (const auto& o : overrides) apply_override(root, o);
  // a value that came from a --set is named by it in messages, not by its line and column
  if (!overrides.empty()) root.sets = std::make_shared<const std::vector<std::string>>(overrides);
  return scenario_from_yaml(root, base_dir, read);
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides,
                       const ScenarioReadOptions& read) {
  YamlCursor root = load_yaml_file(path);
  for (const auto& o : overrides) apply_override(root, o);
  if (!overrides.empty()) root.sets = std::make_shared<const std::vector<std::string>>(overrides);
  return scenario_from_yaml(root, std::filesystem::path(path).parent_path().string(), read);
}

std::shared_ptr<ReferenceTable> load_reference_csv(const std::string& path, int k,
                                                   const std::vector<std::string>& columns) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open file");
  auto tab = std::make_shared<ReferenceTable>();
  tab->source = path;
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::string cur;
    for (char ch : l) {
      if (ch == ',' || ch == ' ' || ch == '\t' || ch == ';' || ch == '\r') {
        if (!cur.empty()) f.push_back(cur), cur.clear();
      } else {
        cur += ch;
      }
    }
    if (!cur.empty()) f.push_back(cur);
    return f;
  };
  while (std::getline(in, line)) {
    ++lineno;
    const auto fields = split(line);
    if (fields.empty() || fields[0][0] == '#') continue;
    std::vector<double> vals;
    bool numeric = true;
    for (const auto& f : fields) {
      try {
        std::size_t used = 0;
        const double v = std::stod(f, &used);
        if (used != f.size()) numeric = false;
        vals.push_back(v);
      } catch (const std::exception&) {
        numeric = false;
      }
    }
    const std::string where = "line " + std::to_string(lineno);
    if (!numeric) {
      if (header.empty() && rows.empty()) {
        header = fields;
        continue;
      }
      throw InputError(path, where, "expected numbers, got '" + line + "'");
    }
    for (double v : vals)
      if (!std::isfinite(v)) throw InputError(path, where, "values must be finite");
    if (!rows.empty() && vals.size() != rows.front().size())
      throw InputError(path, where, "expected " + std::to_string(rows.front().size()) + " values like the first row");
    if (!rows.empty() && !(vals[0] > rows.back()[0])) throw InputError(path, where, "times must be strictly increasing");
    rows.push_back(std::move(vals));
  }
  if (rows.size() < 2) throw InputError(path, "", "expected at least two rows of data (t, then one value per joint)");
  // which columns hold the joints
  std::vector<std::size_t> pick;
  if (columns.empty()) {
    if (static_cast<int>(rows.front().size()) < 1 + k)
      throw InputError(path, "", "expected a time column and " + std::to_string(k) + " joint columns, got " +
                                     std::to_string(rows.front().size()) + " columns");
    for (int j = 0; j < k; ++j) pick.push_back(static_cast<std::size_t>(1 + j));
  } else {
    if (header.empty()) throw InputError(path, "", "columns are selected by name but the file has no header line");
    for (const auto& name : columns) {
      std::size_t idx = header.size();
      for (std::size_t c = 0; c < header.size(); ++c)
        if (header[c] == name) idx = c;
      if (idx == header.size() || idx == 0) throw InputError(path, "", "no value column named '" + name + "'");
      pick.push_back(idx);
    }
  }
  tab->columns.assign(static_cast<std::size_t>(k), {});
  for (const auto& r : rows) {
    tab->t.push_back(r[0]);
    for (std::size_t j = 0; j < pick.size(); ++j) {
      if (pick[j] >= r.size()) throw InputError(path, "", "a row has fewer columns than the header");
      tab->columns[j].push_back(r[pick[j]]);
    }
  }
  return tab;
}

ControllerParams load_controller_params(const std::string& path, const Model& model) {
  YamlCursor root = load_yaml_file(path);
  root.require_map();
  if (root.has("controller")) {
    root.only_keys({"controller"});
    root = root["controller"];
  }
  return parse_controller_with_defaults(&root, model);
}

}  // namespace psmc::io
