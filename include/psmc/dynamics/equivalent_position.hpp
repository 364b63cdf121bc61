#pragma once
// Equivalent link position q̄ (eq. 6–9): the link position that balances gravity with the
// spring for the measured motor position θ, g(q̄) = K_t (θ − q̄), found by Newton–Raphson.
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "psmc/dynamics/rigid_body.hpp"

namespace psmc {

/// Stop rule of the Newton–Raphson iteration of eq. (7) (docs/method.md §2).
struct QbarOptions {
  double tolerance = 1e-12;           ///< stop after a Newton step with ‖δ‖∞ below this [rad]
  double residual_tolerance = 1e-12;  ///< or before a step when ‖g(q̄) − K_t(θ − q̄)‖∞ is below this [N m]
  int r_max = 5;                      ///< maximum number of Newton iterations
};

/// Checks QbarOptions (ControllerParams::qbar, YAML `qbar:`): both tolerances > 0, r_max in
/// [1, 100]. Throws InputError("", "qbar", …).
void validate_qbar_options(const QbarOptions& options);

/// Workspace and result of the q̄ solver.
struct QbarData {
  explicit QbarData(const Model& model);
  Data dyn;                   ///< the solver's own dynamics workspace (g, ∂g/∂q, M(q̄)); evaluate nothing else on it
  Eigen::VectorXd qbar;       ///< [k] q̄ (also the warm start of the next call)
  Eigen::VectorXd dqbar;      ///< [k] q̄̇ = J_U^{-1}(q̄) K_t θ̇   (eq. 9)
  Eigen::VectorXd g;          ///< [k] g(q̄) at the returned q̄ [N m]
  Eigen::VectorXd residual;   ///< [k] g(q̄) − K_t (θ − q̄) at the returned q̄
  Eigen::VectorXd step;       ///< [k] last Newton step
  Eigen::MatrixXd J_U;        ///< [k×k] K_t + ∂g/∂q at q̄  (eq. 8)
  SmallCholesky J_llt;        ///< Cholesky of J_U
  /// [k] the q̄ at which g and J_llt were last evaluated (valid when `at_factored` is true).
  /// The next call starting from this q̄ takes its first residual and Newton step from them
  /// instead of evaluating g and ∂g/∂q again: the same numbers, one kinematics pass fewer.
  Eigen::VectorXd qbar_factored;
  bool at_factored = false;
  int iterations = 0;         ///< Newton steps taken by the last call
  double residual_norm = 0.0; ///< ‖residual‖∞ [N m]
  bool converged = false;     ///< false if r_max was reached or J_U was not positive definite
  /// True after solve_qbar: dyn's kinematics are at the returned q̄ (every path of the solver
  /// ends on an evaluation there, or keeps the one it reused), so factor_mass_at_qbar needs no
  /// new sin/cos. reset_qbar clears it.
  bool kinematics_at_qbar = false;
};

/// Solves g(q̄) = K_t(θ − q̄) by eq. (7), warm-started from qd.qbar, then q̄̇ by eq. (9).
/// Stop rule: before each step, q̄ is accepted if the residual ‖r‖∞ is below residual_tolerance
/// (then the step would be below ‖r‖₂/λ_min(J_U), far under tolerance); otherwise one Newton
/// step is taken and counted, until ‖δ‖∞ < tolerance (converged) or r_max steps (not
/// converged unless the residual test passes). No allocation. When qd.qbar is still the q̄ the
/// previous call returned, g(q̄) and the factor of J_U(q̄) it left are reused (bit-identical).
/// On return qd.kinematics_at_qbar is true (factor_mass_at_qbar reuses them).
/// Returns qd.converged.
bool solve_qbar(const Model& model, QbarData& qd, const VecRef& theta, const VecRef& dtheta,
                const QbarOptions& opt = {});

/// Cold start: sets the warm start to θ (docs/method.md §6, n = 0).
void reset_qbar(QbarData& qd, const VecRef& theta);

/// M(q̄) [k×k] at qd.qbar factored into qd.dyn.M_llt (the M⁻¹(q̄) of eq. 31); returns the factor.
/// After solve_qbar it reuses the joint rotations the solve left (qd.kinematics_at_qbar);
/// otherwise it evaluates M at qd.qbar afresh. Either way the same numbers. No allocation.
const SmallCholesky& factor_mass_at_qbar(const Model& model, QbarData& qd);

}  // namespace psmc
