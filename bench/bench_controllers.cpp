// One full controller sample on compact4 (docs/controllers.md): q̄ by Newton–Raphson, position law,
// FL+LQ torque loop — ours, against the same sample computed with KDL's dynamics.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <kdl/chaindynparam.hpp>
#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include "../tests/kdl_chain.hpp"
#include "psmc/control/controller.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/gain_design.hpp"

using namespace psmc;

namespace {

const Model& robot() {
  static const Model m = io::load_default_robot();
  return m;
}

// A slowly moving state near the hanging pose, advanced one "sample" per call.
struct Motion {
  Sensors s{4};
  Reference r{4};
  long n = 0;
  void next() {
    const double t = 1e-3 * static_cast<double>(n++);
    for (int i = 0; i < 4; ++i) {
      s.q[i] = 0.3 * std::sin(2.0 * t + i);
      s.theta[i] = s.q[i] + 0.01 * std::cos(3.0 * t + i);
      s.dq[i] = 0.6 * std::cos(2.0 * t + i);
      s.dtheta[i] = s.dq[i] - 0.03 * std::sin(3.0 * t + i);
    }
    r.q_d.setConstant(0.5);
  }
};

void run_controller(benchmark::State& state, ControllerParams::Kind kind, ControllerParams::Form form) {
  ControllerParams p = default_params(robot());
  p.kind = kind;
  p.form = form;
  auto c = make_controller(robot(), p);
  Motion m;
  m.next();
  c->reset(m.s);
  Command out(4);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(continuous_state_size(*c)), dz = z;
  for (auto _ : state) {
    m.next();
    if (continuous_form(*c))
      continuous_form(*c)->evaluate(0.0, m.s, m.r, z, dz, out);
    else
      c->update(0.0, c->period(), m.s, m.r, out);
    benchmark::DoNotOptimize(out.tau_m.data());
  }
  if (c->faults()) state.SkipWithError("controller faulted");
}

void BM_Ours_PsmcSample(benchmark::State& s) { run_controller(s, ControllerParams::Kind::psmc, ControllerParams::Form::discrete); }
void BM_Ours_PsmcContinuousEval(benchmark::State& s) { run_controller(s, ControllerParams::Kind::psmc, ControllerParams::Form::continuous); }
void BM_Ours_PdSample(benchmark::State& s) { run_controller(s, ControllerParams::Kind::pd, ControllerParams::Form::discrete); }
void BM_Ours_TomeiSample(benchmark::State& s) { run_controller(s, ControllerParams::Kind::tomei, ControllerParams::Form::discrete); }

// The same PSMC + torque-loop sample with KDL supplying g(q), ∂g/∂q (forward differences) and
// M(q̄): Newton–Raphson to the same tolerance, then the PSMC law and eq. (31).
void BM_KDL_PsmcSample(benchmark::State& state) {
  const Model& model = robot();
  const KDL::Chain chain = psmc::test::kdl_chain_from_model(model);
  KDL::ChainDynParam dyn(chain, KDL::Vector(model.gravity.x(), model.gravity.y(), model.gravity.z()));
  ControllerParams p = default_params(model);
  const LqDesign lq = design_lq(model.K_t, model.D_t, model.B, p.lq);
  const PsmcGains gains{p.K_P, p.K_I, p.K_D, p.Gamma, p.lambda};
  DiscretePsmcState st;
  st.reset(4);
  DiscretePsmcOutput po;
  po.resize(4);
  KDL::JntArray qk(4), gk(4), gp(4);
  KDL::JntSpaceInertiaMatrix Mk(4);
  Eigen::VectorXd qbar = Eigen::VectorXd::Zero(4), r(4), dqbar(4), sigma(4), tau_I = Eigen::VectorXd::Zero(4), tau_m(4);
  Eigen::MatrixXd J(4, 4);
  Eigen::LLT<Eigen::MatrixXd> llt(4), Mllt(4);
  Motion m;
  const double h = 1e-7;
  for (auto _ : state) {
    m.next();
    // Newton–Raphson (eq. 7) with KDL gravity and a forward-difference Jacobian
    for (int it = 0; it < 5; ++it) {
      qk.data = qbar;
      dyn.JntToGravity(qk, gk);
      r = gk.data - (model.K_t.array() * (m.s.theta - qbar).array()).matrix();
      if (r.lpNorm<Eigen::Infinity>() < 1e-12) break;
      for (int j = 0; j < 4; ++j) {
        qk.data = qbar;
        qk.data[j] += h;
        dyn.JntToGravity(qk, gp);
        J.col(j) = (gp.data - gk.data) / h;
      }
      J.diagonal() += model.K_t;
      llt.compute(J);
      qbar -= llt.solve(r);
    }
    dqbar = llt.solve((model.K_t.array() * m.s.dtheta.array()).matrix());
    sigma = (m.r.q_d - qbar) + (p.lambda.array() * (m.r.dq_d - dqbar).array()).matrix();
    discrete_psmc_step(gains, p.T, sigma, qbar, st, po);
    const Eigen::VectorXd tau_r = po.tau_c + gk.data;
    const Eigen::ArrayXd phi = (m.s.theta - m.s.q).array(), dphi = (m.s.dtheta - m.s.dq).array();
    const Eigen::VectorXd tau_t = (model.K_t.array() * phi + model.D_t.array() * dphi).matrix();
    tau_I += p.T * (tau_r - tau_t);
    // eq. (31) with KDL's M(q̄)
    dyn.JntToMass(qk, Mk);
    Mllt.compute(Mk.data);
    const Eigen::VectorXd fl = Mllt.solve(tau_t - gk.data);
    tau_m = (tau_r.array() + (model.D_m - p.D_a).array() * m.s.dtheta.array() +
             model.B.array() * (fl.array() - lq.K_tauI.array() * tau_I.array() - lq.K_phi.array() * phi -
                                lq.K_dphi.array() * dphi))
                .matrix();
    benchmark::DoNotOptimize(tau_m.data());
  }
}

// Latency distribution of single samples: 1e5 calls timed one by one (steady_clock), median and
// p99 reported as counters (ns). Clock overhead (~20 ns) is included.
void BM_Ours_PsmcSampleLatency(benchmark::State& state) {
  ControllerParams p = default_params(robot());
  auto c = make_controller(robot(), p);
  Motion m;
  m.next();
  c->reset(m.s);
  Command out(4);
  std::vector<double> ns(100000);
  for (auto _ : state) {
    for (double& v : ns) {
      m.next();
      const auto t0 = std::chrono::steady_clock::now();
      c->update(0.0, c->period(), m.s, m.r, out);
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(out.tau_m.data());
      v = std::chrono::duration<double, std::nano>(t1 - t0).count();
    }
  }
  std::sort(ns.begin(), ns.end());
  state.counters["median_ns"] = ns[ns.size() / 2];
  state.counters["p99_ns"] = ns[ns.size() * 99 / 100];
}

}  // namespace

BENCHMARK(BM_Ours_PsmcSampleLatency)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Ours_PsmcSample);
BENCHMARK(BM_KDL_PsmcSample);
BENCHMARK(BM_Ours_PsmcContinuousEval);
BENCHMARK(BM_Ours_PdSample);
BENCHMARK(BM_Ours_TomeiSample);
