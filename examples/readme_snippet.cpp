// The library snippet of README.md ("Using the library") as a complete program: the default
// robot, its default parameters, a PSMC controller driven a few samples towards a constant
// reference from rest; prints τ_m. What each target gives (examples/CMakeLists.txt):
//   psmc::core  psmc/control/controller.hpp: Model, paper_params, make_controller, Sensors, Reference, Command
//   psmc::io    psmc/io/robot_files.hpp: load_default_robot (<prefix>/share/psmc/models/compact4.*)
// For another robot, default_params (psmc/analysis/gain_design.hpp, psmc::sim) designs the gains.
#include <cstdio>

#include "psmc/control/controller.hpp"
#include "psmc/io/robot_files.hpp"

int main() {
  const psmc::Model model = psmc::io::load_default_robot();             // compact4, docs/model.md
  const psmc::ControllerParams params = psmc::paper_params(model);      // the default robot's defaults
  auto ctrl = psmc::make_controller(model, params);
  psmc::Sensors sensors(model.k);      // at rest: θ = q = 0, θ̇ = q̇ = 0
  psmc::Reference reference(model.k);
  reference.q_d.setConstant(0.1);      // constant q_d [rad], q̇_d = 0
  psmc::Command command(model.k);
  ctrl->reset(sensors);
  for (int n = 0; n < 5; ++n) {
    const double t = n * params.T;       // T = 1 ms
    ctrl->update(t, params.T, sensors, reference, command);  // every T: t, period; noexcept, allocation-free
    std::printf("t = %.3f s  tau_m [N m] =", t);
    for (const double tau : command.tau_m) std::printf(" %9.4f", tau);
    std::printf("\n");
  }
  return command.faults == psmc::kFaultNone ? 0 : 1;
}
