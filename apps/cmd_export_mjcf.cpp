// psmc export-mjcf [--urdf F --actuators F] [--scenario S [--set k=v ...]]: the robot as an
// MJCF model for MuJoCo, on stdout (open it with `mujoco-simulate arm.xml`; docs/mujoco.md).
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "psmc/errors.hpp"
#include "psmc/sim/interaction.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"
#include "psmc/experiments/scenario_file.hpp"

namespace psmc::cli {

void add_export_mjcf_command(CLI::App& app) {
  struct Opts {
    RobotOptions robot;
    std::string scenario;
    std::vector<std::string> sets;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("export-mjcf", "write the robot (or a scenario's model) as MuJoCo MJCF XML to stdout");
  o->robot.add_to(*sub);
  sub->add_option("--scenario", o->scenario, "take the model (actuator overrides, MuJoCo options, obstacles) from a scenario");
  sub->add_option("--set", o->sets, "override a scenario key before validation: dotted.key=YAML value (repeatable)");
  sub->callback([o]() {
    if (!o->scenario.empty() && !o->robot.urdf.empty())
      throw InputError("", "--scenario", "give either --scenario or --urdf/--actuators (the scenario names its robot)");
    if (o->scenario.empty() && !o->sets.empty()) throw InputError("", "--set", "only with --scenario");
    if (!o->scenario.empty()) {
      // the model the MuJoCo plant of this scenario would compile: PlantOptions::mujoco carries
      // the scenario's MJCF options (contacts, extra_worldbody for obstacles), the step T / substeps
      const Scenario sc = io::load_scenario(o->scenario, o->sets);
      sim::MjcfOptions mjcf = sc.sim.plant.mujoco;
      mjcf.timestep = sc.controller.T / resolve_integrator(sc.plant(), sc.controller.T, sc.sim.plant.integrator).substeps;
      // for viewing: floor, lights, cameras, the interactions' obstacles and the initial state
      const Eigen::VectorXd q0 = sc.x0.head(sc.model.k);
      mjcf.scene = true;
      mjcf.pose = q0;
      mjcf.keyframe = sc.x0;
      mjcf.extra_worldbody += obstacles_mjcf(sc.plant(), sc.interaction, q0);
      std::cout << sim::mjcf_from_model(sc.plant(), mjcf);
      return;
    }
    // the robot alone, at the default plant step (T = 1 ms, the model's default RK4 sub-steps);
    // only the default T is needed, so no gains are designed (docs/gain_design.md)
    const Model model = o->robot.load();
    sim::MjcfOptions mjcf;
    const double T = ControllerParams{}.T;
    mjcf.timestep = T / auto_substeps(model, T);
    mjcf.scene = true;
    std::cout << sim::mjcf_from_model(model, mjcf);
  });
}

}  // namespace psmc::cli
