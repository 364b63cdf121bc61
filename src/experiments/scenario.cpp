// Running a parsed scenario: controller + closed loop + metrics.
#include "psmc/experiments/scenario.hpp"

#include <cmath>
#include <memory>

#include "psmc/control/lq_design.hpp"
#include "psmc/errors.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "psmc/sim/lanes.hpp"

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

namespace {

// The loop's options of sc: a run diverges where the controller's range and speed checks would
// fault (docs/simulator.md); the interaction metrics are computed from the samples.
SimOptions run_options(const Scenario& sc) {
  SimOptions opt = sc.sim;
  opt.divergence.range_margin = sc.controller.range_margin;
  opt.divergence.max_speed = sc.controller.max_speed;
  if (!sc.interaction.empty()) opt.keep_trace = true;
  return opt;
}

// The metrics of sc: the chatter metric counts over the detector's window (the default one when
// the detector is off).
MetricsSpec metrics_spec(const Scenario& sc) {
  MetricsSpec metrics = sc.metrics;
  if (sc.controller.oscillation.samples > 0) metrics.chatter_samples = sc.controller.oscillation.samples;
  return metrics;
}

// sc as a run in lanes (its automatic sub-steps resolved).
LaneRun lane_run(const Scenario& sc) {
  LaneRun r;
  r.model = &sc.model;
  r.params = &sc.controller;
  r.plant = &sc.plant();
  r.reference = &sc.reference;
  r.x0 = sc.x0;
  r.sim = run_options(sc);
  r.sim.plant.integrator = resolve_integrator(sc.plant(), sc.controller.T, r.sim.plant.integrator);
  return r;
}

}  // namespace

bool runs_in_lanes(const Scenario& sc) {
  return lanes_enabled() && sc.interaction.empty() && lane_unsupported(lane_run(sc)).empty();
}

std::vector<ScenarioResult> run_scenarios(const std::vector<const Scenario*>& scenarios) {
  const std::size_t n = scenarios.size();
  std::vector<ScenarioResult> out(n);
  std::vector<LaneRun> runs(n);
  std::vector<char> lanes(n, 0), done(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Scenario& sc = *scenarios[i];
    if (!lanes_enabled() || !sc.interaction.empty()) continue;
    runs[i] = lane_run(sc);
    lanes[i] = lane_unsupported(runs[i]).empty();
  }
  std::vector<MetricsRecorder> recs;
  recs.reserve(n);
  for (std::size_t i = 0; i < n; ++i) recs.emplace_back(metrics_spec(*scenarios[i]));
  for (std::size_t i = 0; i < n; ++i) {
    if (!lanes[i] || done[i]) continue;
    // a batch: run i and the next compatible runs, up to kLaneWidth
    std::vector<std::size_t> batch{i};
    for (std::size_t j = i + 1; j < n && batch.size() < static_cast<std::size_t>(kLaneWidth); ++j)
      if (lanes[j] && !done[j] && lane_compatible(runs[i], runs[j])) batch.push_back(j);
    std::vector<LaneRun> br;
    for (std::size_t j : batch) {
      runs[j].recorders = {&recs[j]};
      br.push_back(runs[j]);
      done[j] = 1;
    }
    const std::vector<std::optional<SimResult>> res = run_in_lanes(br);
    for (std::size_t b = 0; b < batch.size(); ++b) {
      if (!res[b]) continue;  // left the healthy path: the scalar loop below
      const std::size_t j = batch[b];
      const Scenario& sc = *scenarios[j];
      ScenarioResult& o = out[j];
      o.name = sc.name;
      o.Gamma = sc.controller.Gamma;
      o.sim = *res[b];
      o.metrics = recs[j].result(o.sim);
      o.metrics.substeps = runs[j].sim.plant.integrator.substeps;
      done[j] = 2;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (done[i] != 2) out[i] = run_scenario(*scenarios[i]);
  return out;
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
  const SimOptions opt = run_options(sc);
  const double T = sc.controller.T;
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
  MetricsRecorder metrics_rec(metrics_spec(sc));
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
