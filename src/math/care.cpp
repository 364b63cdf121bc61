// The continuous algebraic Riccati equation (docs/lq_design.md): SLICOT's SB02OD on balanced
// data, Newton (Kleinman) refinement with SB03MD, the stabilisability and detectability
// checks (TB01ID + AB01ND) and the acceptance test; every failure is a CareError with its reason.
#include "psmc/math/care.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "psmc/math/format.hpp"

// SLICOT 5.0 (Fortran 77, no header shipped). gfortran convention: every argument by
// pointer, arrays column-major, INTEGER = int, LOGICAL = int, one hidden size_t length per
// CHARACTER argument appended in order.

// SB02OD: solves Q + AᵀX + XA − (L+XB)R⁻¹(L+XB)ᵀ = 0 (DICO = 'C') by the deflating
// subspace of the extended Hamiltonian pencil.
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

// SB03MD: solves the Lyapunov equation op(A)ᵀX + X op(A) = scale·C (DICO = 'C') by the
// Bartels–Stewart method; A is overwritten by its real Schur form, C by X.
extern "C" void sb03md_(const char* dico, const char* job, const char* fact, const char* trana,
                        const int* n, double* a, const int* lda, double* u, const int* ldu, double* c,
                        const int* ldc, double* scale, double* sep, double* ferr, double* wr, double* wi,
                        int* iwork, double* dwork, const int* ldwork, int* info, std::size_t dico_len,
                        std::size_t job_len, std::size_t fact_len, std::size_t trana_len);

// TB01ID: diagonal similarity D that balances the system matrix [[A, B], [C, 0]]
// (A := D⁻¹AD, B := D⁻¹B, C := CD); SCALE(j) = D(j).
extern "C" void tb01id_(const char* job, const int* n, const int* m, const int* p, double* maxred,
                        double* a, const int* lda, double* b, const int* ldb, double* c, const int* ldc,
                        double* scale, int* info, std::size_t job_len);

// AB01ND: orthogonal controllability staircase form Zᵀ A Z = [[A_c, *], [0, A_u]],
// Zᵀ B = [B_c; 0]; NCONT is the order of the controllable part A_c.
extern "C" void ab01nd_(const char* jobz, const int* n, const int* m, double* a, const int* lda,
                        double* b, const int* ldb, int* ncont, int* indcon, int* nblk, double* z,
                        const int* ldz, double* tau, const double* tol, int* iwork, double* dwork,
                        const int* ldwork, int* info, std::size_t jobz_len);

namespace psmc {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

/// An uncontrollable mode λ of the balanced pair counts as not strictly stable when
/// Re λ ≥ −kModeMargin·‖Ã‖_F (≈ √eps: the accuracy of a defective eigenvalue).
constexpr double kModeMargin = 1e-8;
/// Relative tolerance on the asymmetry ‖M − Mᵀ‖_F / max(1, ‖M‖_F) of Q and R, and on the
/// most negative eigenvalue of Q relative to max(1, λ_max(Q)).
constexpr double kSymTol = 1e-12;
/// Acceptance tolerance on the scaled CARE residual (see care_residual); an accepted P is
/// the exact solution of a CARE whose terms are perturbed by at most this fraction.
constexpr double kResidualTol = 1e-9;
/// Newton refinement stops below this scaled residual (a few ulps: nothing left to gain).
constexpr double kNewtonTarget = 32.0 * std::numeric_limits<double>::epsilon();
/// At most this many Newton (Kleinman) refinement steps after SB02OD.
constexpr int kMaxNewton = 8;

using detail::fmt;
using detail::size_str;

/// Throws `reason` unless M is symmetric within kSymTol (relative); `what` names M in the message.
void require_symmetric(const MatrixXd& M, const std::string& where, const std::string& what, CareFailure reason) {
  const double asym = (M - M.transpose()).norm() / std::max(1.0, M.norm());
  if (asym > kSymTol)
    throw CareError(reason, where, what + " is not symmetric (relative asymmetry " + fmt(asym) + ")");
}

/// Diagonal D (powers of 2, so that scaling by it is exact) of TB01ID's balancing of
/// [[A, G], [C, 0]] [n×n, n×m, p×n]; C may have 0 rows (then only A and G are balanced).
VectorXd balancing(const MatrixXd& A, const MatrixXd& G, const MatrixXd& C) {
  const int n = static_cast<int>(A.rows());
  const int m = static_cast<int>(G.cols());
  const int p = static_cast<int>(C.rows());
  const int ld_n = std::max(1, n);
  const int ld_p = std::max(1, p);
  MatrixXd a = A, b = G;
  MatrixXd c = p > 0 ? C : MatrixXd::Zero(1, std::max(1, n));  // not referenced when p = 0
  double maxred = 0.0;                                          // default (10)
  VectorXd scale(n);
  int info = 0;
  tb01id_(p > 0 ? "A" : "B", &n, &m, &p, &maxred, a.data(), &ld_n, b.data(), &ld_n, c.data(), &ld_p,
          scale.data(), &info, 1);
  // TB01ID scales by powers of 10; round to the nearest power of 2.
  VectorXd d = VectorXd::Ones(n);
  if (info == 0)
    for (Index i = 0; i < n; ++i)
      if (std::isfinite(scale(i)) && scale(i) > 0.0) d(i) = std::exp2(std::round(std::log2(scale(i))));
  return d;
}

/// Stabilisability of (A [n×n], G [n×m]): balances the pair (TB01ID), reduces it to the
/// controllability staircase form (AB01ND, default rank tolerance n²·eps relative to
/// ‖[G A]‖) and looks at the eigenvalues of the uncontrollable block A_u. Returns true and
/// the least stable uncontrollable λ (and the dimension of A_u) when some λ of A_u has
/// Re λ ≥ −kModeMargin·‖Ã‖_F.
bool unstable_uncontrollable_mode(const MatrixXd& A, const MatrixXd& G, std::complex<double>& lambda_bad,
                                  int& n_uncontrollable) {
  const int n = static_cast<int>(A.rows());
  const int m = static_cast<int>(G.cols());
  const VectorXd d = balancing(A, G, MatrixXd(0, A.cols()));
  MatrixXd a = d.cwiseInverse().asDiagonal() * A * d.asDiagonal();  // Ã = D⁻¹AD
  MatrixXd b = d.cwiseInverse().asDiagonal() * G;                   // G̃ = D⁻¹G
  const double margin = kModeMargin * a.norm();
  const int ld_n = std::max(1, n);
  const int ld_one = 1;
  int ncont = 0, indcon = 0, info = 0;
  std::vector<int> nblk(static_cast<std::size_t>(std::max(1, n)));
  std::vector<int> iwork(static_cast<std::size_t>(std::max(1, m)));
  VectorXd tau(std::max(1, n));
  double z_dummy = 0.0;  // Z not referenced (JOBZ = 'N')
  const double tol = 0.0;  // default rank tolerance
  const int ldwork = 32 * std::max({1, n, 3 * m});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  ab01nd_("N", &n, &m, a.data(), &ld_n, b.data(), &ld_n, &ncont, &indcon, nblk.data(), &z_dummy, &ld_one,
          tau.data(), &tol, iwork.data(), dwork.data(), &ldwork, &info, 1);
  n_uncontrollable = n - ncont;
  if (info != 0 || ncont >= n) return false;
  const Index nu = n - ncont;
  const VectorXcd lambda =
      Eigen::EigenSolver<MatrixXd>(a.bottomRightCorner(nu, nu), false).eigenvalues();
  Index worst = 0;
  for (Index i = 1; i < nu; ++i)
    if (lambda(i).real() > lambda(worst).real()) worst = i;
  lambda_bad = lambda(worst);
  return !(lambda_bad.real() < -margin);
}

/// Residual of the CARE AᵀP + PA + Q − P G R⁻¹ Gᵀ P for a given P, and its two measures.
struct CareResidual {
  MatrixXd R;           ///< [n×n] the residual matrix
  double scaled = 0;    ///< ‖R‖_F / (‖Q‖_F + 2‖AᵀP‖_F + ‖P G R⁻¹ Gᵀ P‖_F)
  double rel_q = 0;     ///< ‖R‖_F / max(1, ‖Q‖_F)
};

CareResidual care_residual(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q,
                           const Eigen::LLT<MatrixXd>& r_llt, const MatrixXd& P) {
  CareResidual c;
  const MatrixXd GtP = G.transpose() * P;                   // [m×n]
  const MatrixXd AtP = A.transpose() * P;                   // [n×n]
  const MatrixXd quad = GtP.transpose() * r_llt.solve(GtP);  // P G R⁻¹ Gᵀ P
  c.R = AtP + AtP.transpose() + Q - quad;
  const double terms = Q.norm() + 2.0 * AtP.norm() + quad.norm();
  const double r_norm = c.R.norm();
  c.scaled = terms > 0.0 ? r_norm / terms : (r_norm > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
  c.rel_q = r_norm / std::max(1.0, Q.norm());
  return c;
}

/// One Newton (Kleinman) step on the CARE: with A_cl = A − G R⁻¹GᵀP solves
/// A_clᵀΔ + ΔA_cl = −R(P) (SB03MD) and sets P ← P + Δ (symmetrised). Returns false, leaving
/// P as is, when A_cl is not Hurwitz (the step would not head for the stabilising solution)
/// or the Lyapunov solve fails or is singular.
bool newton_step(const MatrixXd& A, const MatrixXd& G, const Eigen::LLT<MatrixXd>& r_llt,
                 const MatrixXd& residual, MatrixXd& P) {
  const int n = static_cast<int>(A.rows());
  MatrixXd a_cl = A - G * r_llt.solve(G.transpose() * P);
  MatrixXd c = -0.5 * (residual + residual.transpose());  // right-hand side, overwritten by Δ
  MatrixXd u(n, n);
  VectorXd wr(n), wi(n);
  double scale = 1.0, sep = 0.0, ferr = 0.0;
  std::vector<int> iwork(1);  // not referenced (JOB = 'X')
  const int ldwork = 2 * std::max({1, n * n, 3 * n});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  int info = 0;
  sb03md_("C", "X", "N", "N", &n, a_cl.data(), &n, u.data(), &n, c.data(), &n, &scale, &sep, &ferr,
          wr.data(), wi.data(), iwork.data(), dwork.data(), &ldwork, &info, 1, 1, 1, 1);
  // wr holds the eigenvalues of A_cl: refine from a stabilising P only.
  if (info != 0 || !(wr.maxCoeff() < 0.0) || !(scale > 0.0) || !c.allFinite()) return false;
  P += c / scale;
  P = 0.5 * (P + P.transpose());
  return true;
}

/// Solves the CARE (A, G, Q, R) with SB02OD on the balanced data: D from TB01ID on
/// [[A, G], [Q^{1/2}, 0]], Ã = D⁻¹AD, G̃ = D⁻¹G, Q̃ = DQD, P = D⁻¹P̃D⁻¹. Throws on INFO ≠ 0.
MatrixXd sb02od(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R,
                const MatrixXd& Q_half, const std::string& where) {
  const Index n = A.rows();
  const VectorXd d = balancing(A, G, Q_half);
  const VectorXd d_inv = d.cwiseInverse();
  MatrixXd a = d_inv.asDiagonal() * A * d.asDiagonal();  // copies: SB02OD's inputs are not const-qualified
  MatrixXd b = d_inv.asDiagonal() * G;
  MatrixXd q = d.asDiagonal() * Q * d.asDiagonal();
  MatrixXd r = R;
  // SB02OD arguments: continuous time, B and R given, Q and R unfactored, L = 0, stable first.
  const int N = static_cast<int>(n);
  const int M = static_cast<int>(G.cols());
  const int P_unused = 0;
  const int ld_n = std::max(1, N);
  const int ld_m = std::max(1, M);
  const int ld_one = 1;
  const int ld_st = std::max(1, 2 * N + M);
  const int ld_u = std::max(1, 2 * N);
  double l_dummy = 0.0;  // L not referenced (JOBL = 'Z')
  double rcond = 0.0;
  MatrixXd X = MatrixXd::Zero(n, n);                 // [n×n] solution P̃
  VectorXd alfar(2 * n), alfai(2 * n), beta(2 * n);  // [2n] generalized eigenvalues
  MatrixXd S(ld_st, 2 * n + M), T(ld_st, 2 * n), U(ld_u, 2 * n);
  const double tol = 0.0;  // default tolerance (EPS)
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
    throw CareError(CareFailure::solver_failure, where, "Riccati solver failure: SB02OD INFO = " + std::to_string(info) + " (" +
                      why + "); the problem is too close to one without a stabilising solution");
  }
  if (!X.allFinite()) throw CareError(CareFailure::solver_failure, where, "Riccati solver failure: non-finite solution");
  // Back to the original coordinates (exact: D holds powers of 2), symmetrised.
  const MatrixXd P = d_inv.asDiagonal() * X * d_inv.asDiagonal();
  return 0.5 * (P + P.transpose());
}

/// Shared body of solve_care: all preconditions, SB02OD, Newton refinement, acceptance.
/// `pair_name` and `obs_name` name (A, G) and (Q^{1/2}, A) in messages (design_lq passes
/// its own symbols).
CareSolution care(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R,
                  const std::string& where, const std::string& pair_name, const std::string& obs_name) {
  const Index n = A.rows();
  const Index m = G.cols();
  // Sizes: A n×n, G n×m, Q n×n, R m×m, n ≥ 1, m ≥ 1.
  if (n < 1 || A.cols() != n || G.rows() != n || m < 1 || Q.rows() != n || Q.cols() != n ||
      R.rows() != m || R.cols() != m)
    throw CareError(CareFailure::sizes, where, "sizes mismatch: A " + size_str(A) + ", G " + size_str(G) + ", Q " +
                      size_str(Q) + ", R " + size_str(R) + " (expected n×n, n×m, n×n, m×m with n, m ≥ 1)");
  if (!A.allFinite() || !G.allFinite() || !Q.allFinite() || !R.allFinite())
    throw CareError(CareFailure::non_finite, where, "non-finite input (NaN or Inf in A, G, Q or R)");

  // Q symmetric positive semidefinite.
  require_symmetric(Q, where, "Q", CareFailure::q_not_symmetric);
  const MatrixXd Qs = 0.5 * (Q + Q.transpose());
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eq(Qs);
  const double q_min = eq.eigenvalues().minCoeff();
  if (q_min < -kSymTol * std::max(1.0, eq.eigenvalues().cwiseAbs().maxCoeff()))
    throw CareError(CareFailure::q_not_psd, where, "Q is not positive semidefinite (smallest eigenvalue " + fmt(q_min) + ")");

  // R symmetric positive definite (relative margin m·eps on the smallest eigenvalue).
  require_symmetric(R, where, "R", CareFailure::r_not_symmetric);
  const MatrixXd Rs = 0.5 * (R + R.transpose());
  const Eigen::SelfAdjointEigenSolver<MatrixXd> er(Rs);
  const double r_min = er.eigenvalues().minCoeff();
  const double r_max = er.eigenvalues().maxCoeff();
  if (!(r_max > 0.0) ||
      r_min <= static_cast<double>(m) * std::numeric_limits<double>::epsilon() * r_max)
    throw CareError(CareFailure::r_not_pd, where, "R is not positive definite (smallest eigenvalue " + fmt(r_min) + ")");

  // Stabilisability of (A, G): uncontrollable modes must be strictly stable.
  std::complex<double> lambda_bad;
  int n_bad = 0;
  if (unstable_uncontrollable_mode(A, G, lambda_bad, n_bad))
    throw CareError(CareFailure::not_stabilisable, where, pair_name + " is not stabilisable: the mode at lambda = " +
                      fmt(lambda_bad) + " (Re >= 0) is uncontrollable (" + std::to_string(n_bad) + " of " +
                      std::to_string(n) + " states cannot be reached from the input)");

  // Detectability of (Q^{1/2}, A) ⇔ stabilisability of (Aᵀ, Q^{1/2}).
  const MatrixXd Q_half = eq.eigenvectors() *
                          eq.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
                          eq.eigenvectors().transpose();
  if (unstable_uncontrollable_mode(A.transpose(), Q_half, lambda_bad, n_bad))
    throw CareError(CareFailure::not_detectable, where, obs_name + " is not detectable: the mode at lambda = " +
                      fmt(lambda_bad) + " (Re >= 0) is unobservable through Q (" + std::to_string(n_bad) +
                      " of " + std::to_string(n) + " states are invisible to the cost)");

  // SB02OD on the balanced data, then Newton refinement in the original coordinates.
  CareSolution sol;
  sol.P = sb02od(A, G, Qs, Rs, Q_half, where);
  const Eigen::LLT<MatrixXd> r_llt(Rs);
  CareResidual res = care_residual(A, G, Qs, r_llt, sol.P);
  sol.newton_steps = 0;
  while (res.scaled > kNewtonTarget && sol.newton_steps < kMaxNewton) {
    MatrixXd P_next = sol.P;
    if (!newton_step(A, G, r_llt, res.R, P_next)) break;
    const CareResidual res_next = care_residual(A, G, Qs, r_llt, P_next);
    // Stop at the round-off floor: a step that does not halve the residual.
    const bool progress = res_next.scaled < 0.5 * res.scaled;
    if (res_next.scaled < res.scaled) {
      sol.P = P_next;
      res = res_next;
      ++sol.newton_steps;
    }
    if (!progress) break;
  }
  sol.residual = res.rel_q;
  sol.scaled_residual = res.scaled;

  // Accept only an accurate, stabilising P: A − G R⁻¹ Gᵀ P Hurwitz.
  const MatrixXd A_cl = A - G * r_llt.solve(G.transpose() * sol.P);
  const VectorXcd ev = Eigen::EigenSolver<MatrixXd>(A_cl, false).eigenvalues();
  const double max_re = ev.real().maxCoeff();
  if (!(res.scaled <= kResidualTol))
    throw CareError(CareFailure::inaccurate, where, "Riccati solution is inaccurate: scaled residual " + fmt(res.scaled) +
                      " > tolerance " + fmt(kResidualTol) + " after SB02OD and " +
                      std::to_string(sol.newton_steps) + " Newton steps (residual relative to ||Q|| " +
                      fmt(res.rel_q) + ", ||P||_F " + fmt(sol.P.norm()) + ", max Re of closed-loop eigenvalues " +
                      fmt(max_re) + "): the problem is too ill-conditioned for double precision (a nearly "
                      "uncontrollable or nearly unobservable mode); rescale the data or change the weights");
  if (!(max_re < 0.0))
    throw CareError(CareFailure::not_stabilising, where, "Riccati solver failure: solution is not stabilising (max Re of "
                      "closed-loop eigenvalues " + fmt(max_re) + ")");
  return sol;
}

}  // namespace

CareSolution solve_care(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R) {
  return care(A, G, Q, R, "solve_care", "(A, G)", "(Q^{1/2}, A)");
}

CareSolution solve_care(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& R,
                        const CareNames& names) {
  return care(A, G, Q, R, names.where, names.pair, names.observability);
}

}  // namespace psmc
