#pragma once
// Closed-loop runs in SIMD lanes (docs/simulator.md, "Batches in SIMD lanes"): up to kLaneWidth runs
// of one robot structure and one controller kind advanced together, one run per lane of the
// CPU's vector registers (struct of arrays). The kernels are built for AVX-512, AVX2 and SSE2 and
// chosen at run time (lane_isa), so one build runs on any x86-64. Each lane is the scalar loop
// (Simulator::run with the discrete cascade controller of make_controller) to round-off:
// lane-wise Newton–Raphson for q̄ (a converged lane waits for the others), saturation and actuator
// limits as masks, per-lane faults. A lane that leaves the healthy path (any controller fault,
// Newton–Raphson not converging, a divergence, a non-finite value, the chatter detector firing)
// is reported as such and its run is to be made again on the scalar path, whose safe state and
// fault handling are the reference; the other lanes go on.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/reference.hpp"
#include "psmc/sim/simulation.hpp"

namespace psmc {

/// Runs per batch: 8 doubles, one AVX-512 register (two AVX2, four SSE2 registers).
inline constexpr int kLaneWidth = 8;

/// One run of a batch: what Simulator(plant, sim).run(*make_controller(*model, *params), *reference,
/// x0, recorders) takes. The pointers must outlive run_in_lanes.
struct LaneRun {
  const Model* model = nullptr;              ///< the controller's model
  const ControllerParams* params = nullptr;  ///< its parameters (validated by run_in_lanes)
  const Model* plant = nullptr;              ///< the plant's model
  const ReferenceTrajectory* reference = nullptr;
  Eigen::VectorXd x0;                        ///< [4k] initial plant state
  SimOptions sim;                            ///< plant.integrator.substeps must be given (> 0)
  std::vector<Recorder*> recorders;          ///< further recorders of this run (e.g. a MetricsRecorder)
};

/// Why `run` cannot go in lanes, or "" when it can: the lanes run the discrete PSMC and PD
/// cascades (either torque loop) with ideal sensors on our plant with RK4 and explicit sub-steps,
/// no external torque, k ≤ 16 joints, and the plant's structure (joint frames, axes, gravity) the
/// controller model's.
std::string lane_unsupported(const LaneRun& run);

/// Whether two supported runs can share a batch: the same structure, controller kind, torque
/// loop, period, Newton–Raphson options and length. Their sub-steps may differ: a batch takes as
/// many RK4 steps as its lane with the most, a lane with fewer keeps its state through the extra ones.
bool lane_compatible(const LaneRun& a, const LaneRun& b);

/// The instruction set of the kernels: "avx512", "avx2" or "sse2", the best the CPU has, or the
/// environment's PSMC_LANES when it names one the CPU has.
const char* lane_isa();
/// False when the environment's PSMC_LANES is "off": the runs that would go in lanes take the
/// scalar loop (run_scenarios; a study's rows then differ from the lanes' at round-off).
bool lanes_enabled();
/// The instruction sets this CPU can run the kernels with, best first (sse2 always).
std::vector<std::string> lane_isas();

/// Runs 1 to kLaneWidth supported, compatible runs together. Entry i is run i's result, the
/// scalar loop's to round-off, or empty when run i left the healthy path (make it again with
/// Simulator::run: its recorders have seen part of the run). `isa`: one of lane_isas() instead of
/// lane_isa() (for tests and benchmarks). Throws InputError as make_controller and Simulator::run
/// do for invalid input, and for an unknown `isa`.
std::vector<std::optional<SimResult>> run_in_lanes(const std::vector<LaneRun>& runs, const char* isa = nullptr);

}  // namespace psmc
