// One closed-loop sample, shared by the simulator and the stability analysis (docs/method.md §6).
#include "psmc/sim/closed_loop.hpp"

#include "psmc/sim/sensors.hpp"

namespace psmc {

void continuous_output(ContinuousForm& form, double t, const VecRef& y, LoopSignals& io, VecMut dz) {
  const int k = static_cast<int>(io.s.q.size());
  // ideal sensors of x, then the controller at (t, s, r, z)
  SensorModel::ideal(y.head(4 * k), io.s);
  form.evaluate(t, io.s, io.r, y.tail(y.size() - 4 * k), dz, io.cmd);
}

void loop_field(ContinuousForm& form, Plant& plant, double t, const VecRef& y, LoopSignals& io,
                VecMut dy) {
  const int k = plant.k();
  continuous_output(form, t, y, io, dy.tail(y.size() - 4 * k));
  plant.derivative(t, y.head(4 * k), io.cmd.tau_m, dy.head(4 * k));
}

}  // namespace psmc
