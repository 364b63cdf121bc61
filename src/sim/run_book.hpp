#pragma once
// The bookkeeping of one closed-loop run, shared by the scalar loop (Simulator::run) and the runs
// in SIMD lanes (src/sim/lanes.cpp): the built-in log and trace, the recorders, the run's health
// (first fault, first divergence, non-finite samples) and the result (docs/simulator.md, "Run status").
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/sim/recorder.hpp"
#include "psmc/sim/simulation.hpp"

namespace psmc::detail {

class RunBook {
 public:
  /// For a run of `plant` with `opt` over `layout` by the controller `name`; hands every sample to
  /// the log and trace (opt.keep_log, opt.keep_trace), opt.recorders and `extra`, in that order.
  RunBook(const Model& plant, const SimOptions& opt, const std::vector<Recorder*>& extra, const RunLayout& layout,
          std::string name);
  /// Sample n at t with the plant state x [4k], the reference and command of the sample and the
  /// controller's latched faults: health first, then every recorder.
  void record(long n, double t, const Eigen::VectorXd& x, const Reference& r, const Command& c, std::uint32_t faults);
  /// The plant has diverged at a recorded sample (or a sample had a non-finite q_d, q, q̇ or τ_m).
  bool unhealthy() const { return res_.run_health.divergence_sample.has_value() || first_non_finite_ >= 0; }
  SimResult& result() { return res_; }
  /// The result: x_final, faults, the loop's wall time, integrator steps, the status.
  SimResult finish(const Eigen::VectorXd& x_final, std::uint32_t faults, double wall_time_s, long integrator_steps);

 private:
  const Model& model_;
  const SimOptions& opt_;
  SimResult res_;
  LogRecorder log_;
  TraceRecorder trace_;
  std::vector<Recorder*> recorders_;
  int diverged_at_ = -1;       // entry of x that diverged first (−1: none)
  double diverged_value_ = 0.0;
  long first_non_finite_ = -1;  // first sample with a non-finite q_d, q, q̇ or τ_m (−1: none)
  Eigen::VectorXd tau_m_applied_;  // [k]
};

}  // namespace psmc::detail
