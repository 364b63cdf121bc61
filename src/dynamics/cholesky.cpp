// Cholesky factorisation of small SPD matrices (the k×k matrices of the dynamics).
#include "psmc/dynamics/cholesky.hpp"

#include <cmath>
#include <limits>

namespace psmc {

bool SmallCholesky::compute(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  const Eigen::Index n = A.rows();
  constexpr double inf = std::numeric_limits<double>::infinity();
  ok_ = false;
  for (Eigen::Index j = 0; j < n; ++j) {
    // pivot d = A_jj − Σ_p L_jp²; must be finite and > 0
    double d = A(j, j);
    for (Eigen::Index p = 0; p < j; ++p) d -= L_(j, p) * L_(j, p);
    if (!(d > 0.0 && d < inf)) return false;
    const double l_jj = std::sqrt(d);
    L_(j, j) = l_jj;
    // column j below the diagonal: L_ij = (A_ij − Σ_p L_ip L_jp) / L_jj
    for (Eigen::Index i = j + 1; i < n; ++i) {
      double s = A(i, j);
      for (Eigen::Index p = 0; p < j; ++p) s -= L_(i, p) * L_(j, p);
      L_(i, j) = s / l_jj;
    }
  }
  ok_ = true;
  return true;
}

void SmallCholesky::solve_in_place(Eigen::Ref<Eigen::VectorXd> b) const {
  if (!ok_) {
    b.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  const Eigen::Index n = b.size();
  // L y = b
  for (Eigen::Index i = 0; i < n; ++i) {
    double s = b[i];
    for (Eigen::Index p = 0; p < i; ++p) s -= L_(i, p) * b[p];
    b[i] = s / L_(i, i);
  }
  // Lᵀ x = y
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (Eigen::Index p = i + 1; p < n; ++p) s -= L_(p, i) * b[p];
    b[i] = s / L_(i, i);
  }
}

}  // namespace psmc
