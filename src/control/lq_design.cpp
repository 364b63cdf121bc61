// LQ design of the torque loop (docs/method.md §5, paper eq. 22–30); the Riccati equation is
// solved by psmc/math/care.hpp.
#include "psmc/control/lq_design.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "psmc/errors.hpp"
#include "psmc/math/format.hpp"

namespace psmc {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

using detail::fmt;
using detail::size_str;

// The weight a failure of the Riccati stage is about: Q (its weights, or the detectability of
// (Q^{1/2}, Ā + μI)), R, or none.
LqWeight weight_of(CareFailure reason) {
  switch (reason) {
    case CareFailure::q_not_symmetric:
    case CareFailure::q_not_psd:
    case CareFailure::not_detectable: return LqWeight::q;
    case CareFailure::r_not_symmetric:
    case CareFailure::r_not_pd: return LqWeight::r;
    default: return LqWeight::none;
  }
}

}  // namespace

void validate_lq_weights(const LqWeights& w) {
  // Q = diag(q_phi, q_dphi, q_tauI) and R = r positive definite, μ ≥ 0 (eq. 29–30)
  if (!(w.q_phi > 0 && w.q_dphi > 0 && w.q_tauI > 0 && w.r > 0 && w.mu >= 0 &&
        std::isfinite(w.q_phi + w.q_dphi + w.q_tauI + w.r + w.mu)))
    throw InputError("", "lq", "weights q_phi, q_dphi, q_tauI, r must be > 0 and mu >= 0, all finite");
}

LqDesign design_lq(const VectorXd& K_t, const VectorXd& D_t, const VectorXd& B, const MatrixXd& Q,
                   const MatrixXd& R, double mu) {
  // the name the Riccati solver's messages start with (LqDesignError adds the same)
  const std::string where = "design_lq";
  const Index k = K_t.size();
  // Sizes: K_t, D_t, B [k], Q [3k×3k], R [k×k].
  if (k < 1 || D_t.size() != k || B.size() != k || Q.rows() != 3 * k || Q.cols() != 3 * k ||
      R.rows() != k || R.cols() != k)
    throw LqDesignError(LqWeight::none, "sizes mismatch: K_t " + std::to_string(K_t.size()) + ", D_t " +
                      std::to_string(D_t.size()) + ", B " + std::to_string(B.size()) + ", Q " +
                      size_str(Q) + ", R " + size_str(R) + " (expected k, k, k, 3k×3k, k×k with k ≥ 1)");
  if (!K_t.allFinite() || !D_t.allFinite() || !B.allFinite() || !Q.allFinite() || !R.allFinite() ||
      !std::isfinite(mu))
    throw LqDesignError(LqWeight::none, "non-finite input (NaN or Inf in K_t, D_t, B, Q, R or mu)");
  if (mu < 0.0) throw LqDesignError(LqWeight::mu, "mu = " + fmt(mu) + " must be >= 0 (degree of stability)");
  for (Index j = 0; j < k; ++j) {
    // Motor inertia must be positive (Ǩ = B⁻¹K_t, Ď = B⁻¹D_t).
    if (!(B(j) > 0.0))
      throw LqDesignError(LqWeight::none, "joint " + std::to_string(j + 1) + ": B = " + fmt(B(j)) +
                        " must be positive (motor inertia)");
    // Negative stiffness is unphysical; K_t = 0 is left to the stabilisability test below.
    if (K_t(j) < 0.0)
      throw LqDesignError(LqWeight::none, "joint " + std::to_string(j + 1) + ": K_t = " + fmt(K_t(j)) +
                        " must be positive (transmission stiffness)");
  }
  // The actuator set, for the messages of the Riccati stage.
  const std::string set = " [actuator set K_t = " + fmt(K_t) + ", D_t = " + fmt(D_t) + ", B = " + fmt(B) +
                          ", mu = " + fmt(mu) + "]";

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
    sol = solve_care(A_mu, d.F_bar, Q, R, {where, "(A_bar + mu I, F_bar)", "(Q^{1/2}, A_bar + mu I)"});
  } catch (const CareError& e) {
    // Name the joint whose zero stiffness leaves its integral state τ̃_I uncontrollable.
    std::string hint;
    const bool unstabilisable = e.reason == CareFailure::not_stabilisable;
    for (Index j = 0; j < k && unstabilisable; ++j)
      if (K_t(j) == 0.0)
        hint += " [joint " + std::to_string(j + 1) +
                ": K_t = 0, no stiffness, so its integrated torque error cannot be steered]";
    throw LqDesignError(weight_of(e.reason), e.detail + hint + set);
  }
  d.P = sol.P;
  d.residual = sol.residual;
  d.scaled_residual = sol.scaled_residual;
  d.newton_steps = sol.newton_steps;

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
  // Prescribed degree of stability: every Re λ < −μ (strict, no tolerance).
  for (Index i = 0; i < ev.size(); ++i)
    if (!(ev(i).real() < -mu))
      throw LqDesignError(LqWeight::none, "closed-loop eigenvalue " + fmt(ev(i)) +
                        " violates the degree of stability (Re must be < -mu = " + fmt(-mu) + ")" + set);
  return d;
}

LqDesign design_lq(const VectorXd& K_t, const VectorXd& D_t, const VectorXd& B, const LqWeights& w) {
  const Index k = K_t.size();
  // no joints: nothing to weight (the general overload reports the sizes)
  if (k == 0) return design_lq(K_t, D_t, B, MatrixXd(), MatrixXd(), w.mu);
  // a design is a function of its inputs alone: the last ones are kept per process (every run of
  // a study's grid point builds its controller from the same nominal actuators), keyed by their
  // bits; a design that throws is not kept
  std::string key;
  for (const VectorXd* v : {&K_t, &D_t, &B})
    key.append(reinterpret_cast<const char*>(v->data()), static_cast<std::size_t>(v->size()) * sizeof(double)).push_back('|');
  for (double x : {w.q_phi, w.q_dphi, w.q_tauI, w.r, w.mu}) key.append(reinterpret_cast<const char*>(&x), sizeof x);
  static std::mutex mutex;
  static std::map<std::string, LqDesign> designs;
  {
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = designs.find(key);
    if (it != designs.end()) return it->second;
  }
  // Q = diag(q_phi I_k, q_dphi I_k, q_tauI I_k) [3k×3k], R = r I_k [k×k].
  MatrixXd Q = MatrixXd::Zero(3 * k, 3 * k);
  Q.diagonal().segment(0, k).setConstant(w.q_phi);
  Q.diagonal().segment(k, k).setConstant(w.q_dphi);
  Q.diagonal().segment(2 * k, k).setConstant(w.q_tauI);
  const MatrixXd R = w.r * MatrixXd::Identity(k, k);
  LqDesign d = design_lq(K_t, D_t, B, Q, R, w.mu);
  std::lock_guard<std::mutex> lock(mutex);
  if (designs.size() >= 64) designs.clear();  // a bound on the memory of a long process
  designs.emplace(std::move(key), d);
  return d;
}

}  // namespace psmc
