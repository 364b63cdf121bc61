// LQ design of the torque loop (spec §5, paper eq. 22–30) on top of SLICOT's SB02OD.
#include "psmc/control/lq_design.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "psmc/errors.hpp"

// SLICOT SB02OD (Fortran 77, no header shipped): solves Q + AᵀX + XA − (L+XB)R⁻¹(L+XB)ᵀ = 0
// (DICO = 'C') by the deflating subspace of the extended Hamiltonian pencil. gfortran
// convention: every argument by pointer, arrays column-major, INTEGER = int, LOGICAL = int,
// one hidden size_t length per CHARACTER argument appended in order.
extern "C" void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo,
                        const char* jobl, const char* sort, const int* n, const int* m, const int* p,
                        const double* a, const int* lda, const double* b, const int* ldb,
                        const double* q, const int* ldq, const double* r, const int* ldr,
                        const double* l, const int* ldl, double* rcond, double* x, const int* ldx,
                        double* alfar, double* alfai, double* beta, double* s, const int* lds,
                        double* t, const int* ldt, double* u, const int* ldu, const double* tol,
                        int* iwork, double* dwork, const int* ldwork, int* bwork, int* info,
                        std::size_t dico_len, std::size_t jobb_len, std::size_t fact_len,
                        std::size_t uplo_len, std::size_t jobl_len, std::size_t sort_len);

namespace psmc {
namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

/// Relative threshold for the PBH rank test and for "Re λ ≥ 0" (≈ √eps, the accuracy of a
/// defective eigenvalue), scaled by max(1, ‖[A G]‖_F).
constexpr double kPbhTol = 1e-8;
/// Relative tolerance on the asymmetry ‖M − Mᵀ‖_F / max(1, ‖M‖_F) of Q and R, and on the
/// most negative eigenvalue of Q relative to max(1, λ_max(Q)).
constexpr double kSymTol = 1e-12;

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string fmt(std::complex<double> z) {
  std::ostringstream os;
  os.precision(6);
  os << z.real() << (z.imag() < 0 ? " - " : " + ") << std::abs(z.imag()) << "i";
  return os.str();
}

std::string size_str(const MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

/// PBH test of the pair (A [n×n], G [n×m]): returns true and the offending λ when some
/// eigenvalue λ of A with Re λ ≥ −tol has rank [λI − A, G] < n (σ_min ≤ tol).
bool pbh_defect(const MatrixXd& A, const MatrixXd& G, std::complex<double>& lambda_bad,
                double& sigma_bad) {
  const Index n = A.rows();
  const Index m = G.cols();
  // Scale of the pencil, so the thresholds are relative.
  const double scale = std::max(1.0, std::sqrt(A.squaredNorm() + G.squaredNorm()));
  const double tol = kPbhTol * scale;
  const VectorXcd lambda = Eigen::EigenSolver<MatrixXd>(A, false).eigenvalues();
  MatrixXcd M(n, n + m);
  for (Index i = 0; i < n; ++i) {
    // Only modes that are not already strictly stable need to be reachable.
    if (lambda(i).real() < -tol) continue;
    M.leftCols(n) = lambda(i) * MatrixXcd::Identity(n, n) - A.cast<std::complex<double>>();
    M.rightCols(m) = G.cast<std::complex<double>>();
    const Eigen::JacobiSVD<MatrixXcd> svd(M);
    const double sigma_min = svd.singularValues()(n - 1);
    if (sigma_min <= tol) {
      lambda_bad = lambda(i);
      sigma_bad = sigma_min / scale;
      return true;
    }
  }
  return false;
}

/// Throws unless M is symmetric within kSymTol (relative); `what` names M in the message.
void require_symmetric(const MatrixXd& M, const std::string& where, const std::string& what) {
  const double asym = (M - M.transpose()).norm() / std::max(1.0, M.norm());
  if (asym > kSymTol)
    throw DesignError(where + ": " + what + " is not symmetric (relative asymmetry " + fmt(asym) + ")");
}

/// Shared body of solve_care: all preconditions, SB02OD, residual. `pair_name` and
/// `obs_name` name (A, G) and (Q^{1/2}, A) in messages (design_lq passes its own symbols).
CareSolution care(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R,
                  const std::string& where, const std::string& pair_name, const std::string& obs_name) {
  const Index n = A.rows();
  const Index m = G.cols();
  // Sizes: A n×n, G n×m, Q n×n, R m×m, n ≥ 1, m ≥ 1.
  if (n < 1 || A.cols() != n || G.rows() != n || m < 1 || Q.rows() != n || Q.cols() != n ||
      R.rows() != m || R.cols() != m)
    throw DesignError(where + ": sizes mismatch: A " + size_str(A) + ", G " + size_str(G) + ", Q " +
                      size_str(Q) + ", R " + size_str(R) + " (expected n×n, n×m, n×n, m×m with n, m ≥ 1)");
  if (!A.allFinite() || !G.allFinite() || !Q.allFinite() || !R.allFinite())
    throw DesignError(where + ": non-finite input (NaN or Inf in A, G, Q or R)");

  // Q symmetric positive semidefinite.
  require_symmetric(Q, where, "Q");
  const MatrixXd Qs = 0.5 * (Q + Q.transpose());
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eq(Qs);
  const double q_min = eq.eigenvalues().minCoeff();
  if (q_min < -kSymTol * std::max(1.0, eq.eigenvalues().cwiseAbs().maxCoeff()))
    throw DesignError(where + ": Q is not positive semidefinite (smallest eigenvalue " + fmt(q_min) + ")");

  // R symmetric positive definite (relative margin m·eps on the smallest eigenvalue).
  require_symmetric(R, where, "R");
  const MatrixXd Rs = 0.5 * (R + R.transpose());
  const Eigen::SelfAdjointEigenSolver<MatrixXd> er(Rs);
  const double r_min = er.eigenvalues().minCoeff();
  const double r_max = er.eigenvalues().maxCoeff();
  if (!(r_max > 0.0) ||
      r_min <= static_cast<double>(m) * std::numeric_limits<double>::epsilon() * r_max)
    throw DesignError(where + ": R is not positive definite (smallest eigenvalue " + fmt(r_min) + ")");

  // Stabilisability of (A, G): PBH on the eigenvalues with Re ≥ 0.
  std::complex<double> lambda_bad;
  double sigma_bad = 0;
  if (pbh_defect(A, G, lambda_bad, sigma_bad))
    throw DesignError(where + ": " + pair_name + " is not stabilisable: the mode at lambda = " +
                      fmt(lambda_bad) + " (Re >= 0) is uncontrollable (PBH relative sigma_min = " +
                      fmt(sigma_bad) + ")");

  // Detectability of (Q^{1/2}, A) ⇔ stabilisability of (Aᵀ, Q^{1/2}).
  const MatrixXd Q_half = eq.eigenvectors() *
                          eq.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
                          eq.eigenvectors().transpose();
  if (pbh_defect(A.transpose(), Q_half, lambda_bad, sigma_bad))
    throw DesignError(where + ": " + obs_name + " is not detectable: the mode at lambda = " +
                      fmt(lambda_bad) + " (Re >= 0) is unobservable through Q (PBH relative sigma_min = " +
                      fmt(sigma_bad) + ")");

  // SB02OD arguments: continuous time, B and R given, Q and R unfactored, L = 0, stable first.
  const int N = static_cast<int>(n);
  const int M = static_cast<int>(m);
  const int P_unused = 0;
  const int ld_n = std::max(1, N);
  const int ld_m = std::max(1, M);
  const int ld_one = 1;
  const int ld_st = std::max(1, 2 * N + M);
  const int ld_u = std::max(1, 2 * N);
  MatrixXd a = A, b = G, q = Qs, r = Rs;   // copies: SB02OD's inputs are not const-qualified
  double l_dummy = 0.0;                    // L not referenced (JOBL = 'Z')
  double rcond = 0.0;
  MatrixXd X = MatrixXd::Zero(n, n);                     // [n×n] solution
  VectorXd alfar(2 * n), alfai(2 * n), beta(2 * n);      // [2n] generalized eigenvalues
  MatrixXd S(ld_st, 2 * n + m), T(ld_st, 2 * n), U(ld_u, 2 * n);
  const double tol = 0.0;                                // default tolerance (EPS)
  std::vector<int> iwork(static_cast<std::size_t>(std::max({1, M, 2 * N})));
  // Documented minimum, with generous slack for the blocked QZ of LAPACK.
  const int ldwork = std::max({7 * (2 * N + 1) + 16, 16 * N, 2 * N + M, 3 * M, 64 * (2 * N + M)});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<int> bwork(static_cast<std::size_t>(2 * N));
  int info = 0;
  sb02od_("C", "B", "N", "U", "Z", "S", &N, &M, &P_unused, a.data(), &ld_n, b.data(), &ld_n, q.data(),
          &ld_n, r.data(), &ld_m, &l_dummy, &ld_one, &rcond, X.data(), &ld_n, alfar.data(),
          alfai.data(), beta.data(), S.data(), &ld_st, T.data(), &ld_st, U.data(), &ld_u, &tol,
          iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, 1, 1, 1, 1, 1, 1);
  if (info != 0) {
    // Map SB02OD's INFO to its documented meaning.
    std::string why;
    switch (info) {
      case 1: why = "the extended matrix pencil is singular"; break;
      case 2: why = "the QZ algorithm failed"; break;
      case 3: why = "reordering of the generalized eigenvalues failed"; break;
      case 4: why = "roundoff changed the stability of reordered eigenvalues"; break;
      case 5: why = "the computed stable subspace does not have dimension n"; break;
      case 6: why = "the matrix to invert for X is singular"; break;
      default: why = info < 0 ? "illegal value of argument " + std::to_string(-info) : "unknown failure";
    }
    throw DesignError(where + ": Riccati solver failure: SB02OD INFO = " + std::to_string(info) + " (" +
                      why + ")");
  }
  if (!X.allFinite()) throw DesignError(where + ": Riccati solver failure: non-finite solution");

  CareSolution sol;
  // Symmetrise: X is symmetric up to round-off.
  sol.P = 0.5 * (X + X.transpose());
  // Residual in C++: AᵀP + PA + Q − P G R⁻¹ Gᵀ P, relative to max(1, ‖Q‖_F).
  const Eigen::LLT<MatrixXd> r_llt(Rs);
  const MatrixXd GtP = G.transpose() * sol.P;                     // [m×n]
  const MatrixXd res = A.transpose() * sol.P + sol.P * A + Qs - GtP.transpose() * r_llt.solve(GtP);
  sol.residual = res.norm() / std::max(1.0, Qs.norm());

  // Stabilising: A − G R⁻¹ Gᵀ P must be Hurwitz.
  const MatrixXd A_cl = A - G * r_llt.solve(GtP);
  const VectorXcd ev = Eigen::EigenSolver<MatrixXd>(A_cl, false).eigenvalues();
  const double max_re = ev.real().maxCoeff();
  if (!(max_re < 0.0))
    throw DesignError(where + ": Riccati solver failure: solution is not stabilising (max Re of "
                      "closed-loop eigenvalues " + fmt(max_re) + ")");
  return sol;
}

}  // namespace

CareSolution solve_care(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R) {
  return care(A, G, Q, R, "solve_care", "(A, G)", "(Q^{1/2}, A)");
}

LqDesign design_lq(const VectorXd& K_t, const VectorXd& D_t, const VectorXd& B, const MatrixXd& Q,
                   const MatrixXd& R, double mu) {
  const std::string where = "design_lq";
  const Index k = K_t.size();
  // Sizes: K_t, D_t, B [k], Q [3k×3k], R [k×k].
  if (k < 1 || D_t.size() != k || B.size() != k || Q.rows() != 3 * k || Q.cols() != 3 * k ||
      R.rows() != k || R.cols() != k)
    throw DesignError(where + ": sizes mismatch: K_t " + std::to_string(K_t.size()) + ", D_t " +
                      std::to_string(D_t.size()) + ", B " + std::to_string(B.size()) + ", Q " +
                      size_str(Q) + ", R " + size_str(R) + " (expected k, k, k, 3k×3k, k×k with k ≥ 1)");
  if (!K_t.allFinite() || !D_t.allFinite() || !B.allFinite() || !Q.allFinite() || !R.allFinite() ||
      !std::isfinite(mu))
    throw DesignError(where + ": non-finite input (NaN or Inf in K_t, D_t, B, Q, R or mu)");
  if (mu < 0.0) throw DesignError(where + ": mu = " + fmt(mu) + " must be >= 0 (degree of stability)");
  for (Index j = 0; j < k; ++j) {
    // Motor inertia must be positive (Ǩ = B⁻¹K_t, Ď = B⁻¹D_t).
    if (!(B(j) > 0.0))
      throw DesignError(where + ": B(" + std::to_string(j) + ") = " + fmt(B(j)) +
                        " must be positive (motor inertia)");
    // Negative stiffness is unphysical; K_t = 0 is left to the stabilisability test below.
    if (K_t(j) < 0.0)
      throw DesignError(where + ": K_t(" + std::to_string(j) + ") = " + fmt(K_t(j)) +
                        " must be positive (transmission stiffness)");
  }

  LqDesign d;
  d.mu = mu;
  // A = [[0, I], [−Ǩ, −Ď]] [2k×2k], F = [0; I] [2k×k], C = [K_t, D_t] [k×2k], eq. (23).
  const VectorXd K_chk = K_t.cwiseQuotient(B);
  const VectorXd D_chk = D_t.cwiseQuotient(B);
  // Ā = [[A, 0], [−C, 0]] [3k×3k], F̄ = [F; 0] [3k×k], eq. (27).
  d.A_bar = MatrixXd::Zero(3 * k, 3 * k);
  d.A_bar.block(0, k, k, k).setIdentity();
  d.A_bar.block(k, 0, k, k) = (-K_chk).asDiagonal();
  d.A_bar.block(k, k, k, k) = (-D_chk).asDiagonal();
  d.A_bar.block(2 * k, 0, k, k) = (-K_t).asDiagonal();
  d.A_bar.block(2 * k, k, k, k) = (-D_t).asDiagonal();
  d.F_bar = MatrixXd::Zero(3 * k, k);
  d.F_bar.block(k, 0, k, k).setIdentity();

  // Eq. (30): CARE for (Ā + μI, F̄, Q, R) on the full 3k-state system.
  const MatrixXd A_mu = d.A_bar + mu * MatrixXd::Identity(3 * k, 3 * k);
  CareSolution sol;
  try {
    sol = care(A_mu, d.F_bar, Q, R, where, "(A_bar + mu I, F_bar)", "(Q^{1/2}, A_bar + mu I)");
  } catch (const DesignError& e) {
    // Name the joint whose zero stiffness leaves its integral state τ̃_I uncontrollable.
    std::string hint;
    const bool unstabilisable = std::string(e.what()).find("not stabilisable") != std::string::npos;
    for (Index j = 0; j < k && unstabilisable; ++j)
      if (K_t(j) == 0.0)
        hint += " [K_t(" + std::to_string(j) + ") = 0: joint " + std::to_string(j) +
                " has no stiffness, so its integrated torque error cannot be steered]";
    throw DesignError(std::string(e.what()) + hint);
  }
  d.P = sol.P;
  d.residual = sol.residual;

  // K_LQ = R⁻¹ F̄ᵀ P [k×3k].
  const MatrixXd Rs = 0.5 * (R + R.transpose());
  d.K = Rs.llt().solve(d.F_bar.transpose() * d.P);
  d.K_phi = d.K.block(0, 0, k, k).diagonal();
  d.K_dphi = d.K.block(0, k, k, k).diagonal();
  d.K_tauI = d.K.block(0, 2 * k, k, k).diagonal();
  // Largest entry outside the three block diagonals (decoupling check).
  d.max_off_diagonal = 0.0;
  for (Index i = 0; i < k; ++i)
    for (Index j = 0; j < 3 * k; ++j)
      if (j % k != i) d.max_off_diagonal = std::max(d.max_off_diagonal, std::abs(d.K(i, j)));

  // Spectrum of Ā − F̄K, sorted by real part (least damped first), then imaginary part.
  VectorXcd ev = Eigen::EigenSolver<MatrixXd>(d.A_bar - d.F_bar * d.K, false).eigenvalues();
  std::sort(ev.begin(), ev.end(), [](const std::complex<double>& x, const std::complex<double>& y) {
    return x.real() != y.real() ? x.real() > y.real() : x.imag() > y.imag();
  });
  d.eigenvalues = ev;
  // Prescribed degree of stability: every Re λ < −μ.
  for (Index i = 0; i < ev.size(); ++i)
    if (!(ev(i).real() < -mu))
      throw DesignError(where + ": closed-loop eigenvalue " + fmt(ev(i)) +
                        " violates the degree of stability (Re must be < -mu = " + fmt(-mu) + ")");
  return d;
}

LqDesign design_lq(const VectorXd& K_t, const VectorXd& D_t, const VectorXd& B, const LqWeights& w) {
  const Index k = K_t.size();
  // no joints: nothing to weight (the general overload reports the sizes)
  if (k == 0) return design_lq(K_t, D_t, B, MatrixXd(), MatrixXd(), w.mu);
  // Q = diag(q_phi I_k, q_dphi I_k, q_tauI I_k) [3k×3k], R = r I_k [k×k].
  MatrixXd Q = MatrixXd::Zero(3 * k, 3 * k);
  Q.diagonal().segment(0, k).setConstant(w.q_phi);
  Q.diagonal().segment(k, k).setConstant(w.q_dphi);
  Q.diagonal().segment(2 * k, k).setConstant(w.q_tauI);
  const MatrixXd R = w.r * MatrixXd::Identity(k, k);
  return design_lq(K_t, D_t, B, Q, R, w.mu);
}

}  // namespace psmc
