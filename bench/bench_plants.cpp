// Our plant against the MuJoCo plant (docs/mujoco.md): wall time per simulated second of compact4 on
// each, with the same controller (discrete PSMC, λ = 0.1) on the step experiment of docs/method.md §8,
// RK4 at the same step (T = 1 ms, 2 sub-steps) in both, so at equal accuracy (the two agree to
// round-off, tests/test_mujoco_plant.cpp). BM_Plants_Ratio times both in one run and reports:
//   own_ms_per_s, mujoco_ms_per_s, ratio              closed loop (controller + plant)
//   plant_own_ms_per_s, plant_mujoco_ms_per_s,         the plants alone, replaying the τ_m of
//   plant_ratio                                        the closed loop sample by sample
// Aim: our plant ≥ 5x faster than MuJoCo's RK4.
#include <benchmark/benchmark.h>

#include <chrono>

#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "psmc/sim/mujoco/mujoco_plant.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/sim/simulation.hpp"

namespace {

constexpr double kSimSeconds = 3.0;

// The step experiment (every joint 0 → 0.5 rad at 0.1 s) on the given plant.
psmc::Scenario step_on(psmc::PlantKind plant) {
  static const psmc::Model model = psmc::io::load_default_robot();
  psmc::Scenario sc = psmc::default_scenario(model, "bench_plants", kSimSeconds);
  sc.reference = psmc::ReferenceTrajectory(
      std::vector<psmc::JointReference>(4, psmc::JointReference{{psmc::ReferenceTerm::step(0.1, 0.5)}, -1}));
  sc.sim.plant.kind = plant;
  return sc;
}

// One closed-loop run's loop time [s] (SimResult::wall_time_s: the loop alone).
struct ClosedLoop {
  psmc::Scenario sc;
  std::unique_ptr<psmc::Controller> controller;
  psmc::Simulator sim;
  explicit ClosedLoop(psmc::PlantKind plant)
      : sc(step_on(plant)), controller(psmc::make_controller(sc.model, sc.controller)), sim(sc.model, sc.sim) {}
  psmc::SimResult run() { return sim.run(*controller, sc.reference, sc.x0); }
};

// Seconds to advance a plant through the recorded τ_m of a run, sample by sample.
template <class P>
double replay(P& plant, const psmc::SimResult& r, const Eigen::VectorXd& x0, double T) {
  Eigen::VectorXd x = x0;
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(4);
  const long n_samples = r.trace.samples() - 1;
  const auto start = std::chrono::steady_clock::now();
  for (long n = 0; n < n_samples; ++n) {
    tau = r.trace.tau_m.row(n).transpose();
    plant.advance(static_cast<double>(n) * T, T, tau, x);
  }
  benchmark::DoNotOptimize(x.data());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void closed_loop(benchmark::State& state, psmc::PlantKind plant) {
  ClosedLoop cl(plant);
  double loop = 0.0;
  for (auto _ : state) {
    const psmc::SimResult r = cl.run();
    loop += r.wall_time_s;
    benchmark::DoNotOptimize(r.x_final.data());
  }
  state.counters["ms_per_sim_s"] = loop * 1e3 / (kSimSeconds * static_cast<double>(state.iterations()));
}

void BM_Plants_ClosedLoop_Own(benchmark::State& s) { closed_loop(s, psmc::PlantKind::own); }
void BM_Plants_ClosedLoop_MuJoCo(benchmark::State& s) { closed_loop(s, psmc::PlantKind::mujoco); }
BENCHMARK(BM_Plants_ClosedLoop_Own)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Plants_ClosedLoop_MuJoCo)->Unit(benchmark::kMillisecond);

// Both plants in every iteration: the closed loops, then the plants alone on the same inputs.
void BM_Plants_Ratio(benchmark::State& state) {
  ClosedLoop own(psmc::PlantKind::own), mj(psmc::PlantKind::mujoco);
  const double T = own.sc.controller.T;
  psmc::FlexibleJointPlant plant_own(own.sc.model, own.sc.sim.plant.integrator);
  psmc::MujocoPlant plant_mj(mj.sc.model, mj.sc.sim.plant.integrator, mj.sc.sim.plant.mujoco);
  double t_own = 0, t_mj = 0, p_own = 0, p_mj = 0;
  for (auto _ : state) {
    const psmc::SimResult a = own.run();
    const psmc::SimResult b = mj.run();
    t_own += a.wall_time_s;
    t_mj += b.wall_time_s;
    p_own += replay(plant_own, a, own.sc.x0, T);
    p_mj += replay(plant_mj, a, own.sc.x0, T);
  }
  const double per = 1e3 / (kSimSeconds * static_cast<double>(state.iterations()));
  state.counters["own_ms_per_s"] = t_own * per;
  state.counters["mujoco_ms_per_s"] = t_mj * per;
  state.counters["ratio"] = t_mj / t_own;
  state.counters["plant_own_ms_per_s"] = p_own * per;
  state.counters["plant_mujoco_ms_per_s"] = p_mj * per;
  state.counters["plant_ratio"] = p_mj / p_own;
}
BENCHMARK(BM_Plants_Ratio)->Unit(benchmark::kMillisecond);

}  // namespace
