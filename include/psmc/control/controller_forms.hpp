#pragma once
// What the simulator and the stability analysis need from a controller beyond the real-time
// interface of controller.hpp: the continuous-time form (the controller's states integrated
// with the plant, eq. 18 and 26 as ODEs) and read/write access to the internal state of the
// discrete form (for linearising one sample, docs/stability.md). A robot loop uses neither.
#include <Eigen/Core>

#include "psmc/fwd.hpp"
#include "psmc/control/controller.hpp"

namespace psmc {

/// The continuous-time form of a controller (ControllerParams::Form::continuous): the simulator
/// integrates its state z together with the plant and evaluates it at every integrator stage.
class ContinuousForm {
 public:
  /// Size of z (0 for a law without states, e.g. Tomei's).
  virtual int state_size() const noexcept = 0;
  /// z after reset(s) (the simulator calls it after reset): the law's start values (the cascade's
  /// bumpless τ̃_I, docs/controllers.md "Start"), zeros otherwise. z [state_size()].
  virtual void initial_state(VecMut z) const noexcept { z.setZero(); }
  /// τ_m (and the logged internals) into out, ż into dz at (t, s, r, z); z, dz [state_size()].
  /// noexcept, no allocation; faults latch as in update().
  virtual void evaluate(double t, const Sensors& s, const Reference& r, const VecRef& z,
                        VecMut dz, Command& out) noexcept = 0;

 protected:
  ~ContinuousForm() = default;
};

/// The internal state of a discrete-form controller between two samples (integrators, proxy),
/// for linearisation tools and checkpoints. The warm start of q̄ is not part of it (q̄ is unique).
class DiscreteState {
 public:
  /// Size of the state (4k for the cascade controllers: [a_{n−1}; ȧ_{n−1}; τ̃_I; ∫e]).
  virtual int discrete_state_size() const noexcept = 0;
  /// Reads the state into c [discrete_state_size()] (another size: nothing is written).
  virtual void get_discrete_state(VecMut c) const noexcept = 0;
  /// Writes the state from c [discrete_state_size()] (another size: nothing changes).
  virtual void set_discrete_state(const VecRef& c) noexcept = 0;

 protected:
  ~DiscreteState() = default;
};

/// The continuous form of c, or nullptr when c was configured in discrete form.
ContinuousForm* continuous_form(Controller& c) noexcept;
/// The discrete-form state of c, or nullptr when c has none (Tomei's controller).
DiscreteState* discrete_state(Controller& c) noexcept;
const DiscreteState* discrete_state(const Controller& c) noexcept;
/// Size of c's continuous-form state z: 0 in discrete form or for a law without states.
int continuous_state_size(Controller& c) noexcept;

}  // namespace psmc
