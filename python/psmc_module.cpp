// The Python module psmc._psmc (docs/python.md): the robot model, its dynamics, q̄ and the LQ
// design over NumPy arrays. Vectors cross the boundary as float64 arrays; a wrong length or a
// bad value raises psmc.InputError naming the argument.
#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>

#include <yaml-cpp/yaml.h>

#include "psmc/control/controller.hpp"
#include "psmc/control/lq_design.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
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

RunResult run_file(const std::string& path, const std::vector<std::string>& overrides) {
  RunResult out;
  psmc::ScenarioResult res;
  {
    // the run does not touch Python objects: other Python threads go on meanwhile
    py::gil_scoped_release release;
    const psmc::Scenario sc = psmc::io::load_scenario(path, overrides);
    res = psmc::run_scenario(sc);
  }
  out.name = res.name;
  out.columns = psmc::log_columns(res.sim.log.k);
  out.status = psmc::to_string(res.sim.health().status);
  std::ostringstream js;
  psmc::io::JsonWriter w(js);
  psmc::io::write_run_metrics(w, res.metrics, res.sim.controller, res.interaction ? &*res.interaction : nullptr);
  out.metrics_json = js.str();
  // the rows move into a capsule the array keeps alive
  auto* rows = new std::vector<double>(std::move(res.sim.log.values));
  py::capsule owner(rows, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  const py::ssize_t cols = static_cast<py::ssize_t>(out.columns.size());
  const py::ssize_t n = cols > 0 ? static_cast<py::ssize_t>(rows->size()) / cols : 0;
  out.data = py::array_t<double>({n, cols}, {cols * static_cast<py::ssize_t>(sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
                                 rows->data(), owner);
  return out;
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
  m.def("_run_file", &run_file, py::arg("path"), py::arg("overrides") = std::vector<std::string>{},
        "Runs a scenario file with --set style overrides (the GIL is released during the run)");
}
