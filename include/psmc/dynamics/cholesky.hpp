#pragma once
// Cholesky factorisation of the small symmetric positive definite k×k matrices of the dynamics:
// M(q) in the forward dynamics (eq. 3) and the torque loop (eq. 31), J_U in the Newton step of
// q̄ (eq. 7–9). Plain loops without blocking, unrolled at compile time for 2 to 7 rows: for
// k ≤ 7 several times faster than Eigen::LLT<MatrixXd>, whose dynamic-size kernels are tuned
// for large matrices (see bench/bench_dynamics.cpp, BM_Cholesky_*). Same numbers as the
// textbook algorithm, in the same order for every size.
#include <Eigen/Core>

#include "psmc/fwd.hpp"

namespace psmc {

class SmallCholesky {
 public:
  SmallCholesky() = default;
  /// Workspace for n×n matrices (the only allocation).
  explicit SmallCholesky(int n) : L_(Eigen::MatrixXd::Zero(n, n)) {}
  /// A = L Lᵀ from the lower triangle of A [n×n]. Returns false (and ok() = false) if a pivot is
  /// not a finite positive number: A not positive definite or not finite. No allocation.
  bool compute(const Eigen::Ref<const Eigen::MatrixXd>& A);
  /// b ← A⁻¹ b [n] by forward and back substitution; when ok() is false, b is set to NaN
  /// (a failed factorisation never yields numbers that look valid). No allocation.
  void solve_in_place(VecMut b) const;
  bool ok() const { return ok_; }
  /// The factor L [n×n] (lower triangle; the strict upper triangle is not used).
  const Eigen::MatrixXd& L() const { return L_; }

 private:
  Eigen::MatrixXd L_;
  bool ok_ = false;
};

}  // namespace psmc
