// Dynamics benchmarks on compact4: our algorithms against KDL 1.5.1 in the same binary.
//
// Pairs (ours ↔ KDL):
//   RNEA              ↔ ChainIdSolver_RNE::CartToJnt
//   CRBA              ↔ ChainDynParam::JntToMass
//   Gravity           ↔ ChainDynParam::JntToGravity
//   GravityJacobian   ↔ JntToGravity + k forward differences (k + 1 calls)
//   ForwardDynamics   ↔ JntToMass + JntToCoriolis + JntToGravity + Cholesky solve
//   Qbar (warm start) ↔ the same Newton–Raphson on KDL gravity + forward-difference Jacobian
// Every iteration perturbs the input a little so that nothing can be hoisted or folded, and
// every output goes through benchmark::DoNotOptimize.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <type_traits>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include "../tests/kdl_chain.hpp"
#include "psmc/dynamics/cholesky.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"

namespace {

using psmc::test::kdl_chain_from_model;
using psmc::test::to_jnt;
using psmc::test::to_kdl;

/// compact4, loaded once.
const psmc::Model& robot() {
  static const psmc::Model model = psmc::io::load_default_robot();
  return model;
}

/// A fixed, generic state of compact4 (no zero angles, all velocities non-zero).
struct State {
  Eigen::VectorXd q, dq, ddq, tau;
  explicit State(int k) : q(k), dq(k), ddq(k), tau(k) {
    q << 0.4, -0.7, 1.1, 0.9;
    dq << 0.8, -0.5, 1.2, -0.9;
    ddq << 1.5, -2.0, 0.7, 3.0;
    tau << 2.0, -1.0, 0.5, 1.5;
  }
};

/// Perturbs one coordinate per iteration by ±1e-9 (alternating), so consecutive inputs differ.
inline void wiggle(Eigen::VectorXd& v, long n) {
  const Eigen::Index i = static_cast<Eigen::Index>(n % v.size());
  v[i] += (n & 1) ? 1e-9 : -1e-9;
}

/// The same perturbation on a KDL joint array.
inline void wiggle(KDL::JntArray& v, long n) { wiggle(v.data, n); }

/// KDL peers, built once from the model.
struct Kdl {
  KDL::Chain chain;
  KDL::ChainDynParam dyn;
  KDL::ChainIdSolver_RNE rne;
  KDL::Wrenches f_ext;
  explicit Kdl(const psmc::Model& m)
      : chain(kdl_chain_from_model(m)),
        dyn(chain, to_kdl(m.gravity)),
        rne(chain, to_kdl(m.gravity)),
        f_ext(chain.getNrOfSegments(), KDL::Wrench::Zero()) {}
};

// ---------------------------------------------------------------------------------------------
// RNEA

void BM_Ours_RNEA(benchmark::State& st) {
  const psmc::Model& m = robot();
  psmc::Data d(m);
  State s(m.k);
  long n = 0;
  for (auto _ : st) {
    wiggle(s.q, n++);
    benchmark::DoNotOptimize(psmc::rnea(m, d, s.q, s.dq, s.ddq, true).data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Ours_RNEA);

void BM_KDL_RNE(benchmark::State& st) {
  const psmc::Model& m = robot();
  Kdl kdl(m);
  State s(m.k);
  KDL::JntArray q = to_jnt(s.q), dq = to_jnt(s.dq), ddq = to_jnt(s.ddq), tau(static_cast<unsigned>(m.k));
  long n = 0;
  for (auto _ : st) {
    wiggle(q, n++);
    benchmark::DoNotOptimize(kdl.rne.CartToJnt(q, dq, ddq, kdl.f_ext, tau));
    benchmark::DoNotOptimize(tau.data.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_KDL_RNE);

// ---------------------------------------------------------------------------------------------
// Inertia matrix

void BM_Ours_CRBA(benchmark::State& st) {
  const psmc::Model& m = robot();
  psmc::Data d(m);
  State s(m.k);
  long n = 0;
  for (auto _ : st) {
    wiggle(s.q, n++);
    benchmark::DoNotOptimize(psmc::crba(m, d, s.q).data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Ours_CRBA);

void BM_KDL_JntToMass(benchmark::State& st) {
  const psmc::Model& m = robot();
  Kdl kdl(m);
  State s(m.k);
  KDL::JntArray q = to_jnt(s.q);
  KDL::JntSpaceInertiaMatrix H(static_cast<unsigned>(m.k));
  long n = 0;
  for (auto _ : st) {
    wiggle(q, n++);
    benchmark::DoNotOptimize(kdl.dyn.JntToMass(q, H));
    benchmark::DoNotOptimize(H.data.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_KDL_JntToMass);

// ---------------------------------------------------------------------------------------------
// Gravity and its Jacobian

void BM_Ours_Gravity(benchmark::State& st) {
  const psmc::Model& m = robot();
  psmc::Data d(m);
  State s(m.k);
  long n = 0;
  for (auto _ : st) {
    wiggle(s.q, n++);
    benchmark::DoNotOptimize(psmc::gravity(m, d, s.q).data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Ours_Gravity);

void BM_Ours_GravityJacobian(benchmark::State& st) {
  const psmc::Model& m = robot();
  psmc::Data d(m);
  State s(m.k);
  long n = 0;
  for (auto _ : st) {
    wiggle(s.q, n++);
    psmc::gravity_and_jacobian(m, d, s.q);
    benchmark::DoNotOptimize(d.g.data());
    benchmark::DoNotOptimize(d.dgdq.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Ours_GravityJacobian);

void BM_KDL_JntToGravity(benchmark::State& st) {
  const psmc::Model& m = robot();
  Kdl kdl(m);
  State s(m.k);
  KDL::JntArray q = to_jnt(s.q), g(static_cast<unsigned>(m.k));
  long n = 0;
  for (auto _ : st) {
    wiggle(q, n++);
    benchmark::DoNotOptimize(kdl.dyn.JntToGravity(q, g));
    benchmark::DoNotOptimize(g.data.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_KDL_JntToGravity);

/// g(q) and ∂g/∂q by forward differences of KDL's JntToGravity (k + 1 calls).
struct KdlGravityJacobian {
  KDL::JntArray q_pert, g0, g1;
  Eigen::MatrixXd J;
  explicit KdlGravityJacobian(unsigned k) : q_pert(k), g0(k), g1(k), J(k, k) {}
  /// g0 = g(q) and J = ∂g/∂q (k + 1 calls).
  void operator()(KDL::ChainDynParam& dyn, const KDL::JntArray& q, double h = 1e-7) {
    dyn.JntToGravity(q, g0);
    jacobian_at_last(dyn, q, h);
  }
  /// J at q, given g0 = g(q) from a preceding call (k calls).
  void jacobian_at_last(KDL::ChainDynParam& dyn, const KDL::JntArray& q, double h = 1e-7) {
    q_pert = q;
    for (unsigned j = 0; j < q.rows(); ++j) {
      // one column: (g(q + h e_j) − g(q)) / h
      q_pert(j) = q(j) + h;
      dyn.JntToGravity(q_pert, g1);
      J.col(j) = (g1.data - g0.data) / h;
      q_pert(j) = q(j);
    }
  }
};

void BM_KDL_GravityJacobianFD(benchmark::State& st) {
  const psmc::Model& m = robot();
  Kdl kdl(m);
  State s(m.k);
  KDL::JntArray q = to_jnt(s.q);
  KdlGravityJacobian jac(static_cast<unsigned>(m.k));
  long n = 0;
  for (auto _ : st) {
    wiggle(q, n++);
    jac(kdl.dyn, q);
    benchmark::DoNotOptimize(jac.g0.data.data());
    benchmark::DoNotOptimize(jac.J.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_KDL_GravityJacobianFD);

// ---------------------------------------------------------------------------------------------
// Cholesky factor + solve of M(q) (k×k): ours (psmc::SmallCholesky) ↔ Eigen::LLT<MatrixXd>

template <class Chol>
void cholesky_bench(benchmark::State& st, Chol& chol) {
  const psmc::Model& m = robot();
  psmc::Data d(m);
  State s(m.k);
  const Eigen::MatrixXd M = psmc::crba(m, d, s.q);
  Eigen::MatrixXd A = M;
  Eigen::VectorXd b(m.k);
  long n = 0;
  for (auto _ : st) {
    A(0, 0) = M(0, 0) * (1.0 + 1e-9 * static_cast<double>(n++ & 7));
    b = s.tau;
    chol.compute(A);
    if constexpr (std::is_same_v<Chol, psmc::SmallCholesky>) chol.solve_in_place(b);
    else chol.solveInPlace(b);
    benchmark::DoNotOptimize(b.data());
    benchmark::ClobberMemory();
  }
}
void BM_Cholesky_Small(benchmark::State& st) {
  psmc::SmallCholesky chol(robot().k);
  cholesky_bench(st, chol);
}
BENCHMARK(BM_Cholesky_Small);
void BM_Cholesky_EigenLLT(benchmark::State& st) {
  Eigen::LLT<Eigen::MatrixXd> chol(robot().k);
  cholesky_bench(st, chol);
}
BENCHMARK(BM_Cholesky_EigenLLT);

// ---------------------------------------------------------------------------------------------
// Forward dynamics

void BM_Ours_ForwardDynamics(benchmark::State& st) {
  const psmc::Model& m = robot();
  psmc::Data d(m);
  State s(m.k);
  long n = 0;
  for (auto _ : st) {
    wiggle(s.q, n++);
    benchmark::DoNotOptimize(psmc::forward_dynamics(m, d, s.q, s.dq, s.tau).data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Ours_ForwardDynamics);

void BM_KDL_ForwardDynamics(benchmark::State& st) {
  const psmc::Model& m = robot();
  Kdl kdl(m);
  State s(m.k);
  const unsigned k = static_cast<unsigned>(m.k);
  KDL::JntArray q = to_jnt(s.q), dq = to_jnt(s.dq), c(k), g(k);
  KDL::JntSpaceInertiaMatrix H(k);
  Eigen::LLT<Eigen::MatrixXd> llt(m.k);
  Eigen::VectorXd ddq(m.k);
  long n = 0;
  for (auto _ : st) {
    wiggle(q, n++);
    // q̈ = M^{-1}(τ − C q̇ − g)
    kdl.dyn.JntToMass(q, H);
    kdl.dyn.JntToCoriolis(q, dq, c);
    kdl.dyn.JntToGravity(q, g);
    llt.compute(H.data);
    ddq = s.tau - c.data - g.data;
    llt.solveInPlace(ddq);
    benchmark::DoNotOptimize(ddq.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_KDL_ForwardDynamics);

// ---------------------------------------------------------------------------------------------
// Equivalent link position q̄ (eq. 7–9), warm-started one sample away

/// Motor trajectory: θ̇ = ±1 rad/s per joint sampled at T = 1 ms, reversing every 1000 samples
/// so θ stays bounded.
struct ThetaTrajectory {
  Eigen::VectorXd theta, dtheta;
  long n = 0;
  explicit ThetaTrajectory(int k) : theta(k), dtheta(k) {
    theta << 0.3, -0.2, 0.5, 0.8;
    for (int i = 0; i < k; ++i) dtheta[i] = (i % 2 == 0) ? 1.0 : -1.0;
  }
  void advance() {
    if (++n % 1000 == 0) dtheta = -dtheta;
    theta += 1e-3 * dtheta;
  }
};

void BM_Ours_Qbar(benchmark::State& st) {
  const psmc::Model& m = robot();
  psmc::QbarData qd(m);
  ThetaTrajectory tr(m.k);
  psmc::reset_qbar(qd, tr.theta);
  psmc::solve_qbar(m, qd, tr.theta, tr.dtheta);
  long iterations = 0, calls = 0;
  for (auto _ : st) {
    tr.advance();
    psmc::solve_qbar(m, qd, tr.theta, tr.dtheta);
    iterations += qd.iterations;
    ++calls;
    benchmark::DoNotOptimize(qd.qbar.data());
    benchmark::DoNotOptimize(qd.dqbar.data());
    benchmark::ClobberMemory();
  }
  st.counters["newton_its"] = static_cast<double>(iterations) / static_cast<double>(std::max(calls, 1L));
}
BENCHMARK(BM_Ours_Qbar);

/// The same Newton–Raphson as solve_qbar (same stop rules, same r_max), with KDL's gravity and a
/// forward-difference Jacobian (k + 1 gravity calls per Jacobian).
struct KdlQbar {
  KdlGravityJacobian jac;
  KDL::JntArray qbar;
  Eigen::VectorXd residual, step, dqbar;
  Eigen::MatrixXd J_U;
  Eigen::LLT<Eigen::MatrixXd> llt;
  int iterations = 0;
  explicit KdlQbar(int k)
      : jac(static_cast<unsigned>(k)), qbar(static_cast<unsigned>(k)), residual(k), step(k), dqbar(k), J_U(k, k), llt(k) {}

  void solve(const psmc::Model& m, KDL::ChainDynParam& dyn, const Eigen::VectorXd& theta, const Eigen::VectorXd& dtheta,
             const psmc::QbarOptions& opt = {}) {
    iterations = 0;
    // residual r = g(q̄) − K_t(θ − q̄) (one gravity call)
    auto residual_norm = [&] {
      dyn.JntToGravity(qbar, jac.g0);
      residual.array() = jac.g0.data.array() - m.K_t.array() * (theta - qbar.data).array();
      return residual.lpNorm<Eigen::Infinity>();
    };
    // J_U = K_t + ∂g/∂q at the last residual's q̄ (k more gravity calls), factored
    auto factor_J_U = [&] {
      jac.jacobian_at_last(dyn, qbar);
      J_U = jac.J;
      J_U.diagonal() += m.K_t;
      llt.compute(J_U);
    };
    double r_norm = residual_norm();
    while (r_norm > opt.residual_tolerance && iterations < opt.r_max) {
      factor_J_U();
      step = llt.solve(residual);
      qbar.data -= step;
      ++iterations;
      r_norm = residual_norm();
      if (step.lpNorm<Eigen::Infinity>() < opt.tolerance) break;
    }
    // q̄̇ = J_U^{-1} K_t θ̇ at the returned q̄
    factor_J_U();
    dqbar.array() = m.K_t.array() * dtheta.array();
    llt.solveInPlace(dqbar);
  }
};

void BM_KDL_Qbar(benchmark::State& st) {
  const psmc::Model& m = robot();
  Kdl kdl(m);
  ThetaTrajectory tr(m.k);
  KdlQbar nr(m.k);
  nr.qbar.data = tr.theta;
  nr.solve(m, kdl.dyn, tr.theta, tr.dtheta);
  long iterations = 0, calls = 0;
  for (auto _ : st) {
    tr.advance();
    nr.solve(m, kdl.dyn, tr.theta, tr.dtheta);
    iterations += nr.iterations;
    ++calls;
    benchmark::DoNotOptimize(nr.qbar.data.data());
    benchmark::DoNotOptimize(nr.dqbar.data());
    benchmark::ClobberMemory();
  }
  st.counters["newton_its"] = static_cast<double>(iterations) / static_cast<double>(std::max(calls, 1L));
}
BENCHMARK(BM_KDL_Qbar);

}  // namespace
