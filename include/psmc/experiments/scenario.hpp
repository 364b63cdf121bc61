#pragma once
// A scenario: everything one closed-loop run needs, already parsed and validated (the YAML
// reader is experiments/scenario_file.hpp; scenario.hpp and scenario.cpp never read files). run_scenario() is the entry
// point of `psmc run` and `psmc paper`.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "psmc/analysis/interaction_metrics.hpp"
#include "psmc/analysis/metrics.hpp"
#include "psmc/control/controller.hpp"
#include "psmc/errors.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/interaction.hpp"
#include "psmc/sim/reference.hpp"
#include "psmc/sim/simulation.hpp"

namespace psmc {

struct Scenario {
  std::string name;            ///< run name (output files DIR/NAME.csv, key in metrics.json)
  std::string file;            ///< the scenario file ("" when built in code)
  std::string description;     ///< free text
  Model model;                 ///< the robot, actuator overrides applied, validated (the controller's model)
  /// The plant's robot when it differs from `model` (`plant_model:`, docs/scenarios.md): the
  /// simulator, its interactions and the initial rest state use it, the controller, its gain
  /// design and the loop guard keep `model`. Empty: the plant is `model`.
  std::optional<Model> plant_model;
  ControllerParams controller; ///< defaults of the model with the scenario's overrides, validated
  ReferenceTrajectory reference;
  SimOptions sim;              ///< plant, sensors, duration, output (T is controller.T)
  Eigen::VectorXd x0;          ///< [4k] initial plant state [q; θ; q̇; θ̇]
  MetricsSpec metrics;         ///< event time and jump per joint (docs/method.md §9)
  InteractionSpec interaction; ///< contacts and forces on link points (docs/interaction.md); empty: none

  /// The model the plant is simulated with: *plant_model if set, else model.
  const Model& plant() const { return plant_model ? *plant_model : model; }
};

struct ScenarioResult {
  std::string name;
  SimResult sim;
  RunMetrics metrics;  ///< docs/method.md §9 (wall_time_s = sim.wall_time_s)
  std::optional<InteractionMetrics> interaction;  ///< set when the scenario has interactions
  Eigen::VectorXd Gamma;  ///< [k] the controller's Γ [N m] (metrics.json, for plots)
};

/// A DesignError raised while building the scenario's controller, named by its key: "FILE:
/// controller.lq: …" (or controller.lq.mu, controller.lq.r, by LqDesignError::weight) for the LQ
/// design instead of the function name "design_lq: …", "FILE: controller: …" otherwise
/// (docs/errors.md, section 6).
DesignError scenario_design_error(const Scenario& sc, const DesignError& e);

/// Builds the controller (make_controller), simulates and computes the metrics.
/// tau_ext: optional external joint torque hook (contacts, pushes), added to the torque of
/// sc.interaction; with interactions the result carries their safety metrics.
ScenarioResult run_scenario(const Scenario& sc, const ExternalTorque& tau_ext = {});

/// Whether run_scenarios runs `sc` in SIMD lanes (psmc/sim/lanes.hpp, docs/simulator.md "Batches in
/// SIMD lanes"): no interactions, and a run lane_unsupported accepts (the discrete PSMC or PD
/// cascade, ideal sensors, our plant with RK4). Resolves the automatic sub-steps (auto_substeps).
bool runs_in_lanes(const Scenario& sc);

/// run_scenario of every scenario, in order. Those runs_in_lanes accepts run in SIMD lanes, up to
/// kLaneWidth compatible ones together; a lane that leaves the healthy path (a fault, a divergence)
/// is run again by run_scenario. A scenario's result does not depend on the others it ran with
/// (the lanes are independent, and their arithmetic is the same in every instruction set), so a
/// study's rows are the same for any thread count, batch or resume; it agrees with run_scenario's
/// to round-off (tests/test_lanes.cpp). Throws when a scenario's controller does not validate or
/// design (InputError, DesignError; run_scenario of that scenario alone names its key).
std::vector<ScenarioResult> run_scenarios(const std::vector<const Scenario*>& scenarios);

/// A scenario in code: the model's default controller, zero reference, rest at q = 0.
Scenario default_scenario(const Model& model, const std::string& name, double duration);
/// The same with the given controller parameters (no design runs; the sub-steps for params.T).
Scenario default_scenario(const Model& model, const std::string& name, double duration, const ControllerParams& params);

}  // namespace psmc
