#pragma once
// The continuous algebraic Riccati equation, a general tool of the LQ design
// (control/lq_design.hpp, docs/lq_design.md): SLICOT underneath, typed failure reasons on top.
#include <Eigen/Core>
#include <string>

#include "psmc/errors.hpp"

namespace psmc {

/// Why solve_care refused or failed.
enum class CareFailure {
  sizes,             ///< A, G, Q, R not n×n, n×m, n×n, m×m with n, m ≥ 1
  non_finite,        ///< NaN or Inf in the data
  q_not_symmetric,   ///< Q not symmetric
  q_not_psd,         ///< Q not positive semidefinite
  r_not_symmetric,   ///< R not symmetric
  r_not_pd,          ///< R not positive definite
  not_stabilisable,  ///< (A, G) has an uncontrollable mode with Re λ ≥ 0
  not_detectable,    ///< (Q^{1/2}, A) has an unobservable mode with Re λ ≥ 0
  solver_failure,    ///< SB02OD reported INFO ≠ 0 or a non-finite solution
  inaccurate,        ///< the scaled residual stayed above its tolerance
  not_stabilising,   ///< the solution does not make A − G R⁻¹GᵀP Hurwitz
};

/// A DesignError of the Riccati solver, with its reason (the message says the rest):
/// what() is "WHERE: DETAIL", WHERE the caller's name (CareNames::where).
struct CareError : DesignError {
  CareFailure reason;
  std::string detail;  ///< the message without "WHERE: "
  CareError(CareFailure r, const std::string& where, const std::string& detail_)
      : DesignError(where + ": " + detail_), reason(r), detail(detail_) {}
};

/// Names used in the messages: the caller ("solve_care"), the pair (A, G), the pair (Q^{1/2}, A).
struct CareNames {
  std::string where, pair, observability;
};

/// Stabilising solution of the continuous algebraic Riccati equation
///   Res(P) = AᵀP + PA − P G R⁻¹ Gᵀ P + Q = 0
/// and two measures of its residual.
struct CareSolution {
  Eigen::MatrixXd P;  ///< [n×n] symmetric, A − G R⁻¹GᵀP Hurwitz
  /// ‖Res(P)‖_F / max(1, ‖Q‖_F) (reported; depends on the units of the states)
  double residual = 0;
  /// ‖Res(P)‖_F / (‖Q‖_F + 2‖AᵀP‖_F + ‖P G R⁻¹ Gᵀ P‖_F): P solves exactly a CARE whose terms
  /// are perturbed by this fraction of their size; accepted when ≤ 1e-9
  double scaled_residual = 0;
  int newton_steps = 0;  ///< Newton refinement steps applied to SB02OD's solution (≤ 8)
};

/// Solves the CARE above. A: [n×n], G: [n×m], Q: [n×n] symmetric PSD, R: [m×m] symmetric PD.
/// Checks that (A, G) is stabilisable and (Q^{1/2}, A) detectable (controllability staircase
/// of the balanced pair, SLICOT TB01ID + AB01ND: every uncontrollable, resp. unobservable,
/// mode must have Re λ < −1e-8‖Ã‖_F); solves with SLICOT's SB02OD (generalized Schur /
/// deflating subspaces) on the balanced data; refines with at most 8 Newton (Kleinman) steps
/// (Lyapunov solves by SB03MD) until the scaled residual stops halving; accepts P only if the
/// scaled residual is ≤ 1e-9 and A − G R⁻¹GᵀP is Hurwitz. Throws DesignError on any violated
/// precondition, when SB02OD reports INFO ≠ 0, or when the result fails either test (a CareError
/// with its CareFailure).
CareSolution solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R);

/// The same, with the caller's names in the messages (design_lq names its own symbols).
CareSolution solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, const CareNames& names);

}  // namespace psmc
