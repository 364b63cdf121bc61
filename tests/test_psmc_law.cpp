// Tests of the per-sample PSMC laws (docs/method.md §3, eq. 10–19) and the torque-limited PID (docs/method.md §4):
// properties (i)–(v) of docs/method.md §3, the identity of eq. (17), eq. (18)–(19) against a direct solution
// of eq. (16), input validation and the absence of heap allocation.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "psmc/control/psmc_law.hpp"
#include "psmc/errors.hpp"
#include "tolerances.hpp"

namespace {

using Eigen::VectorXd;
constexpr double inf = std::numeric_limits<double>::infinity();

// Seeded random source with the few distributions the tests need.
struct Rng {
  explicit Rng(std::uint64_t seed) : gen(seed) {}
  std::mt19937_64 gen;
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen); }
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  double signed_log(double lo, double hi) { return (chance(0.5) ? 1.0 : -1.0) * log_uniform(lo, hi); }
};

// Random diagonal gains for k joints; zeros, Γ = ∞ and λ = 0 all occur. Always K_A > 0.
psmc::PsmcGains random_gains(Rng& r, int k, bool continuous = false) {
  psmc::PsmcGains g;
  g.K_P.resize(k);
  g.K_I.resize(k);
  g.K_D.resize(k);
  g.Gamma.resize(k);
  g.lambda.resize(k);
  for (int j = 0; j < k; ++j) {
    g.K_P[j] = r.chance(0.15) ? 0.0 : r.log_uniform(0.1, 1e3);
    g.K_I[j] = r.chance(0.4) ? 0.0 : r.log_uniform(0.1, 1e4);
    g.K_D[j] = (!continuous && r.chance(0.15)) ? 0.0 : r.log_uniform(1e-2, 1e2);
    if (g.K_P[j] == 0.0 && g.K_I[j] == 0.0 && g.K_D[j] == 0.0) g.K_D[j] = 1.0;
    g.Gamma[j] = (!continuous && r.chance(0.15)) ? inf : r.log_uniform(0.1, 300.0);
    g.lambda[j] = (!continuous && r.chance(0.2)) ? 0.0 : r.log_uniform(1e-3, 2.0);
  }
  return g;
}

// One random discrete sample: gains, T, σ_n, q̄_n and the state (a_{n−1}, ȧ_{n−1}).
struct DiscreteCase {
  psmc::PsmcGains g;
  double T = 0.0;
  VectorXd sigma, qbar;
  psmc::DiscretePsmcState state;
};

DiscreteCase random_discrete_case(Rng& r, int k) {
  DiscreteCase c;
  c.g = random_gains(r, k);
  c.T = r.log_uniform(1e-4, 1e-2);
  c.sigma.resize(k);
  c.qbar.resize(k);
  c.state.reset(k);
  for (int j = 0; j < k; ++j) {
    c.sigma[j] = r.signed_log(1e-6, 1.0);
    c.qbar[j] = r.uniform(-3.0, 3.0);
    c.state.a1[j] = r.uniform(-1.0, 1.0);
    c.state.da1[j] = r.signed_log(1e-6, 0.5);
  }
  return c;
}

// docs/method.md §3 literally, on the states a_{n−1}, a_{n−2}: returns τ* and fills a_n.
double spec_tau_star(double K_P, double K_I, double K_D, double lambda, double T, double sigma,
                     double a1, double a2) {
  const double K_A = K_D + K_P * T + K_I * T * T;
  const double da1 = (a1 - a2) / T;
  return K_A * sigma / (T + lambda) + K_I * a1 + ((K_P + K_I * T) * lambda - K_D) * da1 / (T + lambda);
}
double spec_a_n(double K_P, double K_I, double K_D, double T, double tau_c, double a1, double a2) {
  const double K_A = K_D + K_P * T + K_I * T * T;
  return (T * T * tau_c + (2.0 * K_D + K_P * T) * a1 - K_D * a2) / K_A;
}

constexpr int kCases = 5000;  // random samples per property loop
constexpr int kJoints = 4;    // joints per random sample

// ---------------------------------------------------------------------------------------------

TEST(PsmcLaw, SatIsFootnote4) {
  EXPECT_EQ(psmc::sat(0.3), 0.3);
  EXPECT_EQ(psmc::sat(-0.7), -0.7);
  EXPECT_EQ(psmc::sat(1.0), 1.0);
  EXPECT_EQ(psmc::sat(2.5), 1.0);
  EXPECT_EQ(psmc::sat(-1e300), -1.0);
  EXPECT_EQ(psmc::sat(inf), 1.0);
  EXPECT_TRUE(std::isnan(psmc::sat(std::nan(""))));
  // Γ sat(x/Γ) as a clamp, including Γ = ∞.
  EXPECT_EQ(psmc::saturate(7.0, 5.0), 5.0);
  EXPECT_EQ(psmc::saturate(-7.0, 5.0), -5.0);
  EXPECT_EQ(psmc::saturate(3.0, 5.0), 3.0);
  EXPECT_EQ(psmc::saturate(1e200, inf), 1e200);
  Rng r(11);
  for (int i = 0; i < kCases; ++i) {
    const double x = r.signed_log(1e-3, 1e3), G = r.log_uniform(1e-2, 1e2);
    EXPECT_NEAR(psmc::saturate(x, G), G * psmc::sat(x / G), psmc::tol::saturate_rounding * G);
    EXPECT_NEAR(psmc::sat(x), x / std::max(1.0, std::abs(x)), 0.0);
  }
}

// Eq. (17): δ = β + γ sat(ρ/(κγ) − β/γ) solves δ = β + γ sgn(ρ − κδ), sgn set-valued at 0.
TEST(PsmcLaw, Eq17IdentitySolvesTheSignumEquation) {
  Rng r(17);
  int inside = 0, at_limit = 0;
  for (int i = 0; i < 20 * kCases; ++i) {
    const double beta = r.signed_log(1e-3, 1e3), gamma = r.log_uniform(1e-3, 1e3);
    const double kappa = r.log_uniform(1e-3, 1e3), rho = r.signed_log(1e-3, 1e3);
    const double delta = beta + gamma * psmc::sat(rho / (kappa * gamma) - beta / gamma);
    // u = sgn(ρ − κδ) as implied by δ; it must lie in [−1, 1].
    const double u = (delta - beta) / gamma;
    const double arg = rho - kappa * delta;
    const double arg_scale = std::abs(rho) + kappa * (std::abs(beta) + gamma);
    const double tol = psmc::tol::psmc_identity;
    ASSERT_LE(std::abs(u), 1.0 + tol);
    if (std::abs(u) < 1.0 - tol) {
      // Interior: sgn is at its set-valued point, so its argument must vanish.
      ++inside;
      ASSERT_LE(std::abs(arg), tol * arg_scale) << "beta=" << beta << " gamma=" << gamma;
    } else {
      // At ±1: the argument has that sign (or is 0 to round-off).
      ++at_limit;
      ASSERT_GE(arg * (u > 0 ? 1.0 : -1.0), -tol * arg_scale);
    }
  }
  EXPECT_GT(inside, kCases);
  EXPECT_GT(at_limit, kCases);
}

// The implementation (states a_{n−1}, ȧ_{n−1}) against docs/method.md §3 written on a_{n−1}, a_{n−2}.
TEST(PsmcLaw, DiscreteMatchesSpecFormulas) {
  Rng r(3);
  psmc::DiscretePsmcOutput out;
  out.resize(kJoints);
  for (int i = 0; i < kCases; ++i) {
    DiscreteCase c = random_discrete_case(r, kJoints);
    const VectorXd a1 = c.state.a1, da1 = c.state.da1;
    psmc::discrete_psmc_step(c.g, c.T, c.sigma, c.qbar, c.state, out);
    for (int j = 0; j < kJoints; ++j) {
      const double T = c.T, K_P = c.g.K_P[j], K_I = c.g.K_I[j], K_D = c.g.K_D[j];
      const double a2 = a1[j] - T * da1[j];
      const double ts = spec_tau_star(K_P, K_I, K_D, c.g.lambda[j], T, c.sigma[j], a1[j], a2);
      const double tc = c.g.Gamma[j] * psmc::sat(ts / c.g.Gamma[j]);
      const double tc_spec = std::isinf(c.g.Gamma[j]) ? ts : tc;
      const double K_A = K_D + K_P * T + K_I * T * T;
      // τ* has terms of size K_A|σ|/(T+λ), K_I|a|, (K_P+K_I T)λ|ȧ|/(T+λ) and K_D|ȧ|/(T+λ);
      // a_{n−2} built from ȧ_{n−1} adds |a_{n−1}|ε/T to ȧ_{n−1}.
      const double da_err = std::abs(a1[j]) / T;
      const double tscale = K_A * std::abs(c.sigma[j]) / (T + c.g.lambda[j]) + K_I * std::abs(a1[j]) +
                            ((K_P + K_I * T) * c.g.lambda[j] + K_D) * (std::abs(da1[j]) + da_err) /
                                (T + c.g.lambda[j]);
      ASSERT_NEAR(out.tau_c[j], tc_spec, psmc::tol::psmc_identity * tscale) << "case " << i;
      const double an = spec_a_n(K_P, K_I, K_D, T, out.tau_c[j], a1[j], a2);
      ASSERT_NEAR(out.a[j], an, psmc::tol::psmc_identity * (std::abs(an) + std::abs(a1[j]) + T * T * tscale / K_A));
      ASSERT_EQ(out.sigma[j], c.sigma[j]);
      ASSERT_EQ(out.p[j], c.qbar[j] + out.da[j]);
      // The state has advanced.
      ASSERT_EQ(c.state.a1[j], out.a[j]);
      ASSERT_EQ(c.state.da1[j], out.da[j]);
    }
  }
}

// Property (i): τ_c = K_D ä_n + K_P ȧ_n + K_I a_n with backward differences, and |τ_c| ≤ Γ.
TEST(PsmcLaw, PropertyI_TorqueIsTheBackwardEulerPidCoupling) {
  Rng r(1);
  psmc::DiscretePsmcOutput out;
  out.resize(kJoints);
  int saturated = 0, free_ = 0;
  for (int i = 0; i < kCases; ++i) {
    DiscreteCase c = random_discrete_case(r, kJoints);
    const VectorXd a1 = c.state.a1, da1 = c.state.da1;
    psmc::discrete_psmc_step(c.g, c.T, c.sigma, c.qbar, c.state, out);
    for (int j = 0; j < kJoints; ++j) {
      const double T = c.T, K_P = c.g.K_P[j], K_I = c.g.K_I[j], K_D = c.g.K_D[j];
      ASSERT_LE(std::abs(out.tau_c[j]), c.g.Gamma[j]);
      (std::abs(out.tau_c[j]) == c.g.Gamma[j] ? saturated : free_)++;
      // Backward differences from a_n, a_{n−1} and ȧ_{n−1}.
      const double da = out.da[j], dda = (da - da1[j]) / T;
      ASSERT_NEAR(out.dda[j], dda, psmc::tol::few_ulps * std::abs(dda));
      ASSERT_NEAR(da, (out.a[j] - a1[j]) / T, psmc::tol::rate_from_integrals * (std::abs(out.a[j]) + std::abs(a1[j])) / T);
      const double tau_pid = K_D * dda + K_P * da + K_I * out.a[j];
      const double scale = std::abs(out.tau_c[j]) + K_D * (std::abs(da) + std::abs(da1[j])) / T +
                           K_P * std::abs(da) + K_I * std::abs(out.a[j]);
      ASSERT_NEAR(out.tau_c[j], tau_pid, psmc::tol::psmc_identity * scale)
          << "case " << i << " joint " << j;
    }
  }
  // Both regimes were exercised.
  EXPECT_GT(saturated, kCases / 5);
  EXPECT_GT(free_, kCases / 5);
}

// Property (ii): s_n = σ_n − ȧ_n − λ ä_n is 0 below saturation and has the sign of τ_c when
// saturated. In torque units K_A s_n/(T+λ) = τ* − τ_c exactly, which is checked too.
TEST(PsmcLaw, PropertyII_DiscreteSlidingVariable) {
  Rng r(2);
  psmc::DiscretePsmcOutput out;
  out.resize(kJoints);
  int saturated = 0, free_ = 0;
  for (int i = 0; i < kCases; ++i) {
    DiscreteCase c = random_discrete_case(r, kJoints);
    const VectorXd a1 = c.state.a1, da1 = c.state.da1;
    psmc::discrete_psmc_step(c.g, c.T, c.sigma, c.qbar, c.state, out);
    for (int j = 0; j < kJoints; ++j) {
      const double T = c.T, K_P = c.g.K_P[j], K_I = c.g.K_I[j], K_D = c.g.K_D[j];
      const double lambda = c.g.lambda[j], K_A = K_D + K_P * T + K_I * T * T;
      const double s = c.sigma[j] - out.da[j] - lambda * out.dda[j];
      const double S = K_A * s / (T + lambda);  // torque units
      const double scale =
          K_A * (std::abs(c.sigma[j]) + std::abs(out.da[j]) +
                 lambda * (std::abs(out.da[j]) + std::abs(da1[j])) / T) / (T + lambda) +
          std::abs(out.tau_c[j]) + K_D * (std::abs(out.da[j]) + std::abs(da1[j])) / T +
          K_I * (std::abs(a1[j]) + std::abs(out.a[j]));
      const double tol = psmc::tol::psmc_identity * scale;
      // τ* of docs/method.md §3 written on the states a_{n−1}, ȧ_{n−1}.
      const double ts = K_A * c.sigma[j] / (T + lambda) + K_I * a1[j] +
                        ((K_P + K_I * T) * lambda - K_D) * da1[j] / (T + lambda);
      ASSERT_NEAR(S, ts - out.tau_c[j], tol + psmc::tol::psmc_identity * std::abs(ts));
      if (std::abs(out.tau_c[j]) < c.g.Gamma[j]) {
        ++free_;
        ASSERT_LE(std::abs(S), tol) << "case " << i << " joint " << j;
      } else {
        ++saturated;
        const double sign_tau = out.tau_c[j] > 0 ? 1.0 : -1.0;
        ASSERT_GE(S * sign_tau, -tol);
        // Clearly beyond the limit: the sign is strict.
        if (std::abs(ts) > c.g.Gamma[j] + 2.0 * tol) {
          ASSERT_GT(S * sign_tau, 0.0);
        }
      }
    }
  }
  EXPECT_GT(saturated, kCases / 5);
  EXPECT_GT(free_, kCases / 5);
}

// Property (iii): as T → 0 the discrete law converges (first order) to the continuous one,
// integrated here by RK4 with a fine step, for a smooth σ(t) that drives every joint into and
// out of saturation.
TEST(PsmcLaw, PropertyIII_DiscreteConvergesToContinuous) {
  constexpr int k = 3;
  psmc::PsmcGains g;
  g.K_P = (VectorXd(k) << 100, 400, 50).finished();
  g.K_I = (VectorXd(k) << 0, 200, 20).finished();
  g.K_D = (VectorXd(k) << 10, 20, 2).finished();
  g.Gamma = (VectorXd(k) << 5, 20, 1).finished();
  g.lambda = (VectorXd(k) << 0.1, 0.05, 0.2).finished();
  psmc::validate_gains(g, psmc::PsmcLaw::continuous);
  const VectorXd A = (VectorXd(k) << 0.2, 0.1, 0.3).finished();
  const VectorXd f = (VectorXd(k) << 1.0, 1.5, 0.7).finished();
  auto sigma_at = [&](double t, VectorXd& s) {
    for (int j = 0; j < k; ++j)
      s[j] = A[j] * (std::sin(2 * M_PI * f[j] * t) + 0.5 * std::sin(2 * M_PI * 2.3 * f[j] * t + 1.0));
  };
  constexpr double t_end = 2.0;
  constexpr int n_checks = 20;  // compare every 0.1 s
  // Continuous reference: RK4 on (a, ȧ) from a(0) = ȧ(0) = 0, recorded at the check times.
  std::vector<VectorXd> a_ref(n_checks + 1, VectorXd::Zero(k)), tau_ref(n_checks + 1, VectorXd::Zero(k));
  {
    const int steps_per_check = 10000;  // h = 1e-5 s
    const double h = t_end / n_checks / steps_per_check;
    VectorXd a = VectorXd::Zero(k), da = VectorXd::Zero(k), s(k), tau(k), dda(k);
    VectorXd k1a(k), k1v(k), k2a(k), k2v(k), k3a(k), k3v(k), k4a(k), k4v(k);
    auto rhs = [&](double t, const VectorXd& x, const VectorXd& v, VectorXd& dx, VectorXd& dv) {
      sigma_at(t, s);
      psmc::continuous_psmc(g, s, x, v, tau, dv);
      dx = v;
    };
    int saturated_samples = 0;
    for (int c = 0; c <= n_checks; ++c) {
      const double t = c * (t_end / n_checks);
      sigma_at(t, s);
      psmc::continuous_psmc(g, s, a, da, tau, dda);
      a_ref[c] = a;
      tau_ref[c] = tau;
      if (c == n_checks) break;
      for (int i = 0; i < steps_per_check; ++i) {
        const double ti = t + i * h;
        rhs(ti, a, da, k1a, k1v);
        rhs(ti + h / 2, a + h / 2 * k1a, da + h / 2 * k1v, k2a, k2v);
        rhs(ti + h / 2, a + h / 2 * k2a, da + h / 2 * k2v, k3a, k3v);
        rhs(ti + h, a + h * k3a, da + h * k3v, k4a, k4v);
        a += h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a);
        da += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
        sigma_at(ti + h, s);
        psmc::continuous_psmc(g, s, a, da, tau, dda);
        saturated_samples += int((tau.array().abs() >= g.Gamma.array()).count());
      }
    }
    // Every joint must saturate for part of the run for the test to mean something.
    ASSERT_GT(saturated_samples, 1000);
  }
  double a_scale = 0.0;
  for (const auto& a : a_ref) a_scale = std::max(a_scale, a.cwiseAbs().maxCoeff());
  // Discrete runs at T = 1/100 … 1/1600 s; the first call uses σ(T) and yields a(T).
  std::vector<double> err_a, err_tau;
  for (int steps = 100; steps <= 1600; steps *= 2) {
    const double T = 1.0 / steps;
    psmc::validate_gains(g, psmc::PsmcLaw::discrete, T);
    psmc::DiscretePsmcState st;
    st.reset(k);
    psmc::DiscretePsmcOutput out;
    out.resize(k);
    VectorXd s(k);
    const VectorXd qbar = VectorXd::Zero(k);
    double ea = 0.0, et = 0.0;
    const int n_end = int(std::lround(t_end * steps)), per_check = n_end / n_checks;
    for (int n = 1; n <= n_end; ++n) {
      sigma_at(n * T, s);
      psmc::discrete_psmc_step(g, T, s, qbar, st, out);
      if (n % per_check == 0) {
        const int c = n / per_check;
        ea = std::max(ea, (out.a - a_ref[c]).cwiseAbs().maxCoeff() / a_scale);
        et = std::max(et, ((out.tau_c - tau_ref[c]).array() / g.Gamma.array()).abs().maxCoeff());
      }
    }
    err_a.push_back(ea);
    err_tau.push_back(et);
  }
  for (std::size_t i = 0; i + 1 < err_a.size(); ++i) {
    // Halving T roughly halves the error (first-order convergence).
    const double ra = err_a[i] / err_a[i + 1], rt = err_tau[i] / err_tau[i + 1];
    EXPECT_GT(ra, psmc::tol::euler_order_ratio_min) << "a error " << err_a[i] << " -> " << err_a[i + 1];
    EXPECT_LT(ra, psmc::tol::euler_order_ratio_max) << "a error " << err_a[i] << " -> " << err_a[i + 1];
    EXPECT_GT(rt, psmc::tol::euler_order_ratio_min) << "tau error " << err_tau[i] << " -> " << err_tau[i + 1];
    EXPECT_LT(rt, psmc::tol::euler_order_ratio_max) << "tau error " << err_tau[i] << " -> " << err_tau[i + 1];
  }
  EXPECT_LT(err_a.back(), psmc::tol::discrete_to_continuous_a);
  EXPECT_LT(err_tau.back(), psmc::tol::discrete_to_continuous_tau);
}

// Property (iv), Γ → ∞: a discrete PID on the proxy error u = p − q̄, where the proxy obeys
// the backward-Euler sliding surface (T+λ) u_n = T σ_n + λ u_{n−1}. Written out by hand here.
TEST(PsmcLaw, PropertyIV_InfiniteGammaIsADiscretePid) {
  Rng r(4);
  for (const double big : {inf, 1e15}) {
    for (int trial = 0; trial < 200; ++trial) {
      psmc::PsmcGains g = random_gains(r, kJoints);
      g.Gamma.setConstant(big);
      const double T = r.log_uniform(1e-4, 1e-2);
      psmc::validate_gains(g, psmc::PsmcLaw::discrete, T);
      psmc::DiscretePsmcState st;
      st.reset(kJoints);
      psmc::DiscretePsmcOutput out;
      out.resize(kJoints);
      VectorXd sigma = VectorXd::Zero(kJoints), qbar(kJoints);
      VectorXd u_prev = VectorXd::Zero(kJoints), integral = VectorXd::Zero(kJoints);
      for (int n = 0; n < 100; ++n) {
        // A random walk with occasional jumps.
        for (int j = 0; j < kJoints; ++j) {
          sigma[j] += r.uniform(-0.01, 0.01) + (r.chance(0.05) ? r.uniform(-1.0, 1.0) : 0.0);
          qbar[j] = r.uniform(-1.0, 1.0);
        }
        psmc::discrete_psmc_step(g, T, sigma, qbar, st, out);
        for (int j = 0; j < kJoints; ++j) {
          const double lambda = g.lambda[j];
          const double u = (T * sigma[j] + lambda * u_prev[j]) / (T + lambda);
          integral[j] += T * u;
          const double du = (u - u_prev[j]) / T;
          const double tau = g.K_P[j] * u + g.K_I[j] * integral[j] + g.K_D[j] * du;
          const double scale = g.K_P[j] * std::abs(u) + g.K_I[j] * std::abs(integral[j]) +
                               g.K_D[j] * (std::abs(u) + std::abs(u_prev[j])) / T;
          ASSERT_NEAR(out.tau_c[j], tau, 10 * psmc::tol::psmc_identity * scale)
              << "trial " << trial << " n " << n << " joint " << j;
          ASSERT_NEAR(out.p[j] - qbar[j], u, 10 * psmc::tol::psmc_identity * (std::abs(u) + std::abs(sigma[j])));
          u_prev[j] = u;
        }
      }
    }
  }
}

// Property (iv), λ = 0 and finite Γ: a saturated PID on the tracking error. Before any
// saturation it is exactly saturated_pid_step with ė_n = (e_n − e_{n−1})/T (the first saturated
// sample included); afterwards the PID's memories are the proxy's (ȧ_{n−1}, a_{n−1}), which
// saturation has held back (an anti-windup), so the two differ. Small λ approaches λ = 0.
TEST(PsmcLaw, PropertyIV_ZeroLambdaIsASaturatedPid) {
  Rng r(5);
  int differed = 0;
  for (int trial = 0; trial < 200; ++trial) {
    psmc::PsmcGains g = random_gains(r, kJoints);
    g.lambda.setZero();
    const double T = r.log_uniform(1e-4, 1e-2);
    // Γ between 1 % and 50 % of the torque the jump of 10 rad asks for, so it saturates.
    for (int j = 0; j < kJoints; ++j) {
      const double K_A = g.K_D[j] + g.K_P[j] * T + g.K_I[j] * T * T;
      g.Gamma[j] = r.log_uniform(0.01, 0.5) * K_A * 10.0 / T;
    }
    psmc::validate_gains(g, psmc::PsmcLaw::discrete, T);
    psmc::validate_gains(g, psmc::PsmcLaw::saturated_pid, T);
    psmc::PsmcGains g_small = g;
    g_small.lambda.setConstant(1e-12);
    psmc::DiscretePsmcState st, st_small;
    st.reset(kJoints);
    st_small.reset(kJoints);
    psmc::DiscretePsmcOutput out, out_small;
    out.resize(kJoints);
    out_small.resize(kJoints);
    psmc::PdState pid;
    pid.reset(kJoints);
    VectorXd e(kJoints), e_prev = VectorXd::Zero(kJoints), de(kJoints), tau_pid(kJoints);
    const VectorXd qbar = VectorXd::Zero(kJoints);
    std::vector<bool> ever_saturated(kJoints, false);
    for (int n = 0; n < 100; ++n) {
      // Tiny smooth errors (far below Γ), then a large jump at n = 50.
      for (int j = 0; j < kJoints; ++j) {
        const double tiny = 1e-9 * std::sin(0.3 * n + j);
        e[j] = n < 50 ? tiny : 10.0 + tiny;
      }
      de = (e - e_prev) / T;
      const VectorXd da1 = st.da1, a1 = st.a1;
      psmc::discrete_psmc_step(g, T, e, qbar, st, out);
      psmc::discrete_psmc_step(g_small, T, e, qbar, st_small, out_small);
      psmc::saturated_pid_step(g, T, e, de, pid, tau_pid);
      for (int j = 0; j < kJoints; ++j) {
        const double K_P = g.K_P[j], K_I = g.K_I[j], K_D = g.K_D[j];
        const double scale = K_P * std::abs(e[j]) + K_D * (std::abs(e[j]) + std::abs(da1[j])) / T +
                             K_I * (std::abs(a1[j]) + T * std::abs(e[j])) + g.Gamma[j];
        const double tol = psmc::tol::psmc_identity * scale;
        // Always: Γ sat of the PID with the proxy's memories.
        const double tau_mem = psmc::saturate(
            K_P * e[j] + K_D * (e[j] - da1[j]) / T + K_I * (a1[j] + T * e[j]), g.Gamma[j]);
        ASSERT_NEAR(out.tau_c[j], tau_mem, tol);
        // λ → 0 is continuous.
        ASSERT_NEAR(out_small.tau_c[j], out.tau_c[j], psmc::tol::lambda_continuity * scale);
        if (!ever_saturated[j]) {
          ASSERT_NEAR(out.tau_c[j], tau_pid[j], tol) << "trial " << trial << " n " << n;
        } else if (std::abs(out.tau_c[j] - tau_pid[j]) > psmc::tol::memory_visible * g.Gamma[j]) {
          ++differed;
        }
        if (std::abs(out.tau_c[j]) >= g.Gamma[j]) ever_saturated[j] = true;
      }
      e_prev = e;
    }
    for (int j = 0; j < kJoints; ++j) ASSERT_TRUE(ever_saturated[j]);
  }
  EXPECT_GT(differed, 0);
}

// Property (v): below saturation the proxy follows q_d through the first-order lag 1/(1 + λs),
// whatever K_P; at the step the torque is about K_D Δ/λ. q̄ is held at 0 and q_d jumps by Δ
// at t = 0 (q̇_d = 0 after the jump), so σ_n = Δ for n ≥ 0 and p_n = ȧ_n.
TEST(PsmcLaw, PropertyV_ProxyIsAFirstOrderLagOfTheTarget) {
  const double T = 1e-3, lambda = 0.1, Delta = 0.2, K_D = 5.0, Gamma = 20.0;
  for (const double K_P : {50.0, 10.0}) {
    psmc::PsmcGains g;
    g.K_P = VectorXd::Constant(1, K_P);
    g.K_I = VectorXd::Zero(1);
    g.K_D = VectorXd::Constant(1, K_D);
    g.Gamma = VectorXd::Constant(1, Gamma);
    g.lambda = VectorXd::Constant(1, lambda);
    psmc::validate_gains(g, psmc::PsmcLaw::discrete, T);
    psmc::DiscretePsmcState st;
    st.reset(1);
    psmc::DiscretePsmcOutput out;
    out.resize(1);
    const VectorXd sigma = VectorXd::Constant(1, Delta), qbar = VectorXd::Zero(1);
    const double rr = lambda / (T + lambda);  // discrete pole of the backward-Euler lag
    for (int n = 0; n <= 1500; ++n) {
      psmc::discrete_psmc_step(g, T, sigma, qbar, st, out);
      ASSERT_LT(std::abs(out.tau_c[0]), Gamma);  // the whole run is below saturation
      if (n == 0) {
        // The push at the jump: K_D Δ/λ up to O(T/λ) and the K_P share.
        EXPECT_NEAR(out.tau_c[0], K_D * Delta / lambda, psmc::tol::jump_push * K_D * Delta / lambda);
      }
      // Exactly the backward-Euler lag …
      ASSERT_NEAR(out.p[0], Delta * (1.0 - std::pow(rr, n + 1)), psmc::tol::psmc_identity * Delta);
      // … and the continuous lag Δ(1 − e^{−t/λ}) up to O(T/λ).
      const double t = n * T;
      if (n == 50 || n == 100 || n == 200 || n == 300) {
        EXPECT_NEAR(out.p[0], Delta * (1.0 - std::exp(-t / lambda)), psmc::tol::proxy_lag * Delta * T / lambda)
            << "t = " << t;
      }
    }
    // Settled: τ_c → K_P Δ (the PID holds the proxy error at Δ since q̄ does not move).
    EXPECT_NEAR(out.tau_c[0], K_P * Delta, psmc::tol::pid_settled * K_P * Delta);
  }
}

// Eq. (18)–(19) against eq. (16) solved directly: per joint, ä is the root of the monotone
// f(ä) = K_D ä + K_P ȧ + K_I a − Γ sgn(ψ − λ ä), found by bisection (the root may be the jump
// of sgn at ä = ψ/λ).
TEST(PsmcLaw, ContinuousFormSolvesEq16) {
  Rng r(16);
  VectorXd sigma(kJoints), a(kJoints), da(kJoints), tau(kJoints), dda(kJoints);
  int saturated = 0, free_ = 0;
  for (int i = 0; i < kCases; ++i) {
    psmc::PsmcGains g = random_gains(r, kJoints, true);
    psmc::validate_gains(g, psmc::PsmcLaw::continuous);
    for (int j = 0; j < kJoints; ++j) {
      sigma[j] = r.signed_log(1e-6, 1.0);
      a[j] = r.uniform(-1.0, 1.0);
      da[j] = r.signed_log(1e-6, 0.5);
    }
    psmc::continuous_psmc(g, sigma, a, da, tau, dda);
    for (int j = 0; j < kJoints; ++j) {
      const double K_D = g.K_D[j], G = g.Gamma[j], lambda = g.lambda[j];
      const double c = g.K_P[j] * da[j] + g.K_I[j] * a[j], psi = sigma[j] - da[j];
      auto sgn = [](double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); };
      auto f = [&](double x) { return K_D * x + c - G * sgn(psi - lambda * x); };
      double lo = -(std::abs(c) + G) / K_D - 1.0, hi = (std::abs(c) + G) / K_D + 1.0;
      ASSERT_LT(f(lo), 0.0);
      ASSERT_GT(f(hi), 0.0);
      for (int it = 0; it < 2000 && hi - lo > 0.0; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        (f(mid) < 0.0 ? lo : hi) = mid;
      }
      const double root = 0.5 * (lo + hi);
      const double x_scale = (G + std::abs(c)) / K_D + std::abs(psi) / lambda;
      ASSERT_NEAR(dda[j], root, psmc::tol::psmc_identity * x_scale) << "case " << i << " joint " << j;
      ASSERT_NEAR(tau[j], K_D * root + c, psmc::tol::psmc_identity * K_D * x_scale);
      ASSERT_LE(std::abs(tau[j]), G);
      (std::abs(tau[j]) == G ? saturated : free_)++;
    }
  }
  EXPECT_GT(saturated, kCases / 5);
  EXPECT_GT(free_, kCases / 5);
}

// Γ = ∞ in the continuous form: no saturation, ψ − λä = 0 exactly solved.
TEST(PsmcLaw, ContinuousInfiniteGamma) {
  psmc::PsmcGains g;
  g.K_P = VectorXd::Constant(2, 30.0);
  g.K_I = VectorXd::Constant(2, 5.0);
  g.K_D = VectorXd::Constant(2, 2.0);
  g.Gamma = VectorXd::Constant(2, inf);
  g.lambda = VectorXd::Constant(2, 0.05);
  psmc::validate_gains(g, psmc::PsmcLaw::continuous);
  const VectorXd sigma = (VectorXd(2) << 3.0, -0.4).finished();
  const VectorXd a = (VectorXd(2) << 0.1, 0.2).finished(), da = (VectorXd(2) << 0.5, -0.1).finished();
  VectorXd tau(2), dda(2);
  psmc::continuous_psmc(g, sigma, a, da, tau, dda);
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(dda[j], (sigma[j] - da[j]) / g.lambda[j], psmc::tol::continuous_unsaturated);
    EXPECT_TRUE(std::isfinite(tau[j]));
  }
}

// The baseline of docs/method.md §4, by hand: backward-Euler integral, Γ sat(Γ^{-1}(·)), no anti-windup.
TEST(PsmcLaw, SaturatedPidByHand) {
  psmc::PsmcGains g;
  g.K_P = (VectorXd(2) << 100.0, 10.0).finished();
  g.K_I = (VectorXd(2) << 50.0, 0.0).finished();
  g.K_D = (VectorXd(2) << 5.0, 1.0).finished();
  g.Gamma = (VectorXd(2) << 20.0, inf).finished();
  const double T = 0.01;
  psmc::validate_gains(g, psmc::PsmcLaw::saturated_pid, T);
  psmc::PdState st;
  st.reset(2);
  VectorXd tau(2);
  const VectorXd e = (VectorXd(2) << 0.1, 3.0).finished(), de = (VectorXd(2) << -1.0, 2.0).finished();
  psmc::saturated_pid_step(g, T, e, de, st, tau);
  EXPECT_DOUBLE_EQ(st.integral[0], 0.001);
  EXPECT_DOUBLE_EQ(tau[0], 100.0 * 0.1 - 5.0 + 50.0 * 0.001);
  EXPECT_DOUBLE_EQ(tau[1], 30.0 + 2.0);
  const VectorXd e_big = (VectorXd(2) << 1.0, 3.0).finished();
  for (int n = 0; n < 10; ++n) psmc::saturated_pid_step(g, T, e_big, de, st, tau);
  EXPECT_EQ(tau[0], 20.0);                             // clipped at Γ
  EXPECT_DOUBLE_EQ(st.integral[0], 0.001 + 10 * 0.01);  // keeps integrating while clipped
  EXPECT_DOUBLE_EQ(tau[1], 32.0);                       // Γ = ∞: plain PD
}

// ---------------------------------------------------------------------------------------------
// Validation

psmc::PsmcGains valid_gains() {
  psmc::PsmcGains g;
  g.K_P = VectorXd::Constant(3, 100.0);
  g.K_I = VectorXd::Constant(3, 10.0);
  g.K_D = VectorXd::Constant(3, 5.0);
  g.Gamma = VectorXd::Constant(3, 20.0);
  g.lambda = VectorXd::Constant(3, 0.1);
  return g;
}

// Expects fn to throw psmc::InputError whose key is `key`.
void expect_input_error(const std::function<void()>& fn, const std::string& key) {
  try {
    fn();
    ADD_FAILURE() << "no InputError thrown, expected key " << key;
  } catch (const psmc::InputError& e) {
    EXPECT_EQ(e.key, key) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos);
  }
}

TEST(PsmcLawValidation, AcceptsValidAndLimitCases) {
  psmc::PsmcGains g = valid_gains();
  EXPECT_NO_THROW(psmc::validate_gains(g, psmc::PsmcLaw::discrete, 1e-3));
  EXPECT_NO_THROW(psmc::validate_gains(g, psmc::PsmcLaw::continuous));
  EXPECT_NO_THROW(psmc::validate_gains(g, psmc::PsmcLaw::saturated_pid, 1e-3));
  g.Gamma[1] = inf;  // property (iv)
  EXPECT_NO_THROW(psmc::validate_gains(g, psmc::PsmcLaw::discrete, 1e-3));
  EXPECT_NO_THROW(psmc::validate_gains(g, psmc::PsmcLaw::continuous));
  g.lambda[0] = 0.0;  // λ = 0 is fine for the discrete form
  g.K_D[2] = 0.0;     // so is K_D = 0 while K_A > 0
  EXPECT_NO_THROW(psmc::validate_gains(g, psmc::PsmcLaw::discrete, 1e-3));
  g.lambda.resize(0);  // the PID does not use λ
  EXPECT_NO_THROW(psmc::validate_gains(g, psmc::PsmcLaw::saturated_pid, 1e-3));
}

TEST(PsmcLawValidation, RejectsBadGains) {
  const double T = 1e-3;
  const double nan = std::nan("");
  auto discrete = [T](psmc::PsmcGains g) { return [g, T] { psmc::validate_gains(g, psmc::PsmcLaw::discrete, T); }; };
  auto continuous = [](psmc::PsmcGains g) { return [g] { psmc::validate_gains(g, psmc::PsmcLaw::continuous); }; };
  auto pid = [T](psmc::PsmcGains g) { return [g, T] { psmc::validate_gains(g, psmc::PsmcLaw::saturated_pid, T); }; };
  psmc::PsmcGains g;
  // K_A = 0: K_D = K_P = K_I = 0 on one joint.
  g = valid_gains(); g.K_P[1] = 0.0; g.K_I[1] = 0.0; g.K_D[1] = 0.0;
  expect_input_error(discrete(g), "K_A");
  // Γ ≤ 0 and NaN.
  g = valid_gains(); g.Gamma[0] = 0.0;
  expect_input_error(discrete(g), "Gamma");
  expect_input_error(continuous(g), "Gamma");
  expect_input_error(pid(g), "Gamma");
  g = valid_gains(); g.Gamma[2] = -1.0;
  expect_input_error(discrete(g), "Gamma");
  g = valid_gains(); g.Gamma[2] = nan;
  expect_input_error(discrete(g), "Gamma");
  g = valid_gains(); g.Gamma[2] = -inf;
  expect_input_error(discrete(g), "Gamma");
  // Negative or non-finite gains.
  g = valid_gains(); g.K_P[0] = -1.0;
  expect_input_error(discrete(g), "K_P");
  g = valid_gains(); g.K_P[0] = nan;
  expect_input_error(discrete(g), "K_P");
  expect_input_error(pid(g), "K_P");
  g = valid_gains(); g.K_I[1] = -0.5;
  expect_input_error(discrete(g), "K_I");
  g = valid_gains(); g.K_I[1] = inf;
  expect_input_error(continuous(g), "K_I");
  g = valid_gains(); g.K_D[2] = -2.0;
  expect_input_error(discrete(g), "K_D");
  g = valid_gains(); g.lambda[0] = -0.1;
  expect_input_error(discrete(g), "lambda");
  g = valid_gains(); g.lambda[0] = nan;
  expect_input_error(discrete(g), "lambda");
  // Size mismatch and no joints.
  g = valid_gains(); g.K_D.resize(2);
  expect_input_error(discrete(g), "K_D");
  g = valid_gains(); g.lambda.resize(4);
  expect_input_error(discrete(g), "lambda");
  expect_input_error(continuous(g), "lambda");
  g = valid_gains(); g.Gamma.resize(1);
  expect_input_error(pid(g), "Gamma");
  expect_input_error(discrete(psmc::PsmcGains{}), "K_P");
  // The continuous form needs λ > 0 and K_D > 0.
  g = valid_gains(); g.lambda[1] = 0.0;
  expect_input_error(continuous(g), "lambda");
  g = valid_gains(); g.K_D[1] = 0.0;
  expect_input_error(continuous(g), "K_D");
}

TEST(PsmcLawValidation, RejectsBadSampleTime) {
  const psmc::PsmcGains g = valid_gains();
  for (const double T : {0.0, -1e-3, std::nan(""), inf}) {
    expect_input_error([&] { psmc::validate_gains(g, psmc::PsmcLaw::discrete, T); }, "T");
    expect_input_error([&] { psmc::validate_gains(g, psmc::PsmcLaw::saturated_pid, T); }, "T");
  }
}

TEST(PsmcLawValidation, StepsRejectWrongSizesWithoutTouchingTheirOutputs) {
  const psmc::PsmcGains g = valid_gains();
  psmc::DiscretePsmcState st;
  st.reset(3);
  st.a1.setConstant(7.0);
  psmc::DiscretePsmcOutput out;
  out.resize(3);
  out.tau_c.setConstant(5.0);
  const VectorXd v3 = VectorXd::Constant(3, 0.1), v2 = VectorXd::Constant(2, 0.1);
  // a wrong size is reported (false), never thrown: the laws run inside noexcept updates
  EXPECT_FALSE(psmc::discrete_psmc_step(g, 1e-3, v2, v3, st, out));
  EXPECT_EQ(st.a1, VectorXd::Constant(3, 7.0));
  EXPECT_EQ(out.tau_c, VectorXd::Constant(3, 5.0));
  psmc::DiscretePsmcOutput small;
  small.resize(2);
  EXPECT_FALSE(psmc::discrete_psmc_step(g, 1e-3, v3, v3, st, small));
  EXPECT_EQ(st.a1, VectorXd::Constant(3, 7.0));
  VectorXd tau = VectorXd::Constant(3, 5.0), dda = VectorXd::Constant(2, 5.0);
  EXPECT_FALSE(psmc::continuous_psmc(g, v3, v3, v3, tau, dda));
  EXPECT_EQ(tau, VectorXd::Constant(3, 5.0));
  psmc::PdState pd;
  pd.reset(2);
  EXPECT_FALSE(psmc::saturated_pid_step(g, 1e-3, v3, v3, pd, tau));
  EXPECT_EQ(tau, VectorXd::Constant(3, 5.0));
  // and the same calls with matching sizes succeed
  EXPECT_TRUE(psmc::discrete_psmc_step(g, 1e-3, v3, v3, st, out));
  pd.reset(3);
  EXPECT_TRUE(psmc::saturated_pid_step(g, 1e-3, v3, v3, pd, tau));
  dda.resize(3);
  EXPECT_TRUE(psmc::continuous_psmc(g, v3, v3, v3, tau, dda));
}

// ---------------------------------------------------------------------------------------------
// No allocation per sample (EIGEN_RUNTIME_NO_MALLOC; Eigen checks it with eigen_assert, so the
// check is only live in builds without NDEBUG).

#ifdef NDEBUG
TEST(PsmcLawNoAlloc, PerSampleCallsDoNotAllocate) {
  GTEST_SKIP() << "Eigen's EIGEN_RUNTIME_NO_MALLOC check uses eigen_assert, inactive with NDEBUG";
}
#else
TEST(PsmcLawNoAllocDeathTest, CheckerIsLive) {
#ifndef EIGEN_RUNTIME_NO_MALLOC
  GTEST_SKIP() << "compiled without EIGEN_RUNTIME_NO_MALLOC";
#else
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        VectorXd v(100);
        v.setZero();
        std::printf("%g\n", v.sum());
      },
      "");
#endif
}

TEST(PsmcLawNoAlloc, PerSampleCallsDoNotAllocate) {
  Rng r(99);
  const psmc::PsmcGains g = random_gains(r, kJoints, true);
  const double T = 1e-3;
  psmc::validate_gains(g, psmc::PsmcLaw::discrete, T);
  psmc::DiscretePsmcState st;
  st.reset(kJoints);
  psmc::DiscretePsmcOutput out;
  out.resize(kJoints);
  psmc::PdState pd;
  pd.reset(kJoints);
  VectorXd sigma = VectorXd::Constant(kJoints, 0.3), qbar = VectorXd::Zero(kJoints);
  VectorXd a = VectorXd::Zero(kJoints), da = VectorXd::Zero(kJoints);
  VectorXd tau(kJoints), dda(kJoints);
  Eigen::MatrixXd log(kJoints, 10);  // a column of a preallocated log, as a Ref target
  Eigen::internal::set_is_malloc_allowed(false);
  for (int n = 0; n < 1000; ++n) {
    sigma *= 0.999;
    psmc::discrete_psmc_step(g, T, sigma, qbar, st, out);
    psmc::continuous_psmc(g, sigma, a, da, tau, dda);
    psmc::continuous_psmc(g, sigma.head(kJoints), a, da, log.col(n % 10), dda);
    psmc::saturated_pid_step(g, T, sigma, da, pd, tau);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(out.tau_c.allFinite());
  EXPECT_TRUE(tau.allFinite());
}
#endif

}  // namespace
