// Running a parsed scenario: controller + closed loop + metrics.
#include "psmc/sim/scenario.hpp"

namespace psmc {

ScenarioResult run_scenario(const Scenario& sc, const ExternalTorque& tau_ext) {
  ScenarioResult out;
  out.name = sc.name;
  auto controller = make_controller(sc.model, sc.controller);
  SimOptions opt = sc.sim;
  opt.T = sc.controller.T;
  Simulator sim(sc.model, opt);
  if (tau_ext) sim.set_external_torque(tau_ext);
  out.sim = sim.run(*controller, sc.reference, sc.x0);
  out.metrics = compute_metrics(out.sim.trace, sc.metrics);
  out.metrics.wall_time_s = out.sim.wall_time_s;
  return out;
}

Scenario default_scenario(const Model& model, const std::string& name, double duration) {
  Scenario sc;
  sc.name = name;
  sc.model = model;
  sc.controller = default_params(model);
  sc.reference = ReferenceTrajectory::zero(model.k);
  sc.sim.T = sc.controller.T;
  sc.sim.duration = duration;
  sc.x0 = equilibrium_state(model, Eigen::VectorXd::Zero(model.k));
  sc.metrics.jump = Eigen::VectorXd::Zero(model.k);
  return sc;
}

}  // namespace psmc
