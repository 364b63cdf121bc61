#pragma once
// One closed-loop sample (docs/method.md §6), written once and used by both the simulator
// (Simulator::run) and the stability analysis (SampledLoopMap, ContinuousLoopField):
//
// Sampled loop, sample n:
//   τ_m(n) = controller(t_n, s_n, r_n)                 (Controller::update)
//   x_{n+1} = x_n advanced over [t_n, t_n + T] with τ_m(n) held  (Plant::advance)
// Continuous-time loop (a controller in continuous form with states z, ideal sensors):
//   ẏ = [f(t, x, τ_m); ż],  (τ_m, ż) = form(t, s(x), r, z),  y = [x; z]
#include <Eigen/Core>

#include "psmc/fwd.hpp"
#include "psmc/control/controller.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/sim/plant.hpp"

namespace psmc {

/// The signals one sample passes from sensors to controller to plant [k each].
struct LoopSignals {
  Sensors s;
  Reference r;
  Command cmd;
  explicit LoopSignals(int k) : s(k), r(k), cmd(k) {}
};

/// The controller half of sample n: τ_m(n) (and the other outputs) into io.cmd from io.s and io.r.
/// No allocation, no throw.
inline void control_sample(Controller& controller, double t, double T, LoopSignals& io) noexcept {
  controller.update(t, T, io.s, io.r, io.cmd);
}

/// The plant half of sample n: x from t to t + T with io.cmd.tau_m held (zero-order hold).
inline void hold_sample(Plant& plant, double t, double T, const LoopSignals& io, Eigen::VectorXd& x) {
  plant.advance(t, T, io.cmd.tau_m, x);
}

/// The continuous loop's output at (t, y = [x; z]): ideal sensors of x into io.s, then τ_m into
/// io.cmd and ż into dz [nz] from the form with io.r. y [4k + nz].
void continuous_output(ContinuousForm& form, double t, const VecRef& y, LoopSignals& io, VecMut dz);

/// The continuous loop's right-hand side dy = [f(t, x, τ_m); ż] [4k + nz] at (t, y) with io.r:
/// continuous_output, then the plant's derivative with that τ_m.
void loop_field(ContinuousForm& form, Plant& plant, double t, const VecRef& y, LoopSignals& io,
                VecMut dy);

}  // namespace psmc
