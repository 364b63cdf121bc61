// Simulator benchmarks (docs/simulator.md): one 10 s closed-loop run of compact4 at T = 1 ms with the
// default integrator (RK4, default sub-steps), aim ≤ 20 ms; the pieces that make it up
// (one plant sample, one controller update); and the dopri5 reference for comparison.
#include <benchmark/benchmark.h>

#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "psmc/sim/simulation.hpp"

namespace {

const psmc::Model& robot() {
  static const psmc::Model model = psmc::io::load_default_robot();
  return model;
}

// The step experiment of docs/method.md §8 with the given controller kind, 10 s.
psmc::Scenario step_scenario(psmc::ControllerParams::Kind kind, psmc::Integrator method) {
  psmc::Scenario sc = psmc::default_scenario(robot(), "bench", 10.0);
  sc.controller.kind = kind;
  sc.reference = psmc::ReferenceTrajectory(std::vector<psmc::JointReference>(
      4, psmc::JointReference{{psmc::ReferenceTerm::step(0.1, 0.5)}, -1}));
  sc.sim.plant.integrator.method = method;
  return sc;
}

void run_closed_loop(benchmark::State& state, psmc::ControllerParams::Kind kind, psmc::Integrator method) {
  const psmc::Scenario sc = step_scenario(kind, method);
  auto controller = psmc::make_controller(sc.model, sc.controller);
  psmc::SimOptions opt = sc.sim;
  psmc::Simulator sim(sc.model, opt);
  double loop = 0.0;
  for (auto _ : state) {
    const psmc::SimResult r = sim.run(*controller, sc.reference, sc.x0);
    loop += r.wall_time_s;
    benchmark::DoNotOptimize(r.x_final.data());
  }
  // the loop alone (without allocating the result), per run
  state.counters["loop_ms"] = benchmark::Counter(loop * 1e3 / static_cast<double>(state.iterations()));
}

void BM_ClosedLoop10s_PSMC_RK4(benchmark::State& s) {
  run_closed_loop(s, psmc::ControllerParams::Kind::psmc, psmc::Integrator::rk4);
}
void BM_ClosedLoop10s_PD_RK4(benchmark::State& s) {
  run_closed_loop(s, psmc::ControllerParams::Kind::pd, psmc::Integrator::rk4);
}
void BM_ClosedLoop10s_PSMC_Dopri5(benchmark::State& s) {
  run_closed_loop(s, psmc::ControllerParams::Kind::psmc, psmc::Integrator::dopri5);
}
BENCHMARK(BM_ClosedLoop10s_PSMC_RK4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoop10s_PD_RK4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoop10s_PSMC_Dopri5)->Unit(benchmark::kMillisecond);

// One plant sample (T = 1 ms, τ_m held) with the default RK4 sub-steps.
void BM_PlantSample_RK4(benchmark::State& state) {
  psmc::FlexibleJointPlant plant(robot());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(16);
  x.head(4) << 0.3, -0.2, 0.4, 0.5;
  x.segment(4, 4) = x.head(4).array() + 0.01;
  const Eigen::VectorXd x0 = x;
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(4, 0.5);
  long n = 0;
  for (auto _ : state) {
    if (++n % 1000 == 0) x = x0;
    plant.advance(0.0, 1e-3, tau, x);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(BM_PlantSample_RK4);

// One controller update (the discrete PSMC cascade) at a generic state.
void BM_ControllerUpdate_PSMC(benchmark::State& state) {
  auto c = psmc::make_controller(robot(), psmc::default_params(robot()));
  psmc::Sensors s(4);
  s.q << 0.3, -0.2, 0.4, 0.5;
  s.theta = s.q.array() + 0.01;
  s.dq.setConstant(0.1);
  s.dtheta.setConstant(0.12);
  psmc::Reference r(4);
  r.q_d.setConstant(0.5);
  psmc::Command cmd(4);
  c->reset(s);
  double t = 0.0;
  for (auto _ : state) {
    c->update(t, c->period(), s, r, cmd);
    t += 1e-3;
    benchmark::DoNotOptimize(cmd.tau_m.data());
  }
}
BENCHMARK(BM_ControllerUpdate_PSMC);

}  // namespace
