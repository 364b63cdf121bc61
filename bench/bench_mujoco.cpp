// MuJoCo 2.2.2 on the compact4 SEA model (mjcf_from_model) against our flexible-joint
// derivative of eq. (3)–(5), at the same random-ish state.
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <Eigen/Core>

#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"

namespace {

// x = [q; θ; q̇; θ̇] (4k) away from the symmetric hanging pose, and τ_m [k].
Eigen::VectorXd bench_state(int k) {
  Eigen::VectorXd x(4 * k);
  x << Eigen::VectorXd::LinSpaced(k, -0.7, 0.9), Eigen::VectorXd::LinSpaced(k, -0.6, 1.0),
      Eigen::VectorXd::LinSpaced(k, 1.0, -0.5), Eigen::VectorXd::LinSpaced(k, 0.8, -1.2);
  return x;
}

// mj_forward: positions, velocities, passive (tendon) forces, actuation, qacc.
void BM_MuJoCo_Forward(benchmark::State& state) {
  const psmc::Model model = psmc::io::load_default_robot();
  psmc::sim::MjModelHandle h(model);
  h.set_state(bench_state(model.k));
  h.set_ctrl(Eigen::VectorXd::Constant(model.k, 2.0));
  for (auto _ : state) {
    mj_forward(h.model, h.data);
    benchmark::DoNotOptimize(h.data->qacc);
  }
}
BENCHMARK(BM_MuJoCo_Forward);

// One mj_step with the RK4 integrator (four forward evaluations); the state is reset
// every 1000 steps so that it stays in a comparable region.
void BM_MuJoCo_StepRK4(benchmark::State& state) {
  const psmc::Model model = psmc::io::load_default_robot();
  psmc::sim::MjcfOptions o;
  o.integrator = "RK4";
  o.timestep = 1e-4;
  psmc::sim::MjModelHandle h(model, o);
  const Eigen::VectorXd x0 = bench_state(model.k);
  h.set_state(x0);
  h.set_ctrl(Eigen::VectorXd::Constant(model.k, 2.0));
  int n = 0;
  for (auto _ : state) {
    mj_step(h.model, h.data);
    benchmark::DoNotOptimize(h.data->qpos);
    if (++n == 1000) {
      n = 0;
      h.set_state(x0);
    }
  }
}
BENCHMARK(BM_MuJoCo_StepRK4);

// Our dx = [q̇; θ̇; q̈; θ̈] (CRBA + Cholesky + RNEA), the counterpart of one mj_forward.
void BM_Ours_FlexDerivative(benchmark::State& state) {
  const psmc::Model model = psmc::io::load_default_robot();
  psmc::Data data(model);
  const Eigen::VectorXd x = bench_state(model.k);
  const Eigen::VectorXd tau_m = Eigen::VectorXd::Constant(model.k, 2.0);
  const Eigen::VectorXd tau_ext = Eigen::VectorXd::Zero(model.k);
  Eigen::VectorXd dx(4 * model.k);
  for (auto _ : state) {
    psmc::flexible_joint_derivative(model, data, x, tau_m, tau_ext, dx);
    benchmark::DoNotOptimize(dx.data());
  }
}
BENCHMARK(BM_Ours_FlexDerivative);

}  // namespace
