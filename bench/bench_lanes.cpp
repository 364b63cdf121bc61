// Runs in SIMD lanes against the scalar loop (docs/simulator.md, "Batches in SIMD lanes"): eight
// 3 s step runs of compact4 under PSMC, each on a perturbed plant (link masses, inertias and K_t
// scaled by 0.8–1.2, a Monte Carlo study's draws), once through run_in_lanes and once run by run
// through Simulator::run, in the same benchmark iteration. BM_Lanes_Ratio/<isa> reports
//   scalar_ms_per_run, lanes_ms_per_run   the loop's wall time per run (set-up included for both)
//   ratio                                 scalar / lanes: runs per second per core, lanes over scalar
//   loop_*                                the same for the closed loop alone (SimResult::wall_time_s)
// Aim (issue: batches in lanes): ratio ≥ 3 on this machine's best instruction set.
#include <benchmark/benchmark.h>

#include <chrono>
#include <random>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/lanes.hpp"
#include "psmc/sim/simulation.hpp"

namespace {

constexpr double kSimSeconds = 3.0;

struct EightRuns {
  psmc::Model model = psmc::io::load_default_robot();
  psmc::ControllerParams params = psmc::paper_params(model);
  std::vector<psmc::Model> plants;
  psmc::ReferenceTrajectory ref;
  std::vector<psmc::LaneRun> runs;
  EightRuns() {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> f(0.8, 1.2);
    for (int l = 0; l < psmc::kLaneWidth; ++l) {
      psmc::Model m = model;
      for (psmc::Link& L : m.links) L.mass *= f(rng), L.inertia *= f(rng);
      for (int i = 0; i < m.k; ++i) m.K_t[i] *= f(rng);
      plants.push_back(m);
    }
    ref = psmc::ReferenceTrajectory(
        std::vector<psmc::JointReference>(4, psmc::JointReference{{psmc::ReferenceTerm::step(0.1, 0.5)}, -1}));
    const int m = psmc::auto_substeps(model, params.T);
    for (const psmc::Model& p : plants) {
      psmc::LaneRun r;
      r.model = &model, r.params = &params, r.plant = &p, r.reference = &ref;
      r.x0 = psmc::equilibrium_state(p, Eigen::VectorXd::Zero(4));
      r.sim.duration = kSimSeconds;
      r.sim.plant.integrator.substeps = m;
      r.sim.keep_log = r.sim.keep_trace = false;
      runs.push_back(r);
    }
  }
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_Lanes_Ratio(benchmark::State& state, const std::string& isa) {
  static const EightRuns e;
  double t_scalar = 0.0, t_lanes = 0.0, loop_scalar = 0.0, loop_lanes = 0.0;
  long not_ok = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    for (const psmc::LaneRun& r : e.runs) {
      auto c = psmc::make_controller(*r.model, *r.params);
      psmc::Simulator sim(*r.plant, r.sim);
      loop_scalar += sim.run(*c, *r.reference, r.x0).wall_time_s;
    }
    t_scalar += seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    const auto out = psmc::run_in_lanes(e.runs, isa.c_str());
    t_lanes += seconds_since(t0);
    for (const auto& o : out) {
      not_ok += !o;
      if (o) loop_lanes += o->wall_time_s;
    }
  }
  const double per = 1e3 / (static_cast<double>(e.runs.size()) * static_cast<double>(state.iterations()));
  state.counters["scalar_ms_per_run"] = t_scalar * per;
  state.counters["lanes_ms_per_run"] = t_lanes * per;
  state.counters["ratio"] = t_scalar / t_lanes;
  state.counters["loop_scalar_ms_per_run"] = loop_scalar * per;
  state.counters["loop_lanes_ms_per_run"] = loop_lanes * per;
  state.counters["loop_ratio"] = loop_scalar / loop_lanes;
  state.counters["lanes_left"] = static_cast<double>(not_ok);
}

// one benchmark per instruction set this CPU runs
const int registered = [] {
  for (const std::string& isa : psmc::lane_isas())
    benchmark::RegisterBenchmark(("BM_Lanes_Ratio/" + isa).c_str(), BM_Lanes_Ratio, isa)->Unit(benchmark::kMillisecond);
  return 0;
}();

}  // namespace
