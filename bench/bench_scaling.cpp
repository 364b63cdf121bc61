// Forward dynamics against the number of joints, k = 2..64, on random chains
// (tests/random_chain.hpp: random joint frames, axes, masses, inertias; one chain per k) and on
// regular ones (the same bodies, coordinate axes, R0 = I: the fast paths of both algorithms).
//
//   BM_Scaling_FD_Crba/k:K/regular:R   today's algorithm, the reference: RNEA (c + g) + CRBA (M) + Cholesky
//   BM_Scaling_FD_Aba/…     the articulated-body algorithm, O(k)
//   BM_Scaling_FD/…         forward_dynamics as shipped: CRBA path below aba_min_joints, ABA from it
//   BM_Scaling_Crba/k, BM_Scaling_Cholesky/k   the parts of the reference: M alone, its factor + solve
//
// The crossover and the figures are in docs/dynamics.md §4. Run with
//   build/bench/psmc_bench --benchmark_filter='Scaling' --benchmark_repetitions=5 \
//     --benchmark_report_aggregates_only=true
// and compare medians of the same run.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdint>
#include <random>

#include "../tests/random_chain.hpp"
#include "psmc/dynamics/cholesky.hpp"
#include "psmc/dynamics/rigid_body.hpp"

namespace {

/// The random chain of k joints; regular: the same masses and inertias on an arm like the URDF
/// ones (R0 = I, joint axes z, y, y, z, y, y, …, each joint 0.1 m along z from the last).
psmc::Model chain(int k, bool regular) {
  psmc::Model m = psmc::test::random_chain_unchecked(k, 9000 + static_cast<std::uint64_t>(k));
  if (regular) {
    for (int i = 0; i < k; ++i) {
      m.links[i].R0.setIdentity();
      m.links[i].axis = Eigen::Vector3d::Unit(i % 3 == 0 ? 2 : 1);
      m.links[i].p0 = i == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(0.0, 0.0, 0.1);
    }
  }
  return m;
}

/// One chain per k, with a fixed generic state (all angles and velocities non-zero).
struct Case {
  psmc::Model model;
  psmc::Data data;
  Eigen::VectorXd q, dq, tau;
  explicit Case(int k, bool regular = false)
      : model(chain(k, regular)),
        data(model),
        q(k),
        dq(k),
        tau(k) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < k; ++i) {
      q[i] = 3.0 * u(rng);
      dq[i] = 2.0 * u(rng);
      tau[i] = 10.0 * u(rng);
    }
  }
  /// Perturbs one coordinate per iteration by ±1e-9, so consecutive inputs differ.
  void wiggle(long n) { q[n % q.size()] += (n & 1) ? 1e-9 : -1e-9; }
};

template <const Eigen::VectorXd& (*FD)(const psmc::Model&, psmc::Data&, const psmc::VecRef&, const psmc::VecRef&,
                                       const psmc::VecRef&)>
void BM_FD(benchmark::State& st) {
  Case c(static_cast<int>(st.range(0)), st.range(1) != 0);
  long n = 0;
  for (auto _ : st) {
    c.wiggle(n++);
    benchmark::DoNotOptimize(FD(c.model, c.data, c.q, c.dq, c.tau).data());
    benchmark::ClobberMemory();
  }
}

void BM_Scaling_FD_Crba(benchmark::State& st) { BM_FD<psmc::forward_dynamics_crba>(st); }
void BM_Scaling_FD_Aba(benchmark::State& st) { BM_FD<psmc::aba>(st); }
void BM_Scaling_FD(benchmark::State& st) { BM_FD<psmc::forward_dynamics>(st); }

void BM_Scaling_Crba(benchmark::State& st) {
  Case c(static_cast<int>(st.range(0)));
  long n = 0;
  for (auto _ : st) {
    c.wiggle(n++);
    benchmark::DoNotOptimize(psmc::crba(c.model, c.data, c.q).data());
    benchmark::ClobberMemory();
  }
}

void BM_Scaling_Cholesky(benchmark::State& st) {
  Case c(static_cast<int>(st.range(0)));
  const Eigen::MatrixXd M = psmc::crba(c.model, c.data, c.q);
  psmc::SmallCholesky llt(c.model.k);
  Eigen::VectorXd x = c.tau;
  for (auto _ : st) {
    llt.compute(M);
    x = c.tau;
    llt.solve_in_place(x);
    benchmark::DoNotOptimize(x.data());
    benchmark::ClobberMemory();
  }
}

constexpr int kJointCounts[] = {2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 16, 20, 24, 32, 48, 64};

void joint_counts(benchmark::internal::Benchmark* b) {
  for (int k : kJointCounts) b->Arg(k);
}

/// (k, chain): 0 the random chain, 1 the regular one
void joint_counts_both_chains(benchmark::internal::Benchmark* b) {
  b->ArgNames({"k", "regular"});
  for (int regular : {0, 1})
    for (int k : kJointCounts) b->Args({k, regular});
}

BENCHMARK(BM_Scaling_FD_Crba)->Apply(joint_counts_both_chains);
BENCHMARK(BM_Scaling_FD_Aba)->Apply(joint_counts_both_chains);
BENCHMARK(BM_Scaling_FD)->Apply(joint_counts_both_chains);
BENCHMARK(BM_Scaling_Crba)->Apply(joint_counts);
BENCHMARK(BM_Scaling_Cholesky)->Apply(joint_counts);

}  // namespace
