// Model validation and the uniqueness condition of spec §2.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <sstream>

#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/model/model.hpp"

namespace psmc {

namespace {

std::string joint_label(const Model& m, int i) {
  return "joint " + std::to_string(i + 1) + " ('" + m.links[i].joint_name + "')";
}

void check_vector(const Model& m, const Eigen::VectorXd& v, const char* name, bool strictly_positive) {
  if (v.size() != m.k)
    throw ModelError(m.source + ": " + name + " has " + std::to_string(v.size()) + " entries, expected " +
                     std::to_string(m.k) + " (one per joint)");
  for (int i = 0; i < m.k; ++i) {
    const bool bad = !std::isfinite(v[i]) || (strictly_positive ? v[i] <= 0.0 : v[i] < 0.0);
    if (bad)
      throw ModelError(m.source + ": " + joint_label(m, i) + ": " + name + " must be " +
                       (strictly_positive ? "> 0" : ">= 0") + " and finite, got " + std::to_string(v[i]));
  }
}

// ‖∂g/∂q‖₂ of a symmetric matrix = largest absolute eigenvalue.
double spectral_norm_sym(const Eigen::MatrixXd& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A, Eigen::EigenvaluesOnly);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace

UniquenessReport check_uniqueness(const Model& model, int samples) {
  UniquenessReport r;
  r.lambda_min_K_t = model.K_t.minCoeff();
  Data data(model);
  Eigen::VectorXd q(model.k);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto evaluate = [&](const Eigen::VectorXd& qs) {
    gravity_and_jacobian(model, data, qs);
    const double n = spectral_norm_sym(data.dgdq);
    if (n > r.max_dgdq_norm || r.samples == 0) {
      r.max_dgdq_norm = n;
      r.q_worst = qs;
    }
    ++r.samples;
  };
  // centre and every corner of the range box (up to 2^10), then pseudo-random samples
  evaluate(0.5 * (model.q_min + model.q_max));
  if (model.k <= 10) {
    for (long c = 0; c < (1L << model.k); ++c) {
      for (int i = 0; i < model.k; ++i) q[i] = (c >> i) & 1 ? model.q_max[i] : model.q_min[i];
      evaluate(q);
    }
  }
  while (r.samples < samples) {
    for (int i = 0; i < model.k; ++i) q[i] = model.q_min[i] + u(rng) * (model.q_max[i] - model.q_min[i]);
    evaluate(q);
  }
  return r;
}

void validate_model(Model& m, int uniqueness_samples) {
  if (m.k <= 0 || static_cast<int>(m.links.size()) != m.k)
    throw ModelError(m.source + ": the model has " + std::to_string(m.links.size()) + " links for k = " +
                     std::to_string(m.k));
  if (!m.gravity.allFinite()) throw ModelError(m.source + ": gravity must be finite");
  for (int i = 0; i < m.k; ++i) {
    const Link& L = m.links[i];
    const std::string where = m.source + ": body '" + L.body_name + "' (" + joint_label(m, i) + ")";
    if (!std::isfinite(L.mass) || L.mass <= 0.0) throw ModelError(where + ": mass must be > 0, got " + std::to_string(L.mass));
    if (!L.com.allFinite() || !L.p0.allFinite() || !L.R0.allFinite() || !L.inertia.allFinite())
      throw ModelError(where + ": non-finite geometry or inertia");
    if (std::fabs(L.axis.norm() - 1.0) > 1e-9) throw ModelError(where + ": joint axis must be a unit vector");
    if ((L.inertia - L.inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + L.inertia.cwiseAbs().maxCoeff()))
      throw ModelError(where + ": inertia must be symmetric");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(L.inertia, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d ev = es.eigenvalues();
    if (ev.minCoeff() <= 0.0) throw ModelError(where + ": inertia must be positive definite");
    if (ev[0] + ev[1] < ev[2] * (1.0 - 1e-12))
      throw ModelError(where + ": principal moments violate the triangle inequality (I1 + I2 >= I3)");
  }
  check_vector(m, m.K_t, "K_t", true);
  check_vector(m, m.D_t, "D_t", false);
  check_vector(m, m.B, "B", true);
  check_vector(m, m.D_m, "D_m", false);
  check_vector(m, m.Gamma, "torque_limit", true);
  if (m.q_min.size() != m.k || m.q_max.size() != m.k) throw ModelError(m.source + ": joint ranges must have k entries");
  for (int i = 0; i < m.k; ++i)
    if (!std::isfinite(m.q_min[i]) || !std::isfinite(m.q_max[i]) || !(m.q_min[i] < m.q_max[i]))
      throw ModelError(m.source + ": " + joint_label(m, i) + ": range must be finite with lower < upper");
  // uniqueness of q̄ (spec §2): λ_min(K_t) > max ‖∂g/∂q‖₂ over the joint range
  const UniquenessReport u = check_uniqueness(m, uniqueness_samples);
  if (!u.ok()) {
    std::ostringstream s;
    s << m.source << ": the equivalent link position is not guaranteed unique (spec §2): lambda_min(K_t) = "
      << u.lambda_min_K_t << " N m/rad but max ||dg/dq||_2 = " << u.max_dgdq_norm << " N m/rad at q = ["
      << u.q_worst.transpose() << "]; short by " << -u.margin()
      << " N m/rad (stiffen the transmissions or lighten the links)";
    throw ModelError(s.str());
  }
  m.max_dgdq_norm = u.max_dgdq_norm;
  m.J_U_min = u.margin();
}

}  // namespace psmc
