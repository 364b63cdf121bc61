// Stability analysis of the sampled loop (docs/stability.md, docs/method.md §7): the finite-difference
// linearisation against a hand-derived linear loop, and the B3 = B4 = 0.3 arm at 1 ms / 0.5 ms
// against the simulation.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>
#include <unsupported/Eigen/MatrixFunctions>

#include "psmc/control/lq_design.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/loop_guard.hpp"
#include "test_models.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;

ControllerParams pid_params(const Model& m) {
  ControllerParams p;
  p.Gamma = m.Gamma;
  p.lambda = Eigen::VectorXd::Constant(m.k, 0.1);
  p.K_P = p.K_I = p.K_D = p.D_a = Eigen::VectorXd::Zero(m.k);
  p.kind = ControllerParams::Kind::pd;
  p.K_P.setConstant(40.0);
  p.K_D.setConstant(4.0);
  p.K_I.setConstant(30.0);
  p.D_a.setConstant(1.5);
  p.T = 2e-3;
  return p;
}

// Hand derivation for the PID + torque loop on the linear link, state w = [q, θ, q̇, θ̇, a, ȧ, τ̃_I, ∫e]
// (the controller's layout), q_d = 0. Rows are linear functionals of w.
struct LinearLoop {
  Eigen::Matrix<double, 1, 8> e, de, I_n, tau_c, tau_t, tauI_n, tau_m, phi, dphi;
  Eigen::Matrix4d A;
  Eigen::Vector4d b;
};

LinearLoop derive(const Model& m, const ControllerParams& p, bool discrete) {
  const double M = 0.05, K = m.K_t[0], D = m.D_t[0], B = m.B[0], Dm = m.D_m[0], T = p.T;
  const LqDesign lq = design_lq(m.K_t, m.D_t, m.B, p.lq);
  LinearLoop L;
  auto unit = [](int i) {
    Eigen::Matrix<double, 1, 8> r = Eigen::Matrix<double, 1, 8>::Zero();
    r[i] = 1.0;
    return r;
  };
  // q̄ = θ, q̄̇ = θ̇ (g = 0): e = −θ, ė = −θ̇
  L.e = -unit(1);
  L.de = -unit(3);
  // ∫e: I_n = I_{n−1} + T e_n (backward Euler) or the state itself (continuous)
  L.I_n = discrete ? unit(7) + T * L.e : unit(7);
  L.tau_c = p.K_P[0] * L.e + p.K_D[0] * L.de + p.K_I[0] * L.I_n;
  L.phi = unit(1) - unit(0);
  L.dphi = unit(3) - unit(2);
  L.tau_t = K * L.phi + D * L.dphi;
  // τ̃_I(n) = τ̃_I(n−1) + T (τ_r − τ_t), τ_r = τ_c (g = 0); continuous: the state
  L.tauI_n = discrete ? unit(6) + T * (L.tau_c - L.tau_t) : unit(6);
  // eq. (31) with g = 0
  L.tau_m = L.tau_c + (Dm - p.D_a[0]) * unit(3) - B * lq.K_tauI[0] * L.tauI_n + (B / M) * L.tau_t -
            B * lq.K_phi[0] * L.phi - B * lq.K_dphi[0] * L.dphi;
  // plant ẋ = A x + b τ_m
  L.A << 0, 0, 1, 0, 0, 0, 0, 1, -K / M, K / M, -D / M, D / M, K / B, -K / B, D / B, -(D + Dm) / B;
  L.b << 0, 0, 0, 1 / B;
  return L;
}

// Φ of the hand-derived loop with the exact zero-order hold: [Ad Bd] from exp([[A, b], [0, 0]] T).
Eigen::MatrixXd closed_form_sampled(const Model& m, const ControllerParams& p) {
  const LinearLoop L = derive(m, p, true);
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(5, 5);
  aug.topLeftCorner(4, 4) = L.A;
  aug.topRightCorner(4, 1) = L.b;
  const Eigen::MatrixXd E = (aug * p.T).exp();
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(8, 8);
  Phi.topLeftCorner(4, 8) = E.topRightCorner(4, 1) * L.tau_m;
  Phi.topLeftCorner(4, 4) += E.topLeftCorner(4, 4);
  Phi(4, 4) = 1.0;  // a, ȧ are not used by PD: carried unchanged
  Phi(5, 5) = 1.0;
  Phi.row(6) = L.tauI_n;
  Phi.row(7) = L.I_n;
  return Phi;
}

Eigen::MatrixXd closed_form_continuous(const Model& m, const ControllerParams& p) {
  const LinearLoop L = derive(m, p, false);
  Eigen::MatrixXd Ac = Eigen::MatrixXd::Zero(8, 8);
  Ac.topLeftCorner(4, 8) = L.b * L.tau_m;
  Ac.topLeftCorner(4, 4) += L.A;
  Ac.row(6) = L.tau_c - L.tau_t;  // d τ̃_I/dt = τ_r − τ_t
  Ac.row(7) = L.e;                // d ∫e/dt = e
  return Ac;
}

// Sorted eigenvalues (real, then imaginary part) of A restricted to the given indices.
std::vector<std::complex<double>> spectrum(const Eigen::MatrixXd& A, const std::vector<int>& idx) {
  Eigen::MatrixXd R(idx.size(), idx.size());
  for (std::size_t i = 0; i < idx.size(); ++i)
    for (std::size_t j = 0; j < idx.size(); ++j) R(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = A(idx[i], idx[j]);
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(R).eigenvalues();
  std::vector<std::complex<double>> v(ev.data(), ev.data() + ev.size());
  std::sort(v.begin(), v.end(), [](auto a, auto b) { return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag(); });
  return v;
}

// Modes (one per conjugate pair) back to the full list of eigenvalues, sorted as spectrum().
std::vector<std::complex<double>> expand(const std::vector<Mode>& modes) {
  std::vector<std::complex<double>> v;
  for (const Mode& m : modes) {
    v.push_back(m.z);
    if (m.z.imag() != 0.0) v.push_back(std::conj(m.z));
  }
  std::sort(v.begin(), v.end(), [](auto a, auto b) { return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag(); });
  return v;
}

// The eigenvalues-only spectral radius is the modes' largest |z| to the last bit (the gain design
// decides with one and blames with the other), and ρ of a diagonal matrix is its largest entry.
TEST(Stability, SpectralRadiusAloneEqualsTheLargestModeMagnitude) {
  std::srand(7);
  for (int n : {1, 2, 5, 16, 40}) {
    const Eigen::MatrixXd A = Eigen::MatrixXd::Random(n, n) * 0.4;
    std::vector<std::string> names(static_cast<std::size_t>(n), "x");
    double rho = 0.0;
    for (const Mode& m : sampled_modes(A, 1e-3, names)) rho = std::max(rho, m.magnitude);
    EXPECT_EQ(sampled_spectral_radius(A), rho) << n;
  }
  EXPECT_EQ(sampled_spectral_radius(Eigen::Vector3d(0.5, -0.9, 0.2).asDiagonal().toDenseMatrix()), 0.9);
  EXPECT_EQ(sampled_spectral_radius(Eigen::MatrixXd(0, 0)), 0.0);
}

TEST(Stability, SampledJacobianMatchesTheHandDerivedLinearLoop) {
  const Model m = test::linear_sea();
  const ControllerParams p = pid_params(m);
  SimOptions sim;
  sim.plant.integrator.substeps = 50;  // RK4 close to the exact ZOH of the closed form
  const StabilityReport rep = analyze_stability(m, p, ReferenceTrajectory::zero(1), sim, Eigen::VectorXd::Zero(4));
  const Eigen::MatrixXd Phi = closed_form_sampled(m, p);
  ASSERT_EQ(rep.sampled.jacobian.rows(), 8);
  EXPECT_LT((rep.sampled.jacobian - Phi).cwiseAbs().maxCoeff(), psmc::tol::sampled_jacobian_fd) << rep.sampled.jacobian << "\n\n" << Phi;
  // a and ȧ (unused by PD) split off with eigenvalue 1; ∫e is kept (K_I > 0)
  ASSERT_EQ(rep.sampled.decoupled.size(), 2u);
  for (const DecoupledState& d : rep.sampled.decoupled) EXPECT_NEAR(d.eigenvalue, 1.0, psmc::tol::decoupled_eigenvalue) << d.name;
  const auto want = spectrum(Phi, {0, 1, 2, 3, 6, 7});
  const auto got = expand(rep.sampled.modes);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_LT(std::abs(got[i] - want[i]), psmc::tol::sampled_eigenvalue_fd) << i;
  double rho = 0;
  for (auto z : want) rho = std::max(rho, std::abs(z));
  EXPECT_NEAR(rep.sampled.spectral_radius, rho, psmc::tol::sampled_eigenvalue_fd);
  // s = ln(z)/T of the slowest mode
  const Mode& slow = rep.sampled.modes.front();
  EXPECT_LT(std::abs(slow.s - std::log(slow.z) / p.T), psmc::tol::mode_from_eigenvalue);
}

TEST(Stability, ContinuousJacobianMatchesTheHandDerivedLinearLoop) {
  const Model m = test::linear_sea();
  const ControllerParams p = pid_params(m);
  const StabilityReport rep = analyze_stability(m, p, ReferenceTrajectory::zero(1), SimOptions{}, Eigen::VectorXd::Zero(4));
  ASSERT_TRUE(rep.continuous.available) << rep.continuous.unavailable_reason;
  const Eigen::MatrixXd Ac = closed_form_continuous(m, p);
  // the continuous field has no integrator error: only the FD error
  EXPECT_LT((rep.continuous.jacobian - Ac).cwiseAbs().maxCoeff(), psmc::tol::continuous_jacobian_fd * Ac.cwiseAbs().maxCoeff());
  const auto want = spectrum(Ac, {0, 1, 2, 3, 6, 7});
  const auto got = expand(rep.continuous.modes);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_LT(std::abs(got[i] - want[i]), psmc::tol::continuous_spectrum_rel * std::abs(want[i]) + psmc::tol::continuous_spectrum_abs) << i;
  // the sampled loop at a short period approaches the continuous one: z ≈ e^{sT}
  EXPECT_LT(std::abs(rep.continuous.max_real_part - rep.sampled.modes.front().s.real()), psmc::tol::sampled_vs_continuous_rate * std::abs(rep.continuous.max_real_part));
}

TEST(Stability, JacobianIsIndependentOfTheStep) {
  const Scenario sc = io::load_scenario(std::string(PSMC_SOURCE_DIR) + "/scenarios/stability_B0.3_T1ms.yaml");
  StabilityOptions a, b;
  a.step = 1e-5;
  b.step = 1e-7;
  const StabilityReport ra = analyze_scenario(sc, a), rb = analyze_scenario(sc, b);
  EXPECT_LT((ra.sampled.jacobian - rb.sampled.jacobian).cwiseAbs().maxCoeff(), psmc::tol::jacobian_step_independence * ra.sampled.jacobian.cwiseAbs().maxCoeff());
  EXPECT_NEAR(ra.sampled.spectral_radius, rb.sampled.spectral_radius, psmc::tol::spectral_radius_step_independence);
}

// Largest |q̇| over joints 3, 4 in the samples with t in [t0, t1).
double envelope(const ScenarioResult& r, double t0, double t1) {
  const SampleTrace& tr = r.sim.trace;
  double v = 0;
  for (long n = 0; n < tr.samples(); ++n) {
    const double t = static_cast<double>(n) * tr.T;
    if (t >= t0 && t < t1) v = std::max({v, std::abs(tr.dq(n, 2)), std::abs(tr.dq(n, 3))});
  }
  return v;
}

TEST(Stability, DefaultArmAtOneMillisecondIsStable) {
  const Model model = io::load_default_robot();
  const Scenario sc = default_scenario(model, "default", 1.0);
  const StabilityReport rep = analyze_scenario(sc);
  std::printf("compact4 (B3 = B4 = 0.1), T = 1 ms: rho = %.6f, slowest |z| mode s = %.4g%+.4gi (%s); continuous max Re s = %.4g\n",
              rep.sampled.spectral_radius, rep.sampled.modes.front().s.real(), rep.sampled.modes.front().s.imag(),
              rep.sampled.modes.front().dominant_state.c_str(), rep.continuous.max_real_part);
  EXPECT_LT(rep.sampled.equilibrium_residual, psmc::tol::equilibrium_residual);
  EXPECT_LT(rep.sampled.spectral_radius, 1.0);
  EXPECT_TRUE(rep.sampled.stable);
  EXPECT_TRUE(rep.continuous.stable);
  // Tomei has no controller state: the analysis still runs
  Scenario tomei = sc;
  tomei.controller.kind = ControllerParams::Kind::tomei;
  const StabilityReport rt = analyze_scenario(tomei);
  EXPECT_EQ(rt.sampled.jacobian.rows(), 16);
  EXPECT_TRUE(std::isfinite(rt.sampled.spectral_radius));
}

TEST(Stability, HeavyElbowMotorsAtOneMillisecondAreUnstableAndTheSimulationGrows) {
  const Scenario sc = io::load_scenario(std::string(PSMC_SOURCE_DIR) + "/scenarios/stability_B0.3_T1ms.yaml");
  ASSERT_DOUBLE_EQ(sc.model.B[2], 0.3);
  ASSERT_DOUBLE_EQ(sc.controller.T, 1e-3);
  const StabilityReport rep = analyze_scenario(sc);
  const Mode& top = rep.sampled.modes.front();
  std::printf("B3 = B4 = 0.3, T = 1 ms: rho = %.6f, mode |z| = %.6f, s = %.4g%+.4gi, zeta = %.4g (%s); continuous max Re s = %.4g\n",
              rep.sampled.spectral_radius, top.magnitude, top.s.real(), top.s.imag(), top.damping_ratio,
              top.dominant_state.c_str(), rep.continuous.max_real_part);
  EXPECT_GT(rep.sampled.spectral_radius, 1.0);
  EXPECT_FALSE(rep.sampled.stable);
  EXPECT_TRUE(rep.continuous.available);
  EXPECT_LT(rep.continuous.max_real_part, 0.0);
  EXPECT_TRUE(rep.continuous.stable);
  // the simulation: the joint-3/4 oscillation grows between 1 s and 3 s, then the run blows up
  const ScenarioResult run = run_scenario(sc);
  const double e1 = envelope(run, 1.0, 2.0), e2 = envelope(run, 2.0, 3.0), peak = envelope(run, 0.0, 6.0);
  std::printf("  simulation: |dq3,4| envelope %.4g (1-2 s), %.4g (2-3 s), peak %.4g, faults 0x%x\n", e1, e2, peak, run.sim.faults);
  EXPECT_GT(e2, e1);
  // it faults, blows up, or grows into the motors' torque limits (a saturated limit cycle)
  long saturated = 0;
  for (const JointMetrics& j : run.metrics.joints) saturated += j.saturated_samples;
  EXPECT_TRUE(run.sim.faults != 0 || peak > 20.0 || saturated > 100) << saturated;
  // the default arm (B3 = B4 = 0.1) on the same run stays quiet
  Scenario ok = sc;
  ok.model = io::load_default_robot();
  const ScenarioResult good = run_scenario(ok);
  EXPECT_EQ(good.sim.faults, 0u);
  EXPECT_LT(envelope(good, 5.0, 6.0), 1e-2 * peak);
}

TEST(Stability, HeavyElbowMotorsAtHalfAMillisecondAreStableAndTheSimulationSettles) {
  const Scenario sc = io::load_scenario(std::string(PSMC_SOURCE_DIR) + "/scenarios/stability_B0.3_T0.5ms.yaml");
  ASSERT_DOUBLE_EQ(sc.model.B[3], 0.3);
  ASSERT_DOUBLE_EQ(sc.controller.T, 5e-4);
  const StabilityReport rep = analyze_scenario(sc);
  const Mode& top = rep.sampled.modes.front();
  std::printf("B3 = B4 = 0.3, T = 0.5 ms: rho = %.6f, s = %.4g%+.4gi, zeta = %.4g (%s); continuous max Re s = %.4g\n",
              rep.sampled.spectral_radius, top.s.real(), top.s.imag(), top.damping_ratio, top.dominant_state.c_str(),
              rep.continuous.max_real_part);
  EXPECT_LT(rep.sampled.spectral_radius, 1.0);
  EXPECT_TRUE(rep.sampled.stable);
  EXPECT_TRUE(rep.continuous.stable);
  const ScenarioResult run = run_scenario(sc);
  const double early = envelope(run, 0.0, 1.0), late = envelope(run, 5.0, 6.0);
  std::printf("  simulation: |dq3,4| envelope %.4g (0-1 s), %.4g (5-6 s), faults 0x%x\n", early, late, run.sim.faults);
  EXPECT_EQ(run.sim.faults, 0u);
  EXPECT_LT(late, 1e-2 * early);
}

}  // namespace
