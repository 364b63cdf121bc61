#pragma once
// The stability of a scenario's loop (docs/stability.md): analyze_scenario, and the guard run
// before a simulation ("The guard before a run"). The linearisation itself is
// analysis/stability.hpp's; this layer knows the scenario (its model, controller, reference,
// plant and initial state) and names its file and keys in errors.
//
// A scenario's loop is linearised at a set of equilibria: the plant at rest at a pose q
// (x = equilibrium_state(q), θ holding the link against gravity) with the reference held constant
// at q_d = q, q̇_d = 0, for q = the initial pose q0 and q = q_d(t_i) at m + 1 times
// t_i = i · duration / m spread over the run. Identical operating points are linearised once. A discrete controller is judged by the sampled loop (ρ(A_d) < 1),
// a continuous-form one by the continuous loop (max Re s < 0). Interactions (contacts, forces)
// and the sensor models other than the delay are not part of the linearisation, with one
// exception: a scenario with a clamp (a discrete controller) is also linearised with every link
// joint held at the initial pose by the default JointClamp (analyze_clamped_loop) — stricter
// than the scenario's point clamp, which holds only some directions.
#include <string>
#include <vector>

#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/scenario.hpp"

namespace psmc {

/// analyze_stability of a scenario (its model, controller, reference, plant and x0).
StabilityReport analyze_scenario(const Scenario& sc, const StabilityOptions& opt = {});

struct LoopGuardOptions {
  int reference_times = 8;       ///< m: the reference is held at t_i = i · duration / m, i = 0..m
  StabilityOptions stability;    ///< finite-difference step and equilibration of each linearisation
  JointClamp clamp;              ///< the joints' clamp of the clamped point (scenarios with a clamp)
};

/// analyze_clamped_loop of a scenario at its initial pose (at rest there, the reference held), with
/// its controller's torque loop replaced by `torque_loop`. Discrete controllers only (InputError).
SampledLoopReport analyze_scenario_clamped(const Scenario& sc, const JointClamp& clamp,
                                           ControllerParams::TorqueLoop torque_loop,
                                           const StabilityOptions& opt = {});

/// One operating point of the guard.
struct LoopGuardPoint {
  std::string where;             ///< "rest at the initial pose" or "rest at the reference at t = 1.5 s"
  double t = 0.0;                ///< time of the reference held [s]
  Eigen::VectorXd q;             ///< [k] link pose of the operating point [rad]
  bool sampled = true;           ///< sampled loop (false: continuous-form controller, continuous loop)
  double spectral_radius = 0.0;  ///< ρ(A_d) (sampled) or max Re s [1/s] (continuous)
  Mode worst;                    ///< the mode with the largest |z| (largest Re s)
  int joint = 0;                 ///< joint (1-based) of the worst mode's dominant state; 0 if none
  bool stable = true;
  std::string skipped;           ///< non-empty: not linearised here, and why (the controller faulted)
  bool clamped = false;          ///< the links held by LoopGuardOptions::clamp (analyze_clamped_loop)
};

struct LoopGuardReport {
  std::string scenario;          ///< the scenario's file, or its name when built in code
  double T = 0.0;                ///< sample period [s]
  std::vector<LoopGuardPoint> points;
  int worst = -1;                ///< index of the least stable point linearised (−1: none)
  bool stable = true;            ///< every linearised point stable
  double wall_time_s = 0.0;      ///< wall-clock time the guard took [s]
  double cpu_time_s = 0.0;       ///< processor time it took [s] (std::clock; the same on an idle machine)
  /// The refusal: the point, the joint, the mode (frequency, |z|), the fixes. Empty if stable.
  std::string message() const;
};

/// Linearises the scenario's loop at its operating points (see above). Throws InputError /
/// DesignError like make_controller; a point where the controller faults is skipped (`skipped`).
LoopGuardReport check_loop_guard(const Scenario& sc, const LoopGuardOptions& opt = {});

/// check_loop_guard; throws UnstableLoopError(report.message()) if the loop is unstable.
LoopGuardReport require_stable_loop(const Scenario& sc, const LoopGuardOptions& opt = {});

}  // namespace psmc
