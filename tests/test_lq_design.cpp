// LQ design of the torque loop (docs/method.md §5, paper eq. 22–30): Riccati residual, closed-loop
// spectrum, gains against an independent Hamiltonian-eigenvector solution, decoupling,
// closed forms and rejections.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "psmc/control/lq_design.hpp"
#include "psmc/errors.hpp"
#include "tolerances.hpp"

namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using psmc::DesignError;

// compact4 actuator values (docs/method.md §7).
VectorXd Kt4() { return (VectorXd(4) << 188, 188, 103, 103).finished(); }
VectorXd Dt4() { return (VectorXd(4) << 2, 2, 1, 1).finished(); }
VectorXd B4() { return (VectorXd(4) << 0.6, 0.6, 0.1, 0.1).finished(); }

// Default Q = diag(1e3 I, 1e2 I, 10 I), R = I for k joints.
MatrixXd default_Q(int k) {
  VectorXd q(3 * k);
  for (int i = 0; i < k; ++i) {
    q(i) = 1e3;
    q(k + i) = 1e2;
    q(2 * k + i) = 10.0;
  }
  return q.asDiagonal();
}

// Ā [3k×3k] written element by element from docs/method.md §5 (independent of the library's blocks).
MatrixXd A_bar_by_hand(const VectorXd& K_t, const VectorXd& D_t, const VectorXd& B) {
  const int k = static_cast<int>(K_t.size());
  MatrixXd A = MatrixXd::Zero(3 * k, 3 * k);
  for (int j = 0; j < k; ++j) {
    const int phi = j, dphi = k + j, tauI = 2 * k + j;
    A(phi, dphi) = 1.0;                     // φ̇
    A(dphi, phi) = -K_t(j) / B(j);          // −Ǩ φ
    A(dphi, dphi) = -D_t(j) / B(j);         // −Ď φ̇
    A(tauI, phi) = -K_t(j);                 // −K_t φ
    A(tauI, dphi) = -D_t(j);                // −D_t φ̇
  }
  return A;
}

// Independent CARE solution: stable invariant subspace of H = [[A, −G R⁻¹Gᵀ], [−Q, −Aᵀ]]
// from Eigen's (complex) eigenvectors, P = Re(X₂ X₁⁻¹).
MatrixXd hamiltonian_P(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R) {
  const Eigen::Index n = A.rows();
  MatrixXd H(2 * n, 2 * n);
  H << A, -G * R.llt().solve(G.transpose()), -Q, -A.transpose();
  const Eigen::EigenSolver<MatrixXd> es(H);
  MatrixXcd X(2 * n, n);
  Eigen::Index c = 0;
  for (Eigen::Index i = 0; i < 2 * n; ++i)
    if (es.eigenvalues()(i).real() < 0.0 && c < n) X.col(c++) = es.eigenvectors().col(i);
  EXPECT_EQ(c, n) << "Hamiltonian has no n-dimensional stable subspace";
  const MatrixXcd X1 = X.topRows(n), X2 = X.bottomRows(n);
  // P = X₂ X₁⁻¹ ⇔ X₁ᵀ Pᵀ = X₂ᵀ.
  const MatrixXcd P = X1.transpose().partialPivLu().solve(X2.transpose()).transpose();
  return P.real();
}

double rel(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / std::max(1.0, b.norm()); }

// Scaled CARE residual written out here: ‖Res‖_F / (‖Q‖_F + 2‖AᵀP‖_F + ‖P G R⁻¹ Gᵀ P‖_F) with
// Res = AᵀP + PA + Q − P G R⁻¹ Gᵀ P.
double scaled_residual(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R,
                       const MatrixXd& P) {
  const MatrixXd AtP = A.transpose() * P;
  const MatrixXd quad = P * G * R.inverse() * G.transpose() * P;
  return (AtP + AtP.transpose() + Q - quad).norm() / (Q.norm() + 2.0 * AtP.norm() + quad.norm());
}

// Independent refinement of a CARE solution: Newton steps A_clᵀΔ + ΔA_cl = −Res(P), solved
// here as the n²×n² Kronecker system (I ⊗ A_clᵀ + A_clᵀ ⊗ I) vec Δ = −vec Res (small n only).
MatrixXd newton_refined(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R, MatrixXd P,
                        int steps) {
  const Eigen::Index n = A.rows();
  const MatrixXd S = G * R.inverse() * G.transpose();
  for (int s = 0; s < steps; ++s) {
    const MatrixXd res = A.transpose() * P + P * A + Q - P * S * P;
    const MatrixXd At = (A - S * P).transpose();
    MatrixXd L = MatrixXd::Zero(n * n, n * n);
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index k = 0; k < n; ++k) {
          L(j * n + i, j * n + k) += At(i, k);  // I ⊗ A_clᵀ
          L(j * n + i, k * n + i) += At(j, k);  // A_clᵀ ⊗ I
        }
    const Eigen::VectorXd dv = L.partialPivLu().solve(-Eigen::Map<const Eigen::VectorXd>(res.data(), n * n));
    P += Eigen::Map<const MatrixXd>(dv.data(), n, n);
    P = 0.5 * (P + P.transpose());
  }
  return P;
}

// Runs f, expects a DesignError whose message contains `needle`.
template <class F>
void expect_design_error(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no DesignError thrown (expected one mentioning \"" << needle << "\")";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message \"" << e.what() << "\" does not contain \"" << needle << "\"";
  }
}

TEST(LqDesign, Compact4DefaultsResidualAndPositiveDefiniteP) {
  const psmc::LqDesign d = psmc::design_lq(Kt4(), Dt4(), B4());
  ASSERT_EQ(d.P.rows(), 12);
  ASSERT_EQ(d.K.rows(), 4);
  ASSERT_EQ(d.K.cols(), 12);
  EXPECT_LE(d.residual, psmc::tol::riccati_rel);
  // Residual recomputed here from the definition.
  const MatrixXd Am = d.A_bar + d.mu * MatrixXd::Identity(12, 12);
  const MatrixXd res = Am.transpose() * d.P + d.P * Am + default_Q(4) -
                       d.P * d.F_bar * d.F_bar.transpose() * d.P;
  EXPECT_LE(res.norm() / default_Q(4).norm(), psmc::tol::riccati_rel);
  EXPECT_LE((d.P - d.P.transpose()).norm(), psmc::tol::symmetric * d.P.norm());
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(d.P);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  EXPECT_DOUBLE_EQ(d.mu, 1.0);
  // Ā and F̄ as written in docs/method.md §5.
  EXPECT_EQ(d.A_bar, A_bar_by_hand(Kt4(), Dt4(), B4()));
  MatrixXd F = MatrixXd::Zero(12, 4);
  F.block(4, 0, 4, 4).setIdentity();
  EXPECT_EQ(d.F_bar, F);
  // Report for the log.
  std::cout << "residual " << d.residual << "\nK_phi  " << d.K_phi.transpose() << "\nK_dphi "
            << d.K_dphi.transpose() << "\nK_tauI " << d.K_tauI.transpose() << "\neigenvalues\n"
            << d.eigenvalues << "\n";
}

class LqDegreeOfStability : public ::testing::TestWithParam<double> {};

TEST_P(LqDegreeOfStability, EveryClosedLoopEigenvalueBeyondMinusMu) {
  const double mu = GetParam();
  const psmc::LqDesign d = psmc::design_lq(Kt4(), Dt4(), B4(), default_Q(4), MatrixXd::Identity(4, 4), mu);
  EXPECT_LE(d.residual, psmc::tol::riccati_rel);
  ASSERT_EQ(d.eigenvalues.size(), 12);
  for (Eigen::Index i = 0; i < d.eigenvalues.size(); ++i) EXPECT_LT(d.eigenvalues(i).real(), -mu) << i;
  // The reported spectrum is the one of Ā − F̄K (compare sorted real parts and |λ|).
  VectorXcd ev = Eigen::EigenSolver<MatrixXd>(d.A_bar - d.F_bar * d.K, false).eigenvalues();
  std::vector<double> a, b;
  for (Eigen::Index i = 0; i < 12; ++i) {
    a.push_back(ev(i).real() * 1e3 + std::abs(ev(i).imag()));
    b.push_back(d.eigenvalues(i).real() * 1e3 + std::abs(d.eigenvalues(i).imag()));
  }
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], psmc::tol::lq_spectrum_rel * std::abs(a[i]) + psmc::tol::lq_spectrum_abs);
}

TEST_P(LqDegreeOfStability, GainsMatchHamiltonianEigenvectors) {
  const double mu = GetParam();
  const MatrixXd Q = default_Q(4);
  const MatrixXd R = MatrixXd::Identity(4, 4);
  const psmc::LqDesign d = psmc::design_lq(Kt4(), Dt4(), B4(), Q, R, mu);
  // Independent model and solution.
  const MatrixXd A = A_bar_by_hand(Kt4(), Dt4(), B4()) + mu * MatrixXd::Identity(12, 12);
  MatrixXd G = MatrixXd::Zero(12, 4);
  G.block(4, 0, 4, 4).setIdentity();
  const MatrixXd P_ref = hamiltonian_P(A, G, Q, R);
  const MatrixXd K_ref = R.llt().solve(G.transpose() * P_ref);
  EXPECT_LE(rel(d.P, P_ref), psmc::tol::lq_gain_rel);
  EXPECT_LE(rel(d.K, K_ref), psmc::tol::lq_gain_rel);
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(d.K_phi(j), K_ref(j, j), psmc::tol::lq_gain_rel * K_ref.norm());
    EXPECT_NEAR(d.K_dphi(j), K_ref(j, 4 + j), psmc::tol::lq_gain_rel * K_ref.norm());
    EXPECT_NEAR(d.K_tauI(j), K_ref(j, 8 + j), psmc::tol::lq_gain_rel * K_ref.norm());
  }
}

INSTANTIATE_TEST_SUITE_P(Mu, LqDegreeOfStability, ::testing::Values(0.0, 1.0, 5.0));

TEST(LqDesign, GainBlocksAreDiagonalForDecoupledJoints) {
  const psmc::LqDesign d = psmc::design_lq(Kt4(), Dt4(), B4());
  EXPECT_LE(d.max_off_diagonal, psmc::tol::lq_decoupling * d.K.norm());
  // Recomputed here: zero the three block diagonals, the rest must vanish.
  MatrixXd off = d.K;
  for (int j = 0; j < 4; ++j) off(j, j) = off(j, 4 + j) = off(j, 8 + j) = 0.0;
  EXPECT_LE(off.cwiseAbs().maxCoeff(), psmc::tol::lq_decoupling * d.K.norm());
  EXPECT_NEAR(d.max_off_diagonal, off.cwiseAbs().maxCoeff(), psmc::tol::few_ulps * d.K.norm());
  // The joints with equal actuators get equal gains, different actuators different gains.
  EXPECT_NEAR(d.K_phi(0), d.K_phi(1), psmc::tol::lq_decoupling * std::abs(d.K_phi(0)));
  EXPECT_GT(std::abs(d.K_phi(0) - d.K_phi(2)), 1e-3 * std::abs(d.K_phi(0)));
}

TEST(LqDesign, ScalarJointDesignsMatchFullSystemDiagonals) {
  const psmc::LqDesign full = psmc::design_lq(Kt4(), Dt4(), B4());
  for (int j = 0; j < 4; ++j) {
    const VectorXd Kt = VectorXd::Constant(1, Kt4()(j));
    const VectorXd Dt = VectorXd::Constant(1, Dt4()(j));
    const VectorXd B = VectorXd::Constant(1, B4()(j));
    const psmc::LqDesign one = psmc::design_lq(Kt, Dt, B);
    ASSERT_EQ(one.K.cols(), 3);
    EXPECT_LE(one.residual, psmc::tol::riccati_rel);
    EXPECT_NEAR(one.K_phi(0), full.K_phi(j), psmc::tol::lq_gain_rel * std::abs(full.K_phi(j))) << j;
    EXPECT_NEAR(one.K_dphi(0), full.K_dphi(j), psmc::tol::lq_gain_rel * std::abs(full.K_dphi(j))) << j;
    EXPECT_NEAR(one.K_tauI(0), full.K_tauI(j), psmc::tol::lq_gain_rel * std::abs(full.K_tauI(j))) << j;
    EXPECT_DOUBLE_EQ(one.max_off_diagonal, 0.0);
  }
}

TEST(LqDesign, WeightsOverloadEqualsGeneralForm) {
  psmc::LqWeights w;
  w.q_phi = 50.0;
  w.q_dphi = 2.0;
  w.q_tauI = 7.0;
  w.r = 0.3;
  w.mu = 2.0;
  const psmc::LqDesign a = psmc::design_lq(Kt4(), Dt4(), B4(), w);
  VectorXd q(12);
  q << VectorXd::Constant(4, 50.0), VectorXd::Constant(4, 2.0), VectorXd::Constant(4, 7.0);
  const psmc::LqDesign b =
      psmc::design_lq(Kt4(), Dt4(), B4(), q.asDiagonal().toDenseMatrix(), 0.3 * MatrixXd::Identity(4, 4), 2.0);
  EXPECT_EQ(a.K, b.K);
  EXPECT_DOUBLE_EQ(a.mu, 2.0);
  for (Eigen::Index i = 0; i < 12; ++i) EXPECT_LT(a.eigenvalues(i).real(), -2.0);
}

TEST(SolveCare, ScalarClosedForm) {
  // a p² g²/r − 2 a p − q = 0 written as 2ap − p²g²/r + q = 0 → p = (a + √(a² + g²q/r)) r / g².
  struct Case { double a, g, q, r; };
  for (const Case c : {Case{0.7, 2.0, 3.0, 0.5}, Case{-4.0, 0.3, 10.0, 2.0}, Case{0.0, 1.0, 1.0, 1.0},
                       Case{25.0, 5.0, 1e-3, 1.0}}) {
    const psmc::CareSolution s = psmc::solve_care(MatrixXd::Constant(1, 1, c.a), MatrixXd::Constant(1, 1, c.g),
                                                  MatrixXd::Constant(1, 1, c.q), MatrixXd::Constant(1, 1, c.r));
    const double p = (c.a + std::sqrt(c.a * c.a + c.g * c.g * c.q / c.r)) * c.r / (c.g * c.g);
    EXPECT_NEAR(s.P(0, 0), p, psmc::tol::riccati_scalar * std::max(1.0, p)) << c.a;
    EXPECT_LE(s.residual, psmc::tol::riccati_rel);
  }
}

TEST(SolveCare, CoupledSystemMatchesHamiltonian) {
  // Coupled 5-state, 2-input system with full (non-diagonal) Q and R: checks argument order,
  // column-major storage and that both triangles of Q and R are read consistently.
  MatrixXd A(5, 5);
  A << 0.3, 1.0, -0.2, 0.0, 0.5,   //
      -1.0, 0.1, 0.4, 0.2, 0.0,    //
      0.0, 0.7, -0.5, 1.1, -0.3,   //
      0.2, 0.0, 0.3, 0.4, 0.9,     //
      -0.6, 0.1, 0.0, -0.8, -0.2;
  MatrixXd G(5, 2);
  G << 1.0, 0.0, 0.3, 0.5, 0.0, 1.0, -0.4, 0.2, 0.1, -0.7;
  MatrixXd C(3, 5);
  C << 1, 0.2, 0, 0, 0.5, 0, 1, -0.3, 0.4, 0, 0.1, 0, 0, 1, 1;
  const MatrixXd Q = C.transpose() * C + 0.1 * MatrixXd::Identity(5, 5);
  MatrixXd R(2, 2);
  R << 2.0, 0.6, 0.6, 1.0;
  const psmc::CareSolution s = psmc::solve_care(A, G, Q, R);
  EXPECT_LE(s.residual, psmc::tol::riccati_rel);
  EXPECT_LE(rel(s.P, hamiltonian_P(A, G, Q, R)), psmc::tol::lq_gain_rel);
  const MatrixXd A_cl = A - G * R.llt().solve(G.transpose() * s.P);
  EXPECT_LT(Eigen::EigenSolver<MatrixXd>(A_cl, false).eigenvalues().real().maxCoeff(), 0.0);
}

// One joint over a grid spanning ω_n = √(K_t/B) from 1 to 5000 rad/s, B from 1e-4 to 10 kg m²,
// damping ratio 0 to 5 and μ from 0 to 5 (default weights): every set designs, the CARE
// residual and the degree of stability hold when recomputed here, and K matches an
// independent solution (Hamiltonian eigenvectors refined by Kronecker-Newton in this file).
TEST(LqDesign, SingleJointGridMatchesRefinedHamiltonianReference) {
  const MatrixXd Q = default_Q(1);
  const MatrixXd R = MatrixXd::Identity(1, 1);
  MatrixXd G = MatrixXd::Zero(3, 1);
  G(1, 0) = 1.0;
  int designed = 0;
  double worst_scaled = 0, worst_gain = 0, worst_margin = std::numeric_limits<double>::infinity();
  for (double omega : {1.0, 30.0, 400.0, 1000.0, 5000.0})
    for (double B : {1e-4, 1e-2, 1.0, 10.0})
      for (double zeta : {0.0, 0.1, 1.0, 5.0})
        for (double mu : {0.0, 1.0, 5.0}) {
          const VectorXd Kt = VectorXd::Constant(1, B * omega * omega);
          const VectorXd Dt = VectorXd::Constant(1, 2.0 * zeta * B * omega);
          const VectorXd Bv = VectorXd::Constant(1, B);
          const std::string set = "omega " + std::to_string(omega) + " B " + std::to_string(B) + " zeta " +
                                  std::to_string(zeta) + " mu " + std::to_string(mu);
          psmc::LqDesign d;
          try {
            d = psmc::design_lq(Kt, Dt, Bv, Q, R, mu);
          } catch (const DesignError& e) {
            ADD_FAILURE() << set << " threw: " << e.what();
            continue;
          }
          ++designed;
          const MatrixXd A = A_bar_by_hand(Kt, Dt, Bv) + mu * MatrixXd::Identity(3, 3);
          // residuals recomputed here agree with the reported ones and meet the tolerance
          const double scaled = scaled_residual(A, G, Q, R, d.P);
          EXPECT_LE(scaled, psmc::tol::riccati_scaled) << set;
          // (near the round-off floor both values are noise of a few ulps: absolute slack 1e-14)
          EXPECT_NEAR(d.scaled_residual, scaled, psmc::tol::scaled_residual_recomputed * scaled + psmc::tol::scaled_residual_floor) << set;
          worst_scaled = std::max(worst_scaled, scaled);
          // degree of stability: Re λ(Ā − F̄K) < −μ
          const double max_re =
              Eigen::EigenSolver<MatrixXd>(A_bar_by_hand(Kt, Dt, Bv) - G * d.K, false).eigenvalues().real().maxCoeff();
          EXPECT_LT(max_re, -mu) << set;
          worst_margin = std::min(worst_margin, -mu - max_re);
          // gains against the independent reference
          const MatrixXd P_ref = newton_refined(A, G, Q, R, hamiltonian_P(A, G, Q, R), 3);
          EXPECT_LE(scaled_residual(A, G, Q, R, P_ref), psmc::tol::riccati_scaled) << set << " (reference)";
          const MatrixXd K_ref = R.llt().solve(G.transpose() * P_ref);
          EXPECT_LE((d.K - K_ref).norm() / K_ref.norm(), psmc::tol::lq_gain_rel) << set;
          worst_gain = std::max(worst_gain, (d.K - K_ref).norm() / K_ref.norm());
        }
  EXPECT_EQ(designed, 240);
  std::cout << "single-joint grid: " << designed << "/240 designed, worst scaled residual " << worst_scaled
            << ", worst relative gain difference " << worst_gain << ", worst margin beyond -mu " << worst_margin
            << "\n";
}

TEST(LqDesign, ReportsScaledResidualAndRefinement) {
  // compact4: SB02OD alone is accurate, no refinement needed beyond the round-off floor
  const psmc::LqDesign d = psmc::design_lq(Kt4(), Dt4(), B4());
  MatrixXd G = MatrixXd::Zero(12, 4);
  G.block(4, 0, 4, 4).setIdentity();
  const MatrixXd A = A_bar_by_hand(Kt4(), Dt4(), B4()) + MatrixXd::Identity(12, 12);
  const double scaled = scaled_residual(A, G, default_Q(4), MatrixXd::Identity(4, 4), d.P);
  EXPECT_LE(scaled, psmc::tol::riccati_scaled);
  EXPECT_NEAR(d.scaled_residual, scaled, psmc::tol::scaled_residual_recomputed * scaled + psmc::tol::scaled_residual_floor);
  EXPECT_GE(d.newton_steps, 0);
  EXPECT_LE(d.newton_steps, 8);
}

// A = diag(1, 1 + δ), G = [1; 1]: controllable for δ ≠ 0 but nearly uncontrollable as δ → 0
// (P grows like 1/δ²). solve_care must either return an accurate stabilising P (checked here)
// or throw a DesignError that says why; for δ = 1e-6 no double-precision P has a scaled
// residual near 1e-9 (Newton stalls near 4e-7), so it must throw "inaccurate".
TEST(SolveCare, NearlyUncontrollablePairIsAccurateOrThrows) {
  const MatrixXd Q = MatrixXd::Identity(2, 2);
  const MatrixXd R = MatrixXd::Identity(1, 1);
  const MatrixXd G = MatrixXd::Ones(2, 1);
  int solved = 0, thrown = 0;
  for (double delta : {1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14}) {
    MatrixXd A = MatrixXd::Zero(2, 2);
    A(0, 0) = 1.0;
    A(1, 1) = 1.0 + delta;
    try {
      const psmc::CareSolution s = psmc::solve_care(A, G, Q, R);
      ++solved;
      EXPECT_LE(scaled_residual(A, G, Q, R, s.P), psmc::tol::riccati_scaled) << delta;
      const MatrixXd A_cl = A - G * R.llt().solve(G.transpose() * s.P);
      EXPECT_LT(Eigen::EigenSolver<MatrixXd>(A_cl, false).eigenvalues().real().maxCoeff(), 0.0) << delta;
      if (delta >= 1e-2) {
        EXPECT_LE(rel(s.P, newton_refined(A, G, Q, R, hamiltonian_P(A, G, Q, R), 3)), psmc::tol::lq_gain_rel);
      }
    } catch (const DesignError& e) {
      ++thrown;
      const std::string what = e.what();
      EXPECT_TRUE(what.find("inaccurate") != std::string::npos || what.find("Riccati solver failure") != std::string::npos ||
                  what.find("not stabilisable") != std::string::npos)
          << delta << ": " << what;
      EXPECT_LT(delta, psmc::tol::riccati_refusal_delta) << "well-posed case rejected: " << what;
    }
  }
  EXPECT_GE(solved, 2);
  EXPECT_GE(thrown, 1);
  MatrixXd A = MatrixXd::Zero(2, 2);
  A(0, 0) = 1.0;
  A(1, 1) = 1.0 + 1e-6;
  expect_design_error([&] { psmc::solve_care(A, G, Q, R); }, "Riccati solution is inaccurate: scaled residual");
}

TEST(LqDesignRejects, ZeroStiffnessNextToStiffLightJoints) {
  // Neighbours at ω_n = 5000 rad/s with B = 1e-4 do not mask the uncontrollable τ̃_I of the
  // joint without stiffness, with or without damping on that joint.
  VectorXd B = VectorXd::Constant(3, 1e-4);
  VectorXd Kt = B * 5000.0 * 5000.0;
  Kt(1) = 0.0;
  for (double d1 : {0.0, 0.3}) {
    VectorXd Dt = VectorXd::Constant(3, 0.1);
    Dt(1) = d1;
    for (double mu : {0.0, 1.0}) {
      psmc::LqWeights w;
      w.mu = mu;
      expect_design_error([&] { psmc::design_lq(Kt, Dt, B, w); }, "not stabilisable");
      expect_design_error([&] { psmc::design_lq(Kt, Dt, B, w); }, "[joint 2: K_t = 0");
      expect_design_error([&] { psmc::design_lq(Kt, Dt, B, w); }, "[actuator set K_t = (");
    }
  }
}

TEST(LqDesignRejects, ZeroStiffnessIsNotStabilisable) {
  VectorXd Kt = Kt4();
  Kt(2) = 0.0;
  expect_design_error([&] { psmc::design_lq(Kt, Dt4(), B4()); }, "stabilis");
  expect_design_error([&] { psmc::design_lq(Kt, Dt4(), B4()); }, "[joint 3: K_t = 0");
  // Also with μ = 0: the uncontrollable mode sits exactly on the imaginary axis.
  psmc::LqWeights w;
  w.mu = 0.0;
  expect_design_error([&] { psmc::design_lq(Kt, Dt4(), B4(), w); }, "not stabilisable");
}

TEST(LqDesignRejects, NegativeStiffness) {
  VectorXd Kt = Kt4();
  Kt(0) = -1.0;
  expect_design_error([&] { psmc::design_lq(Kt, Dt4(), B4()); }, "joint 1: K_t = -1 must be positive");
}

TEST(LqDesignRejects, NonPositiveInertia) {
  VectorXd B = B4();
  B(1) = 0.0;
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B); }, "joint 2: B = 0 must be positive");
  B(1) = -0.5;
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B); }, "must be positive");
}

TEST(LqDesignRejects, NonFiniteInput) {
  VectorXd Dt = Dt4();
  Dt(3) = std::numeric_limits<double>::quiet_NaN();
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt, B4()); }, "non-finite");
  psmc::LqWeights w;
  w.mu = std::numeric_limits<double>::infinity();
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), w); }, "non-finite");
}

TEST(LqDesignRejects, NegativeMu) {
  psmc::LqWeights w;
  w.mu = -0.1;
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), w); }, "mu");
}

TEST(LqDesignRejects, QNotPositiveSemidefiniteOrNotSymmetric) {
  MatrixXd Q = default_Q(4);
  Q(5, 5) = -1.0;
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), Q, MatrixXd::Identity(4, 4), 1.0); },
                      "Q is not positive semidefinite");
  Q = default_Q(4);
  Q(0, 1) = 1.0;
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), Q, MatrixXd::Identity(4, 4), 1.0); },
                      "Q is not symmetric");
}

TEST(LqDesignRejects, RNotPositiveDefinite) {
  MatrixXd R = MatrixXd::Identity(4, 4);
  R(2, 2) = 0.0;
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), default_Q(4), R, 1.0); },
                      "R is not positive definite");
  psmc::LqWeights w;
  w.r = -1.0;
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), w); }, "R is not positive definite");
}

TEST(LqDesignRejects, NotDetectable) {
  // Q = 0: the modes of Ā + μI with Re ≥ 0 (the shifted integral states) are invisible to the cost.
  psmc::LqWeights w;
  w.q_phi = w.q_dphi = w.q_tauI = 0.0;
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), w); }, "not detectable");
  expect_design_error([&] {
    psmc::solve_care(MatrixXd::Constant(1, 1, 1.0), MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1),
                     MatrixXd::Identity(1, 1));
  }, "not detectable");
}

TEST(LqDesignRejects, SizeMismatch) {
  const VectorXd Dt3 = Dt4().head(3);
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt3, B4()); }, "sizes mismatch");
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), default_Q(3), MatrixXd::Identity(4, 4), 1.0); },
                      "sizes mismatch");
  expect_design_error([&] { psmc::design_lq(Kt4(), Dt4(), B4(), default_Q(4), MatrixXd::Identity(3, 3), 1.0); },
                      "sizes mismatch");
  expect_design_error([&] { psmc::design_lq(VectorXd(), VectorXd(), VectorXd()); }, "sizes mismatch");
  expect_design_error([&] {
    psmc::solve_care(MatrixXd::Identity(2, 2), MatrixXd::Ones(3, 1), MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  }, "sizes mismatch");
}

TEST(SolveCareRejects, NotStabilisable) {
  // Unstable mode at +2 that the input cannot reach.
  MatrixXd A(2, 2);
  A << 2.0, 0.0, 0.0, -1.0;
  MatrixXd G(2, 1);
  G << 0.0, 1.0;
  expect_design_error([&] { psmc::solve_care(A, G, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)); },
                      "(A, G) is not stabilisable");
}

}  // namespace
