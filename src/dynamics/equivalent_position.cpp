// Equivalent link position q̄ by Newton–Raphson, eq. (7)–(9).
#include "psmc/dynamics/equivalent_position.hpp"

#include <cmath>

#include "psmc/errors.hpp"

namespace psmc {

void validate_qbar_options(const QbarOptions& o) {
  if (!(o.tolerance > 0.0) || !(o.residual_tolerance > 0.0) || o.r_max < 1 || o.r_max > 100)
    throw InputError("", "qbar", "tolerances must be > 0 and r_max in [1, 100]");
}

QbarData::QbarData(const Model& model)
    : dyn(model),
      qbar(Eigen::VectorXd::Zero(model.k)),
      dqbar(Eigen::VectorXd::Zero(model.k)),
      g(Eigen::VectorXd::Zero(model.k)),
      residual(Eigen::VectorXd::Zero(model.k)),
      step(Eigen::VectorXd::Zero(model.k)),
      J_U(Eigen::MatrixXd::Identity(model.k, model.k)),
      J_llt(model.k),
      qbar_factored(Eigen::VectorXd::Zero(model.k)) {
  J_llt.compute(J_U);
}

void reset_qbar(QbarData& qd, const VecRef& theta) {
  qd.qbar = theta;
  qd.dqbar.setZero();
  qd.iterations = 0;
  qd.at_factored = false;
  qd.kinematics_at_qbar = false;
}

const SmallCholesky& factor_mass_at_qbar(const Model& model, QbarData& qd) {
  // the rotations of the last solve are at q̄; without one, M from q̄ itself
  qd.dyn.M_llt.compute(qd.kinematics_at_qbar ? crba_at_last(model, qd.dyn) : crba(model, qd.dyn, qd.qbar));
  return qd.dyn.M_llt;
}

namespace {

// r = g − K_t (θ − q̄) with g = g(q̄) already known, the gradient of the potential ∂U/∂q (eq. 6); returns ‖r‖∞.
double residual_with(const Model& model, QbarData& qd, const VecRef& theta, const Eigen::VectorXd& g) {
  qd.residual.array() = g.array() - model.K_t.array() * (theta - qd.qbar).array();
  return qd.residual.lpNorm<Eigen::Infinity>();
}

// the same after evaluating g(q̄)
double residual_at(const Model& model, QbarData& qd, const VecRef& theta) {
  return residual_with(model, qd, theta, gravity(model, qd.dyn, qd.qbar));
}

// J_U = K_t + ∂g/∂q at q̄ (eq. 8), factored; false if not positive definite or non-finite.
// Requires residual_at() to have been called at the current q̄ (reuses its kinematics).
bool factor_J_U(const Model& model, QbarData& qd) {
  gravity_jacobian_at_last(model, qd.dyn);
  qd.J_U = qd.dyn.dgdq;
  qd.J_U.diagonal() += model.K_t;
  return qd.J_llt.compute(qd.J_U);
}

}  // namespace

bool solve_qbar(const Model& model, QbarData& qd, const VecRef& theta, const VecRef& dtheta, const QbarOptions& opt) {
  qd.iterations = 0;
  qd.converged = false;
  // warm start at the q̄ of the last call: its g(q̄) and J_U(q̄) factor still hold
  bool factored = qd.at_factored && qd.qbar == qd.qbar_factored;
  double r_norm = factored ? residual_with(model, qd, theta, qd.g) : residual_at(model, qd, theta);
  while (std::isfinite(r_norm)) {
    if (r_norm <= opt.residual_tolerance) {
      qd.converged = true;
      break;
    }
    if (qd.iterations >= opt.r_max) break;
    if (!factored && !factor_J_U(model, qd)) break;
    // Newton step (eq. 7): q̄_j = q̄_{j−1} − J_U^{-1} r
    qd.step = qd.residual;
    qd.J_llt.solve_in_place(qd.step);
    qd.qbar -= qd.step;
    ++qd.iterations;
    r_norm = residual_at(model, qd, theta);
    factored = false;
    if (qd.step.lpNorm<Eigen::Infinity>() < opt.tolerance) {
      qd.converged = std::isfinite(r_norm);
      break;
    }
  }
  qd.residual_norm = qd.residual.lpNorm<Eigen::Infinity>();
  // q̄̇ = J_U^{-1}(q̄) K_t θ̇   (eq. 9), with J_U at the returned q̄
  if (!factored) {
    qd.g = qd.dyn.g;
    if (!factor_J_U(model, qd)) qd.converged = false;
  }
  qd.dqbar.array() = model.K_t.array() * dtheta.array();
  qd.J_llt.solve_in_place(qd.dqbar);
  if (!std::isfinite(qd.residual_norm) || !qd.dqbar.allFinite()) qd.converged = false;
  // what the next call may reuse
  qd.at_factored = qd.J_llt.ok() && qd.g.allFinite();
  qd.qbar_factored = qd.qbar;
  qd.kinematics_at_qbar = true;
  return qd.converged;
}

}  // namespace psmc
