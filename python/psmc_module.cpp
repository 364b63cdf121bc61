// The Python module psmc._psmc (docs/python.md): the robot model, its dynamics, q̄, the LQ
// design, the gain design, the controllers and scenario runs over NumPy arrays. Vectors cross the
// boundary as float64 arrays; a wrong length or a bad value raises psmc.InputError naming the
// argument.
#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "psmc/analysis/gain_design.hpp"
#include "psmc/control/controller.hpp"
#include "psmc/control/lq_design.hpp"
#include "psmc/io/controller_params.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "psmc/experiments/study.hpp"
#include "psmc/sim/lanes.hpp"
#include "psmc/io/json.hpp"

#include <sstream>
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/model/model.hpp"

namespace py = pybind11;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using psmc::VecRef;

namespace {

// A robot as Python sees it: the immutable model and the workspaces its calls use.
struct Robot {
  psmc::Model model;
  psmc::Data data;
  psmc::QbarData qbar;
  explicit Robot(psmc::Model m) : model(std::move(m)), data(model), qbar(model) {}

  // v [k], or InputError naming the argument.
  void check(const VecRef& v, const char* name) const {
    if (v.size() != model.k)
      throw psmc::InputError("", name,
                             "expected " + std::to_string(model.k) + " entries, got " + std::to_string(v.size()));
    if (!v.allFinite()) throw psmc::InputError("", name, "every entry must be finite");
  }
};

std::unique_ptr<Robot> load(const std::optional<std::string>& urdf, const std::optional<std::string>& actuators) {
  if (!urdf && !actuators) return std::make_unique<Robot>(psmc::io::load_default_robot());
  if (!urdf || !actuators) throw psmc::InputError("", urdf ? "actuators" : "urdf", "give both urdf and actuators, or neither");
  return std::make_unique<Robot>(psmc::io::load_robot(*urdf, *actuators));
}

// A controller of the robot with the parameters a scenario's `controller:` block would give: the
// keyword arguments go through the scenario reader (same names, same defaults, same checks).
struct PyController {
  std::unique_ptr<psmc::Controller> c;
  psmc::Sensors s;
  psmc::Reference r;
  psmc::Command cmd;
  int k;

  PyController(const Robot& robot, const std::string& kind, const std::string& form, const py::kwargs& params)
      : s(robot.model.k), r(robot.model.k), cmd(robot.model.k), k(robot.model.k) {
    py::dict spec;
    spec["kind"] = kind;
    spec["form"] = form;
    py::module_ np = py::module_::import("numpy");
    for (auto item : params) {
      // arrays become lists, so that the block reads like YAML
      py::object v = py::reinterpret_borrow<py::object>(item.second);
      if (py::isinstance(v, np.attr("ndarray"))) v = v.attr("tolist")();
      spec[item.first] = v;
    }
    const std::string text = py::module_::import("json").attr("dumps")(spec).cast<std::string>();
    YAML::Node node;
    try {
      node = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      throw psmc::InputError("", "controller", std::string("the parameters are not a mapping: ") + e.what());
    }
    const psmc::io::YamlCursor cursor{node, "", ""};
    c = psmc::make_controller(robot.model, psmc::io::parse_controller_with_defaults(&cursor, robot.model));
  }

  // the readings of one sample into s, each [k]
  void sense(const VectorXd& theta, const VectorXd& dtheta, const VectorXd& q, const VectorXd& dq) {
    for (auto [v, name] : {std::pair{&theta, "theta"}, {&dtheta, "dtheta"}, {&q, "q"}, {&dq, "dq"}})
      if (v->size() != k)
        throw psmc::InputError("", name, "expected " + std::to_string(k) + " entries, got " + std::to_string(v->size()));
    s.theta = theta;
    s.dtheta = dtheta;
    s.q = q;
    s.dq = dq;
  }
};

// One run of a scenario file: the log as a NumPy array that owns the C++ rows (no copy), the
// metrics as metrics.json writes them.
struct RunResult {
  std::vector<std::string> columns;
  py::array_t<double> data;
  std::string metrics_json;
  std::string status;
  std::string name;
};

// The result of a run (GIL held again): the log's rows move into a capsule the array keeps alive.
RunResult to_result(psmc::ScenarioResult&& res) {
  RunResult out;
  out.name = res.name;
  out.columns = psmc::log_columns(res.sim.log.k);
  out.status = psmc::to_string(res.sim.health().status);
  std::ostringstream js;
  psmc::io::JsonWriter w(js);
  psmc::io::write_run_metrics(w, res);
  out.metrics_json = js.str();
  auto* rows = new std::vector<double>(std::move(res.sim.log.values));
  py::capsule owner(rows, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  const py::ssize_t cols = static_cast<py::ssize_t>(out.columns.size());
  const py::ssize_t n = cols > 0 ? static_cast<py::ssize_t>(rows->size()) / cols : 0;
  out.data = py::array_t<double>({n, cols}, {cols * static_cast<py::ssize_t>(sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
                                 rows->data(), owner);
  return out;
}

RunResult run_file(const std::string& path, const std::vector<std::string>& overrides) {
  psmc::ScenarioResult res;
  {
    // the run does not touch Python objects: other Python threads go on meanwhile
    py::gil_scoped_release release;
    const psmc::Scenario sc = psmc::io::load_scenario(path, overrides);
    res = psmc::run_scenario(sc);
  }
  return to_result(std::move(res));
}

// The name a scenario given as a dict has in messages (the file of a scenario file).
constexpr const char* kDictFile = "<dict>";

// A Python value of a scenario dict as the YAML node a scenario file would give: mappings with
// string keys, lists and tuples (and NumPy arrays), numbers (floats in shortest round-trip form,
// so they read back to the same doubles), booleans, strings, paths and None. `key` is the dotted
// path for messages.
YAML::Node to_yaml(py::handle v, const std::string& key) {
  const auto child = [&key](const std::string& k) { return key.empty() ? k : key + "." + k; };
  if (v.is_none()) return YAML::Node(YAML::NodeType::Null);
  if (py::isinstance<py::bool_>(v)) return YAML::Node(v.cast<bool>() ? "true" : "false");
  if (py::isinstance<py::str>(v)) return YAML::Node(v.cast<std::string>());
  if (py::isinstance<py::dict>(v)) {
    YAML::Node n(YAML::NodeType::Map);
    for (auto item : py::reinterpret_borrow<py::dict>(v)) {
      if (!py::isinstance<py::str>(item.first))
        throw psmc::InputError(kDictFile, key, "expected string keys, got " + py::repr(item.first).cast<std::string>());
      const std::string k = item.first.cast<std::string>();
      n[k] = to_yaml(item.second, child(k));
    }
    return n;
  }
  py::module_ np = py::module_::import("numpy");
  if (py::isinstance(v, np.attr("ndarray"))) return to_yaml(v.attr("tolist")(), key);
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    YAML::Node n(YAML::NodeType::Sequence);
    std::size_t i = 0;
    for (auto e : py::reinterpret_borrow<py::sequence>(v)) n.push_back(to_yaml(e, child(std::to_string(i++))));
    return n;
  }
  if (py::isinstance(v, np.attr("bool_"))) return YAML::Node(v.cast<bool>() ? "true" : "false");
  if (py::isinstance(v, np.attr("integer")) || py::isinstance<py::int_>(v))
    return YAML::Node(py::str(py::reinterpret_borrow<py::object>(v).attr("__index__")()).cast<std::string>());
  if (py::isinstance<py::float_>(v) || py::isinstance(v, np.attr("floating"))) {
    const double d = v.cast<double>();
    // the YAML spellings the scenario reader knows; NaN is then refused naming the key
    if (std::isinf(d)) return YAML::Node(d > 0 ? ".inf" : "-.inf");
    if (std::isnan(d)) return YAML::Node(".nan");
    return YAML::Node(py::repr(py::float_(d)).cast<std::string>());
  }
  if (py::hasattr(v, "__fspath__")) return YAML::Node(py::module_::import("os").attr("fspath")(v).cast<std::string>());
  throw psmc::InputError(kDictFile, key,
                         "expected a mapping, list, number, string or None, got " +
                             py::str(v.get_type().attr("__name__")).cast<std::string>());
}

// A scenario given as a dict with the structure of a scenario file: relative paths in it resolve
// against base_dir; messages name the file "<dict>". Without a `name`, the run is called "scenario".
RunResult run_dict(const py::dict& scenario, const std::string& base_dir, const std::vector<std::string>& overrides) {
  psmc::io::YamlCursor root{to_yaml(scenario, ""), kDictFile, ""};
  if (!static_cast<const YAML::Node&>(root.node)["name"]) root.node["name"] = "scenario";
  psmc::ScenarioResult res;
  {
    py::gil_scoped_release release;
    for (const auto& o : overrides) psmc::io::apply_override(root, o);
    if (!overrides.empty()) root.sets = std::make_shared<const std::vector<std::string>>(overrides);
    const psmc::Scenario sc = psmc::io::scenario_from_yaml(root, base_dir);
    res = psmc::run_scenario(sc);
  }
  return to_result(std::move(res));
}

// ControllerParams as the dict of a scenario's `controller:` block: the keys and values
// io::controller_params_yaml writes (`psmc tune --out`), as Python numbers and lists.
py::dict params_dict(const psmc::ControllerParams& p) {
  py::dict d;
  d["kind"] = p.kind == psmc::ControllerParams::Kind::psmc ? "psmc" : p.kind == psmc::ControllerParams::Kind::pd ? "pd" : "tomei";
  d["form"] = p.form == psmc::ControllerParams::Form::discrete ? "discrete" : "continuous";
  d["T"] = p.T;
  const auto list = [](const VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  d["K_P"] = list(p.K_P);
  d["K_I"] = list(p.K_I);
  d["K_D"] = list(p.K_D);
  d["Gamma"] = list(p.Gamma);
  d["lambda"] = list(p.lambda);
  d["D_a"] = list(p.D_a);
  py::dict lq;
  lq["q_phi"] = p.lq.q_phi;
  lq["q_dphi"] = p.lq.q_dphi;
  lq["q_tauI"] = p.lq.q_tauI;
  lq["r"] = p.lq.r;
  lq["mu"] = p.lq.mu;
  d["lq"] = lq;
  py::dict qbar;
  qbar["tolerance"] = p.qbar.tolerance;
  qbar["residual_tolerance"] = p.qbar.residual_tolerance;
  qbar["r_max"] = p.qbar.r_max;
  d["qbar"] = qbar;
  d["max_speed"] = p.max_speed;
  d["range_margin"] = p.range_margin;
  return d;
}

// The gain design of docs/gain_design.md for the robot at sample period T, with the options a
// user is likely to change; the others keep GainDesignOptions' defaults (those of `psmc tune`).
psmc::GainDesign design(const Robot& r, double T, int poses, const std::vector<VectorXd>& extra_poses, double margin,
                        double min_damping, double dominance, double backoff, int max_backoff, int inertia_samples,
                        bool strict) {
  psmc::GainDesignOptions opt;
  opt.poses = poses;
  opt.margin = margin;
  opt.backoff = backoff;
  if (!(min_damping >= 0.0 && min_damping <= 1.0)) throw psmc::InputError("", "min_damping", "expected a damping ratio in [0, 1]");
  opt.min_damping = min_damping;
  if (!(dominance >= 1.0) || !std::isfinite(dominance)) throw psmc::InputError("", "dominance", "expected a finite factor >= 1");
  opt.dominance = dominance;
  if (max_backoff < 0) throw psmc::InputError("", "max_backoff", "expected a count >= 0");
  opt.max_backoff = max_backoff;
  if (inertia_samples < 1) throw psmc::InputError("", "inertia_samples", "expected at least 1 sample");
  opt.inertia_samples = inertia_samples;
  for (std::size_t i = 0; i < extra_poses.size(); ++i) {
    const std::string key = "extra_poses[" + std::to_string(i) + "]";
    if (extra_poses[i].size() != r.model.k)
      throw psmc::InputError("", key, "expected " + std::to_string(r.model.k) + " entries, got " + std::to_string(extra_poses[i].size()));
    if (!extra_poses[i].allFinite()) throw psmc::InputError("", key, "every entry must be finite");
  }
  opt.extra_poses = extra_poses;
  psmc::GainDesign d;
  {
    // seconds of numerics on the model alone: other Python threads go on meanwhile
    py::gil_scoped_release release;
    d = psmc::design_gains(r.model, T, opt);
  }
  if (strict && !d.ok) {
    std::string why = "the gain design for " + r.model.name + " missed its targets (try a smaller T):";
    for (const auto& line : d.account) why += "\n  " + line;
    throw psmc::DesignError(why);
  }
  return d;
}

// One field of every joint of a design, as a [k] array.
template <double psmc::JointGainDesign::*field>
VectorXd per_joint(const psmc::GainDesign& d) {
  VectorXd v(static_cast<Eigen::Index>(d.joints.size()));
  for (std::size_t i = 0; i < d.joints.size(); ++i) v[static_cast<Eigen::Index>(i)] = d.joints[i].*field;
  return v;
}

// A study planned once (psmc.sweep, docs/python.md): in the caller's process, or once per Dask
// worker process (psmc._study_plan caches it).
struct StudyPlanHandle {
  psmc::StudyPlan plan;
};

std::unique_ptr<StudyPlanHandle> plan_study_file(const std::string& path, const std::vector<std::string>& sets, int threads) {
  py::gil_scoped_release nogil;
  return std::make_unique<StudyPlanHandle>(StudyPlanHandle{psmc::plan_study(psmc::load_study(path, sets), threads)});
}

// The rows of `runs` on `threads` threads (0: every core), in the order of `runs`: (row, status,
// sim_time_s, task_time_s) each.
std::vector<std::tuple<std::string, std::string, double, double>> plan_rows(const StudyPlanHandle& h,
                                                                            const std::vector<long>& runs) {
  std::vector<std::tuple<std::string, std::string, double, double>> out(runs.size());
  py::gil_scoped_release nogil;
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i] < 0 || runs[i] >= h.plan.study.runs())
      throw psmc::InputError("", "runs", "run " + std::to_string(runs[i]) + " is not a run of the study (0 to " +
                                             std::to_string(h.plan.study.runs() - 1) + ")");
  // kLaneWidth runs at a time, as psmc sweep computes them (the rows do not depend on it)
  const std::size_t chunk = static_cast<std::size_t>(psmc::kLaneWidth);
  for (std::size_t a = 0; a < runs.size(); a += chunk) {
    const std::vector<long> part(runs.begin() + static_cast<long>(a), runs.begin() + static_cast<long>(std::min(runs.size(), a + chunk)));
    std::vector<psmc::StudyRow> rows = psmc::study_rows(h.plan, part);
    for (std::size_t i = 0; i < part.size(); ++i)
      out[a + i] = {std::move(rows[i].row), std::move(rows[i].status), rows[i].sim_time_s, rows[i].task_time_s};
  }
  return out;
}

// A sweep's counts and timings as a dict.
py::dict summary_dict(const psmc::StudySummary& s) {
  py::dict d;
  d["runs"] = s.runs;
  d["reused"] = s.reused;
  d["ok"] = s.ok;
  d["faulted"] = s.faulted;
  d["diverged"] = s.diverged;
  d["refused"] = s.refused;
  d["invalid"] = s.invalid;
  d["wall_time_s"] = s.wall_time_s;
  d["task_time_s"] = s.task_time_s;
  d["sim_time_s"] = s.sim_time_s;
  return d;
}

// DIR as `psmc sweep` writes it, from rows computed elsewhere (a Dask cluster).
py::dict plan_write(const StudyPlanHandle& h, const std::string& dir, const std::vector<std::string>& rows,
                    const std::vector<long>& ran, double wall_time_s, double task_time_s, double sim_time_s, int threads) {
  py::gil_scoped_release nogil;
  psmc::StudySummary timing;
  timing.reused = h.plan.study.runs() - static_cast<long>(ran.size());
  timing.wall_time_s = wall_time_s;
  timing.task_time_s = task_time_s;
  timing.sim_time_s = sim_time_s;
  for (long r : ran) psmc::record_study_row(dir, r, rows.at(static_cast<std::size_t>(r)));
  const psmc::StudySummary s = psmc::write_study_results(h.plan, dir, rows, timing, threads);
  py::gil_scoped_acquire gil;
  return summary_dict(s);
}

py::dict plan_sweep(const StudyPlanHandle& h, const std::string& dir, int threads, bool force) {
  psmc::StudyOptions opt;
  opt.threads = threads;
  opt.force = force;
  psmc::StudySummary s;
  {
    py::gil_scoped_release nogil;
    s = psmc::run_study(h.plan, dir, opt);
  }
  return summary_dict(s);
}

}  // namespace

PYBIND11_MODULE(_psmc, m) {
  m.doc() = "psmc: Proxy-based Sliding Mode Control of compliant-joint arms (C++ core)";
  // psmc.InputError is a ValueError carrying file, key and message (a ModelError of a robot file
  // too); other psmc errors map to psmc.Error (a RuntimeError)
  static py::exception<psmc::Error> error(m, "Error", PyExc_RuntimeError);
  static py::object input_error = py::reinterpret_steal<py::object>(
      PyErr_NewException("psmc._psmc.InputError", PyExc_ValueError, nullptr));
  m.attr("InputError") = input_error;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const psmc::InputError& e) {
      py::object ex = input_error(e.what());
      ex.attr("file") = e.file;
      ex.attr("key") = e.key;
      ex.attr("message") = e.message;
      PyErr_SetObject(input_error.ptr(), ex.ptr());
    } catch (const psmc::ModelError& e) {
      // a robot file that is not a valid model: bad input too, named inside the message
      py::object ex = input_error(e.what());
      ex.attr("file") = "";
      ex.attr("key") = "";
      ex.attr("message") = e.what();
      PyErr_SetObject(input_error.ptr(), ex.ptr());
    } catch (const psmc::Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });

  py::class_<Robot>(m, "Robot", "A serial compliant-joint arm: the model of a URDF and an actuator file")
      .def_static("load", &load, py::arg("urdf") = py::none(), py::arg("actuators") = py::none(),
                  "The robot of URDF + ACTUATORS (YAML); with neither, the built-in compact4")
      .def_property_readonly("k", [](const Robot& r) { return r.model.k; })
      .def_property_readonly("name", [](const Robot& r) { return r.model.name; })
      .def_property_readonly("joint_names",
                             [](const Robot& r) {
                               std::vector<std::string> n;
                               for (const auto& l : r.model.links) n.push_back(l.joint_name);
                               return n;
                             })
      .def_property_readonly("K_t", [](const Robot& r) { return r.model.K_t; }, "[k] transmission stiffness [N m/rad]")
      .def_property_readonly("D_t", [](const Robot& r) { return r.model.D_t; }, "[k] transmission damping [N m s/rad]")
      .def_property_readonly("B", [](const Robot& r) { return r.model.B; }, "[k] motor inertia [kg m^2]")
      .def_property_readonly("D_m", [](const Robot& r) { return r.model.D_m; }, "[k] motor damping [N m s/rad]")
      .def_property_readonly("torque_limit", [](const Robot& r) { return r.model.Gamma; }, "[k] Γ [N m]")
      .def_property_readonly("q_min", [](const Robot& r) { return r.model.q_min; })
      .def_property_readonly("q_max", [](const Robot& r) { return r.model.q_max; })
      .def(
          "mass_matrix",
          [](Robot& r, const VectorXd& q) -> MatrixXd {
            r.check(q, "q");
            return psmc::crba(r.model, r.data, q);
          },
          py::arg("q"), "M(q) [k×k] of eq. (3) by CRBA")
      .def(
          "coriolis",
          [](Robot& r, const VectorXd& q, const VectorXd& dq) -> VectorXd {
            r.check(q, "q");
            r.check(dq, "dq");
            // c(q, q̇) = RNEA(q, q̇, 0) without gravity
            return psmc::rnea(r.model, r.data, q, dq, VectorXd::Zero(r.model.k), false);
          },
          py::arg("q"), py::arg("dq"), "the vector c(q, q̇) of eq. (3) (Coriolis and centrifugal torques)")
      .def(
          "gravity",
          [](Robot& r, const VectorXd& q) -> VectorXd {
            r.check(q, "q");
            return psmc::gravity(r.model, r.data, q);
          },
          py::arg("q"), "g(q) [k] of eq. (3)")
      .def(
          "gravity_jacobian",
          [](Robot& r, const VectorXd& q) -> MatrixXd {
            r.check(q, "q");
            psmc::gravity_and_jacobian(r.model, r.data, q);
            return r.data.dgdq;
          },
          py::arg("q"), "∂g/∂q [k×k]")
      .def(
          "forward_dynamics",
          [](Robot& r, const VectorXd& q, const VectorXd& dq, const VectorXd& tau) -> VectorXd {
            r.check(q, "q");
            r.check(dq, "dq");
            r.check(tau, "tau");
            return psmc::forward_dynamics(r.model, r.data, q, dq, tau);
          },
          py::arg("q"), py::arg("dq"), py::arg("tau"), "q̈ = M⁻¹(τ − c − g), eq. (3)")
      .def(
          "equivalent_position",
          [](Robot& r, const VectorXd& theta) -> VectorXd {
            r.check(theta, "theta");
            psmc::reset_qbar(r.qbar, theta);
            if (!psmc::solve_qbar(r.model, r.qbar, theta, VectorXd::Zero(r.model.k)))
              throw psmc::Error("equivalent_position: Newton-Raphson did not converge");
            return r.qbar.qbar;
          },
          py::arg("theta"), "q̄ with g(q̄) = K_t(θ − q̄) by Newton–Raphson (eq. 6–7)");

  py::class_<psmc::LqDesign>(m, "LqDesign", "The LQ torque-loop design of eq. (20)–(30)")
      .def_readonly("K_phi", &psmc::LqDesign::K_phi)
      .def_readonly("K_dphi", &psmc::LqDesign::K_dphi)
      .def_readonly("K_tauI", &psmc::LqDesign::K_tauI)
      .def_readonly("K", &psmc::LqDesign::K)
      .def_readonly("P", &psmc::LqDesign::P)
      .def_readonly("eigenvalues", &psmc::LqDesign::eigenvalues)
      .def_readonly("residual", &psmc::LqDesign::residual);

  m.def(
      "design_lq",
      [](const Robot& r, double mu, std::tuple<double, double, double> q_weights, double rw) {
        psmc::LqWeights w;
        w.mu = mu;
        std::tie(w.q_phi, w.q_dphi, w.q_tauI) = q_weights;
        w.r = rw;
        psmc::validate_lq_weights(w);
        py::gil_scoped_release release;
        return psmc::design_lq(r.model.K_t, r.model.D_t, r.model.B, w);
      },
      py::arg("robot"), py::arg("mu") = 1.0, py::arg("q_weights") = std::make_tuple(1e3, 1e2, 10.0), py::arg("r") = 1.0,
      "LQ gains with the prescribed degree of stability μ (eq. 29–30) for the robot's actuators");

  py::class_<PyController>(m, "Controller",
                           "A controller of the robot (kind psmc, pd or tomei; form discrete or continuous) with the "
                           "parameters of a scenario's controller block as keyword arguments")
      .def(py::init<const Robot&, const std::string&, const std::string&, const py::kwargs&>(), py::arg("robot"),
           py::arg("kind") = "psmc", py::arg("form") = "discrete")
      .def(
          "reset",
          [](PyController& pc, const VectorXd& theta, const VectorXd& dtheta, const VectorXd& q, const VectorXd& dq) {
            pc.sense(theta, dtheta, q, dq);
            pc.c->reset(pc.s);
          },
          py::arg("theta"), py::arg("dtheta"), py::arg("q"), py::arg("dq"), "Starts from these readings (sample 0)")
      .def(
          "update",
          [](PyController& pc, double t, double period, const VectorXd& theta, const VectorXd& dtheta, const VectorXd& q,
             const VectorXd& dq, const VectorXd& q_d, const VectorXd& dq_d) -> VectorXd {
            pc.sense(theta, dtheta, q, dq);
            if (q_d.size() != pc.k || dq_d.size() != pc.k)
              throw psmc::InputError("", q_d.size() != pc.k ? "q_d" : "dq_d",
                                     "expected " + std::to_string(pc.k) + " entries");
            pc.r.q_d = q_d;
            pc.r.dq_d = dq_d;
            pc.c->update(t, period, pc.s, pc.r, pc.cmd);
            return pc.cmd.tau_m;
          },
          py::arg("t"), py::arg("period"), py::arg("theta"), py::arg("dtheta"), py::arg("q"), py::arg("dq"),
          py::arg("q_d"), py::arg("dq_d"), "One sample: τ_m [k]; the other outputs are readable afterwards")
      .def_property_readonly("name", [](const PyController& pc) { return pc.c->name(); })
      .def_property_readonly("period", [](const PyController& pc) { return pc.c->period(); })
      .def_property_readonly("tau_m", [](const PyController& pc) { return pc.cmd.tau_m; })
      .def_property_readonly("qbar", [](const PyController& pc) { return pc.cmd.qbar; })
      .def_property_readonly("proxy", [](const PyController& pc) { return pc.cmd.p; })
      .def_property_readonly("tau_r", [](const PyController& pc) { return pc.cmd.tau_r; })
      .def_property_readonly("faults", [](const PyController& pc) { return pc.c->faults(); })
      .def_property_readonly("fault_names", [](const PyController& pc) { return psmc::fault_names(pc.c->faults()); });

  py::class_<RunResult>(m, "_RunResult")
      .def_readonly("name", &RunResult::name)
      .def_readonly("columns", &RunResult::columns)
      .def_readonly("data", &RunResult::data)
      .def_readonly("metrics_json", &RunResult::metrics_json)
      .def_readonly("status", &RunResult::status);
  m.def("_run_dict", &run_dict, py::arg("scenario"), py::arg("base_dir"), py::arg("overrides") = std::vector<std::string>{},
        "Runs a scenario given as a dict with a scenario file's structure (the GIL is released during the run)");

  py::class_<psmc::JointGainDesign>(m, "JointGainDesign", "What the gain design found for one joint")
      .def_readonly("K_P", &psmc::JointGainDesign::K_P)
      .def_readonly("K_D", &psmc::JointGainDesign::K_D)
      .def_readonly("D_a", &psmc::JointGainDesign::D_a)
      .def_readonly("lambda_", &psmc::JointGainDesign::lambda)
      .def_readonly("omega", &psmc::JointGainDesign::omega, "position bandwidth ω_i [rad/s] (after back-off)")
      .def_readonly("omega_reduced", &psmc::JointGainDesign::omega_reduced, "ω_i of the reduced single-joint loop [rad/s]")
      .def_readonly("M_min", &psmc::JointGainDesign::M_min, "smallest M_ii(q) over the sampled poses [kg m²]")
      .def_readonly("M_max", &psmc::JointGainDesign::M_max, "largest M_ii(q) over the sampled poses [kg m²]")
      .def_readonly("M_eff_min", &psmc::JointGainDesign::M_eff_min)
      .def_readonly("damping", &psmc::JointGainDesign::damping, "smallest ζ of the dominant modes of this joint")
      .def_readonly("backoffs", &psmc::JointGainDesign::backoffs);

  py::class_<psmc::GainDesign>(m, "GainDesign", "The gain design of docs/gain_design.md: per-joint gains and the checks")
      .def_readonly("ok", &psmc::GainDesign::ok, "every target met at every pose")
      .def_readonly("joints", &psmc::GainDesign::joints)
      .def_property_readonly("K_P", &per_joint<&psmc::JointGainDesign::K_P>)
      .def_property_readonly("K_D", &per_joint<&psmc::JointGainDesign::K_D>)
      .def_property_readonly("D_a", &per_joint<&psmc::JointGainDesign::D_a>)
      .def_property_readonly("lambda_", &per_joint<&psmc::JointGainDesign::lambda>, "λ [s] (lambda is a Python keyword)")
      .def_property_readonly("omega", &per_joint<&psmc::JointGainDesign::omega>)
      .def_property_readonly("damping", &per_joint<&psmc::JointGainDesign::damping>)
      .def_property_readonly("mu", [](const psmc::GainDesign& d) { return d.params.lq.mu; }, "the torque loop's μ (eq. 29) [1/s]")
      .def_property_readonly("T", [](const psmc::GainDesign& d) { return d.params.T; })
      .def_readonly("spectral_radius", &psmc::GainDesign::spectral_radius, "worst ρ(A_d) over the poses")
      .def_readonly("spectral_radius_high", &psmc::GainDesign::spectral_radius_high, "worst ρ with every gain ×margin")
      .def_readonly("spectral_radius_low", &psmc::GainDesign::spectral_radius_low, "worst ρ with every gain ×1/margin")
      .def_readonly("worst_pose", &psmc::GainDesign::worst_pose)
      .def_readonly("min_damping", &psmc::GainDesign::min_damping, "smallest ζ of the dominant modes over the poses")
      .def_readonly("poses", &psmc::GainDesign::poses)
      .def_readonly("seconds", &psmc::GainDesign::seconds)
      .def_readonly("account", &psmc::GainDesign::account)
      .def_property_readonly("params", [](const psmc::GainDesign& d) { return params_dict(d.params); },
                             "the designed parameters as a scenario's controller block: psmc.Controller(robot, **params)")
      .def(
          "controller_block",
          [](const psmc::GainDesign& d, const std::vector<std::string>& comment) {
            return psmc::io::controller_params_yaml(d.params, comment);
          },
          py::arg("comment") = std::vector<std::string>{},
          "The `controller:` block `psmc tune --out` writes (YAML text; comment lines first)");

  m.def("design_gains", &design, py::arg("robot"), py::arg("T") = 1e-3, py::arg("poses") = 64,
        py::arg("extra_poses") = std::vector<VectorXd>{}, py::arg("margin") = 2.0, py::arg("min_damping") = 0.5,
        py::arg("dominance") = 4.0, py::arg("backoff") = 0.7, py::arg("max_backoff") = 8, py::arg("inertia_samples") = 512,
        py::arg("strict") = true,
        "K_P, K_D, D_a and λ per joint for the robot at sample period T (docs/gain_design.md), as `psmc tune`; "
        "strict: a design that misses its targets raises psmc.Error (else .ok is False). The GIL is released.");
  py::class_<StudyPlanHandle>(m, "_StudyPlan", "A study planned for its runs (psmc.sweep; docs/python.md)")
      .def(py::init(&plan_study_file), py::arg("path"), py::arg("sets") = std::vector<std::string>{},
           py::arg("threads") = 0, "Reads the study file and plans it (every grid point read and checked once)")
      .def_property_readonly("name", [](const StudyPlanHandle& h) { return h.plan.study.name; })
      .def_property_readonly("runs", [](const StudyPlanHandle& h) { return h.plan.study.runs(); })
      .def_property_readonly("header", [](const StudyPlanHandle& h) { return h.plan.header; })
      .def_property_readonly("scenario", [](const StudyPlanHandle& h) { return h.plan.study.scenario; })
      .def_property_readonly("scenario_text", [](const StudyPlanHandle& h) { return py::bytes(h.plan.scenario_text); })
      .def("rows", &plan_rows, py::arg("runs"),
           "(row, status, sim_time_s, task_time_s) of each run index, one after the other (the GIL is released)")
      .def("open", [](const StudyPlanHandle& h, const std::string& dir, bool force) {
             py::gil_scoped_release nogil;
             return psmc::open_study_directory(h.plan, dir, force);
           }, py::arg("dir"), py::arg("force") = false,
           "Prepares DIR as `psmc sweep` does; the rows recorded there ('' for the runs to do)")
      .def("write", &plan_write, py::arg("dir"), py::arg("rows"), py::arg("ran"), py::arg("wall_time_s"),
           py::arg("task_time_s"), py::arg("sim_time_s"), py::arg("threads"),
           "Records the runs `ran` in DIR/runs and writes DIR/results.csv and DIR/study.json")
      .def("sweep", &plan_sweep, py::arg("dir"), py::arg("threads") = 0, py::arg("force") = false,
           "`psmc sweep` into DIR on C++ threads (the GIL is released)");
  m.def("_run_file", &run_file, py::arg("path"), py::arg("overrides") = std::vector<std::string>{},
        "Runs a scenario file with --set style overrides (the GIL is released during the run)");
}
