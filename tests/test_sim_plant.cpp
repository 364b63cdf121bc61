// Plant integrators (docs/simulator.md): RK4 order on a linear SEA with a known exact solution,
// dopri5 accuracy and the zero-order hold, energy conservation and dissipation, no allocation.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "tolerances.hpp"
#include "test_models.hpp"

namespace {

using namespace psmc;


// [A b; 0 0] (5×5) of the linear SEA with the input τ as a fifth, constant state.
Eigen::MatrixXd linear_sea_matrix(const Model& m) {
  const double M = 0.05, K = m.K_t[0], D = m.D_t[0], B = m.B[0], Dm = m.D_m[0];
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(5, 5);
  A(0, 2) = 1;
  A(1, 3) = 1;
  A.row(2) << -K / M, K / M, -D / M, D / M, 0;
  A.row(3) << K / B, -K / B, D / B, -(D + Dm) / B, 1 / B;
  return A;
}

// Exact state after holding each τ of `taus` for T, from x0.
Eigen::VectorXd exact_zoh(const Model& m, const Eigen::VectorXd& x0, const std::vector<double>& taus, double T) {
  const Eigen::MatrixXd Phi = (linear_sea_matrix(m) * T).exp();
  Eigen::VectorXd y(5);
  y.head(4) = x0;
  for (double tau : taus) {
    y[4] = tau;
    y = Phi * y;
  }
  return y.head(4);
}

double rk4_error(const Model& m, int substeps, const std::vector<double>& taus, double T) {
  IntegratorOptions opt;
  opt.substeps = substeps;
  FlexibleJointPlant plant(m, opt);
  Eigen::VectorXd x(4);
  x << 0.1, 0.3, 0.0, -0.5;
  const Eigen::VectorXd exact = exact_zoh(m, x, taus, T);
  Eigen::VectorXd tau(1);
  for (std::size_t n = 0; n < taus.size(); ++n) {
    tau[0] = taus[n];
    plant.advance(static_cast<double>(n) * T, T, tau, x);
  }
  return (x - exact).cwiseAbs().maxCoeff();
}

std::vector<double> torque_sequence(int n) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(std::sin(0.7 * i) + 0.5 * ((i / 7) % 2));
  return t;
}

TEST(SimPlant, Rk4IsFourthOrderOnTheLinearSea) {
  const Model m = test::linear_sea();
  const auto taus = torque_sequence(50);  // 50 samples of T = 10 ms with τ_m switching
  const double T = 0.01;
  const double e4 = rk4_error(m, 4, taus, T), e8 = rk4_error(m, 8, taus, T), e16 = rk4_error(m, 16, taus, T);
  std::printf("RK4 max error: h=T/4 %.3e, T/8 %.3e, T/16 %.3e; ratios %.2f %.2f\n", e4, e8, e16, e4 / e8, e8 / e16);
  EXPECT_GT(e4 / e8, tol::rk4_order_ratio_min);
  EXPECT_LT(e4 / e8, tol::rk4_order_ratio_max);
  EXPECT_GT(e8 / e16, tol::rk4_order_ratio_min);
  EXPECT_LT(e8 / e16, tol::rk4_order_ratio_max);
}

TEST(SimPlant, Dopri5MatchesTheExactZeroOrderHold) {
  const Model m = test::linear_sea();
  const auto taus = torque_sequence(50);
  const double T = 0.01;
  IntegratorOptions opt;
  opt.method = Integrator::dopri5;
  opt.abs_tol = opt.rel_tol = 1e-12;
  FlexibleJointPlant plant(m, opt);
  Eigen::VectorXd x(4);
  x << 0.1, 0.3, 0.0, -0.5;
  const Eigen::VectorXd exact = exact_zoh(m, x, taus, T);
  Eigen::VectorXd tau(1);
  for (std::size_t n = 0; n < taus.size(); ++n) {
    tau[0] = taus[n];
    plant.advance(static_cast<double>(n) * T, T, tau, x);
  }
  EXPECT_LT((x - exact).cwiseAbs().maxCoeff(), tol::dopri5_vs_exact);
  // a torque held over the whole run instead of switching is far from it: the hold matters
  Eigen::VectorXd x2(4);
  x2 << 0.1, 0.3, 0.0, -0.5;
  const Eigen::VectorXd wrong = exact_zoh(m, x2, std::vector<double>(50, taus[0]), T);
  EXPECT_GT((wrong - exact).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(SimPlant, ExternalTorqueEntersTheLinkEquation) {
  const Model m = test::linear_sea();
  FlexibleJointPlant plant(m);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4), dx(4);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  plant.set_external_torque([](double t, const VecRef&, Eigen::Ref<Eigen::VectorXd> te) { te[0] = 2.0 + t; });
  plant.derivative(1.0, x, tau, dx);
  // M q̈ = τ_ext = 3 at rest
  EXPECT_NEAR(dx[2], 3.0 / 0.05, psmc::tol::closed_form);
  EXPECT_EQ(dx[3], 0.0);
}

// compact4 with its transmission and motor damping removed or kept, from a displaced state.
Model compact4(bool damped) {
  Model m = io::load_default_robot();
  if (!damped) {
    m.D_t.setZero();
    m.D_m.setZero();
  }
  return m;
}

Eigen::VectorXd displaced_state() {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(16);
  x.head(4) << 0.6, 0.3, -0.4, 0.9;
  x.segment(4, 4) = x.head(4).array() + Eigen::Array4d(0.05, -0.03, 0.04, 0.02);
  x.segment(8, 4) << 0.5, -0.2, 0.3, 0.1;
  return x;
}

double energy_drift(const Model& m, const IntegratorOptions& opt, double T, int samples) {
  FlexibleJointPlant plant(m, opt);
  Data data(m);
  Eigen::VectorXd x = displaced_state();
  const double E0 = flexible_joint_energy(m, data, x);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(4);
  for (int n = 0; n < samples; ++n) plant.advance(n * T, T, tau, x);
  return std::abs(flexible_joint_energy(m, data, x) - E0) / std::abs(E0);
}

TEST(SimPlant, PassiveRunConservesEnergyToTheIntegratorsOrder) {
  const Model m = compact4(false);
  IntegratorOptions opt;
  // 1 s in samples of 1 ms, RK4 with 1, 2, 4 sub-steps: the drift falls by ~16 per halving
  opt.substeps = 1;
  const double d1 = energy_drift(m, opt, 1e-3, 1000);
  opt.substeps = 2;
  const double d2 = energy_drift(m, opt, 1e-3, 1000);
  opt.substeps = 4;
  const double d4 = energy_drift(m, opt, 1e-3, 1000);
  std::printf("passive energy drift (relative) over 1 s: h=1ms %.3e, 0.5ms %.3e, 0.25ms %.3e\n", d1, d2, d4);
  // at least 4th order; on this nearly oscillatory system RK4's energy error per unit time is
  // O(h^5) (|R(iωh)|² = 1 − (ωh)⁶/72 per step), so the ratio is close to 32
  EXPECT_GT(d1 / d2, tol::rk4_order_ratio_min);
  EXPECT_LT(d1 / d2, tol::rk4_energy_ratio_max);
  EXPECT_GT(d2 / d4, tol::rk4_order_ratio_min);
  EXPECT_LT(d2 / d4, tol::rk4_energy_ratio_max);
  opt.method = Integrator::dopri5;
  opt.abs_tol = opt.rel_tol = 1e-12;
  EXPECT_LT(energy_drift(m, opt, 1e-3, 1000), tol::energy_rel_dopri5);
}

TEST(SimPlant, DampedPassiveEnergyDecreasesMonotonically) {
  const Model m = compact4(true);
  FlexibleJointPlant plant(m);
  Data data(m);
  Eigen::VectorXd x = displaced_state();
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(4);
  const double E0 = flexible_joint_energy(m, data, x);
  double E = E0;
  for (int n = 0; n < 2000; ++n) {
    plant.advance(n * 1e-3, 1e-3, tau, x);
    const double En = flexible_joint_energy(m, data, x);
    ASSERT_LE(En, E + tol::energy_monotone_slack * std::abs(E0)) << "sample " << n;
    E = En;
  }
  EXPECT_LT(E, E0 - 1e-3 * std::abs(E0));  // and it really dissipates
}

TEST(SimPlant, Rk4SampleDoesNotAllocate) {
  const Model m = io::load_default_robot();
  FlexibleJointPlant plant(m);
  Eigen::VectorXd x = displaced_state();
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(4, 0.3);
  plant.advance(0.0, 1e-3, tau, x);
  Eigen::internal::set_is_malloc_allowed(false);
  for (int n = 1; n < 10; ++n) plant.advance(n * 1e-3, 1e-3, tau, x);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(x.allFinite());
}

}  // namespace
