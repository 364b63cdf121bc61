// Running a parsed scenario: controller + closed loop + metrics.
#include "psmc/experiments/scenario.hpp"

#include <cmath>
#include <memory>

#include "psmc/control/lq_design.hpp"
#include "psmc/errors.hpp"
#include "psmc/analysis/gain_design.hpp"

namespace psmc {

DesignError scenario_design_error(const Scenario& sc, const DesignError& e) {
  const std::string file = sc.file.empty() ? std::string() : sc.file + ": ";
  const auto* lq = dynamic_cast<const LqDesignError*>(&e);
  if (!lq) return DesignError(file + "controller: " + e.what());
  // the LQ design's messages name its weights' key, controller.lq
  const std::string key = lq->weight == LqWeight::mu  ? "controller.lq.mu"
                          : lq->weight == LqWeight::r ? "controller.lq.r"
                                                      : "controller.lq";
  return DesignError(file + key + ": " + lq->text);
}

ScenarioResult run_scenario(const Scenario& sc, const ExternalTorque& tau_ext) {
  ScenarioResult out;
  out.name = sc.name;
  out.Gamma = sc.controller.Gamma;
  std::unique_ptr<Controller> controller;
  try {
    controller = make_controller(sc.model, sc.controller);
  } catch (const DesignError& e) {
    // the design was asked for by the scenario's controller section: name the file
    if (sc.file.empty()) throw;
    throw scenario_design_error(sc, e);
  }
  SimOptions opt = sc.sim;
  const double T = sc.controller.T;
  // a run diverges where the controller's range and speed checks would fault (docs/simulator.md)
  opt.divergence.range_margin = sc.controller.range_margin;
  opt.divergence.max_speed = sc.controller.max_speed;
  // the interaction metrics are computed from the samples
  if (!sc.interaction.empty()) opt.keep_trace = true;
  // the plant may be another robot than the controller's (plant_model:, docs/scenarios.md)
  const Model& plant = sc.plant();
  Simulator sim(plant, opt);
  // contacts and forces of the scenario (docs/interaction.md), plus the caller's hook
  std::shared_ptr<InteractionModel> inter;
  if (!sc.interaction.empty()) {
    inter = std::make_shared<InteractionModel>(plant, sc.interaction, T, std::lround(opt.duration / T) + 1);
    if (tau_ext)
      sim.set_external_torque([inter, tau_ext, extra = Eigen::VectorXd(Eigen::VectorXd::Zero(sc.model.k))](
                                  double t, const VecRef& x, VecMut tau) mutable {
        inter->evaluate(t, x, tau);
        tau_ext(t, x, extra);
        tau += extra;
      });
    else
      sim.set_external_torque(make_external_torque(inter));
  } else if (tau_ext) {
    sim.set_external_torque(tau_ext);
  }
  // the chatter metric counts over the detector's window (the default one when the detector is off)
  MetricsSpec metrics = sc.metrics;
  if (sc.controller.oscillation.samples > 0) metrics.chatter_samples = sc.controller.oscillation.samples;
  MetricsRecorder metrics_rec(metrics);
  out.sim = sim.run(*controller, sc.reference, sc.x0, {&metrics_rec});
  out.metrics = metrics_rec.result(out.sim);
  out.metrics.substeps = opt.plant.integrator.method == Integrator::rk4 ? sim.plant().substeps(T) : 0;
  if (inter) out.interaction = compute_interaction_metrics(*inter, out.sim.trace);
  return out;
}

Scenario default_scenario(const Model& model, const std::string& name, double duration) {
  return default_scenario(model, name, duration, default_params(model));
}

Scenario default_scenario(const Model& model, const std::string& name, double duration, const ControllerParams& params) {
  Scenario sc;
  sc.name = name;
  sc.model = model;
  sc.controller = params;
  sc.reference = ReferenceTrajectory::zero(model.k);
  sc.sim.duration = duration;
  sc.x0 = equilibrium_state(model, Eigen::VectorXd::Zero(model.k));
  sc.metrics.jump = Eigen::VectorXd::Zero(model.k);
  return sc;
}

}  // namespace psmc
