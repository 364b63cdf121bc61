// Cholesky factorisation of small SPD matrices (the k×k matrices of the dynamics).
#include "psmc/dynamics/cholesky.hpp"

#include <cmath>
#include <limits>

namespace psmc {

namespace {

// The textbook column-by-column factorisation, A = L Lᵀ from the lower triangle of A [n×n].
// N > 0 fixes n at compile time (the loops unroll; same operations in the same order), N = 0
// takes n from A. False if a pivot is not a finite positive number.
template <int N>
bool factor(const Eigen::Ref<const Eigen::MatrixXd>& A, Eigen::MatrixXd& L) {
  const Eigen::Index n = N > 0 ? N : A.rows();
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (Eigen::Index j = 0; j < n; ++j) {
    // pivot d = A_jj − Σ_p L_jp²; must be finite and > 0
    double d = A(j, j);
    for (Eigen::Index p = 0; p < j; ++p) d -= L(j, p) * L(j, p);
    if (!(d > 0.0 && d < inf)) return false;
    const double l_jj = std::sqrt(d);
    L(j, j) = l_jj;
    // column j below the diagonal: L_ij = (A_ij − Σ_p L_ip L_jp) / L_jj
    for (Eigen::Index i = j + 1; i < n; ++i) {
      double s = A(i, j);
      for (Eigen::Index p = 0; p < j; ++p) s -= L(i, p) * L(j, p);
      L(i, j) = s / l_jj;
    }
  }
  return true;
}

// b ← (L Lᵀ)⁻¹ b [n] by forward and back substitution; N as in factor().
template <int N>
void substitute(const Eigen::MatrixXd& L, VecMut b) {
  const Eigen::Index n = N > 0 ? N : b.size();
  // L y = b
  for (Eigen::Index i = 0; i < n; ++i) {
    double s = b[i];
    for (Eigen::Index p = 0; p < i; ++p) s -= L(i, p) * b[p];
    b[i] = s / L(i, i);
  }
  // Lᵀ x = y
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (Eigen::Index p = i + 1; p < n; ++p) s -= L(p, i) * b[p];
    b[i] = s / L(i, i);
  }
}

}  // namespace

bool SmallCholesky::compute(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  // unrolled for the usual arm sizes (2–7 joints), the same loops otherwise
  switch (A.rows()) {
    case 2: ok_ = factor<2>(A, L_); break;
    case 3: ok_ = factor<3>(A, L_); break;
    case 4: ok_ = factor<4>(A, L_); break;
    case 5: ok_ = factor<5>(A, L_); break;
    case 6: ok_ = factor<6>(A, L_); break;
    case 7: ok_ = factor<7>(A, L_); break;
    default: ok_ = factor<0>(A, L_);
  }
  return ok_;
}

void SmallCholesky::solve_in_place(VecMut b) const {
  if (!ok_) {
    b.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  switch (b.size()) {
    case 2: return substitute<2>(L_, b);
    case 3: return substitute<3>(L_, b);
    case 4: return substitute<4>(L_, b);
    case 5: return substitute<5>(L_, b);
    case 6: return substitute<6>(L_, b);
    case 7: return substitute<7>(L_, b);
    default: return substitute<0>(L_, b);
  }
}

}  // namespace psmc
