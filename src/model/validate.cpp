// Model validation and the uniqueness condition of docs/method.md §2.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <functional>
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

void for_each_sampled_pose(const Model& model, int samples, const std::function<void(const Eigen::VectorXd&)>& f) {
  Eigen::VectorXd q(model.k);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int n = 0;
  // centre and every corner of the range box (up to 2^10), then pseudo-random samples
  f(0.5 * (model.q_min + model.q_max));
  ++n;
  if (model.k <= 10) {
    for (long c = 0; c < (1L << model.k); ++c, ++n) {
      for (int i = 0; i < model.k; ++i) q[i] = (c >> i) & 1 ? model.q_max[i] : model.q_min[i];
      f(q);
    }
  }
  for (; n < samples; ++n) {
    for (int i = 0; i < model.k; ++i) q[i] = model.q_min[i] + u(rng) * (model.q_max[i] - model.q_min[i]);
    f(q);
  }
}

MassMatrixReport check_mass_matrix(const Model& model, int samples) {
  MassMatrixReport r;
  Data data(model);
  for_each_sampled_pose(model, samples, [&](const Eigen::VectorXd& q) {
    crba(model, data, q);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(data.M);
    const double lo = es.eigenvalues()[0], hi = es.eigenvalues()[model.k - 1];
    const double ratio = hi > 0.0 ? lo / hi : -1.0;
    if (r.samples == 0 || ratio < r.ratio_min) {
      r.ratio_min = ratio;
      r.lambda_min = lo;
      r.lambda_max = hi;
      r.q_worst = q;
      // the joint that dominates the eigenvector of the smallest eigenvalue
      es.eigenvectors().col(0).cwiseAbs().maxCoeff(&r.joint);
    }
    ++r.samples;
  });
  return r;
}

FastestMode find_fastest_mode(const Model& model, int samples) {
  const int k = model.k;
  FastestMode r;
  if (k <= 0) return r;
  Data data(model);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4 * k, 4 * k);
  Eigen::MatrixXd Minv(k, k);
  const Eigen::MatrixXd K = model.K_t.asDiagonal(), Dt = model.D_t.asDiagonal();
  const Eigen::VectorXd Binv = model.B.cwiseInverse();
  A.block(0, 2 * k, 2 * k, 2 * k).setIdentity();
  // motor rows (eq. 4): do not depend on the pose
  A.block(3 * k, 0, k, k) = Binv.asDiagonal() * K;
  A.block(3 * k, k, k, k) = -(Binv.asDiagonal() * K);
  A.block(3 * k, 2 * k, k, k) = Binv.asDiagonal() * Dt;
  A.block(3 * k, 3 * k, k, k) = -(Binv.asDiagonal() * (Dt + Eigen::MatrixXd(model.D_m.asDiagonal())));
  Eigen::EigenSolver<Eigen::MatrixXd> es(4 * k);
  for_each_sampled_pose(model, samples, [&](const Eigen::VectorXd& q) {
    // link rows (eq. 3) with M⁻¹ and ∂g/∂q at q
    crba(model, data, q);
    gravity_and_jacobian(model, data, q);
    Minv = data.M.llt().solve(Eigen::MatrixXd::Identity(k, k));
    A.block(2 * k, 0, k, k) = -Minv * (K + data.dgdq);
    A.block(2 * k, k, k, k) = Minv * K;
    A.block(2 * k, 2 * k, k, k) = -Minv * Dt;
    A.block(2 * k, 3 * k, k, k) = Minv * Dt;
    es.compute(A, true);
    const Eigen::VectorXcd s = es.eigenvalues();
    r.rate = std::max(r.rate, s.cwiseAbs().maxCoeff());
    int i_max = 0;
    const double w = s.imag().cwiseAbs().maxCoeff(&i_max);
    if (r.samples == 0 || w > r.frequency) {
      r.frequency = w;
      r.q = q;
      // the joint whose q or θ moves most in that mode
      const Eigen::VectorXd v = es.eigenvectors().col(i_max).head(2 * k).cwiseAbs();
      const Eigen::VectorXd per_joint = v.head(k).cwiseMax(v.tail(k));
      per_joint.maxCoeff(&r.joint);
    }
    ++r.samples;
  });
  return r;
}

UniquenessReport check_uniqueness(const Model& model, int samples) {
  UniquenessReport r;
  r.lambda_min_K_t = model.K_t.minCoeff();
  Data data(model);
  for_each_sampled_pose(model, samples, [&](const Eigen::VectorXd& qs) {
    gravity_and_jacobian(model, data, qs);
    const double n = spectral_norm_sym(data.dgdq);
    if (n > r.max_dgdq_norm || r.samples == 0) {
      r.max_dgdq_norm = n;
      r.q_worst = qs;
    }
    ++r.samples;
  });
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
    // each merged body: mass >= 0, inertia PSD with the triangle inequality; zero mass or zero
    // inertia alone is a valid body (a point mass, a massless frame), both at once is not
    if (!std::isfinite(L.mass) || L.mass < 0.0)
      throw ModelError(where + ": mass must be >= 0 and finite [kg], got " + std::to_string(L.mass));
    if (!L.com.allFinite() || !L.p0.allFinite() || !L.R0.allFinite() || !L.inertia.allFinite())
      throw ModelError(where + ": non-finite geometry or inertia");
    if (std::fabs(L.axis.norm() - 1.0) > 1e-9) throw ModelError(where + ": joint axis must be a unit vector");
    if ((L.inertia - L.inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + L.inertia.cwiseAbs().maxCoeff()))
      throw ModelError(where + ": inertia must be symmetric");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(L.inertia, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d ev = es.eigenvalues();
    const double slack = 1e-12 * ev.cwiseAbs().sum();
    if (ev.minCoeff() < -slack) throw ModelError(where + ": inertia must be positive semi-definite (principal moments >= 0)");
    if (ev[0] + ev[1] < ev[2] - slack)
      throw ModelError(where + ": principal moments violate the triangle inequality (I1 + I2 >= I3)");
    if (L.mass == 0.0 && L.inertia.isZero(0.0))
      throw ModelError(where + ": the body has no mass and no inertia, so the mass matrix M(q) would be singular; "
                               "expected mass > 0 or a non-zero inertia");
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
  // M(q) positive definite over the joint range (a point mass on the axis of the last joint
  // passes every per-body check but leaves that joint without inertia)
  const MassMatrixReport mr = check_mass_matrix(m, std::min(uniqueness_samples, 512));
  if (!mr.ok()) {
    std::ostringstream s;
    s << m.source << ": the mass matrix M(q) is singular at q = [" << mr.q_worst.transpose() << "] (smallest eigenvalue "
      << mr.lambda_min << " kg m^2 against the largest " << mr.lambda_max << "): " << joint_label(m, mr.joint)
      << " carries (with the links after it) no inertia about its axis there, e.g. only a point mass on the axis or "
         "a massless body; expected M(q) positive definite over the joint range (give body '"
      << m.links[mr.joint].body_name << "' a mass off the axis or an inertia about it)";
    throw ModelError(s.str());
  }
  // uniqueness of q̄ (docs/method.md §2): λ_min(K_t) > max ‖∂g/∂q‖₂ over the joint range
  const UniquenessReport u = check_uniqueness(m, uniqueness_samples);
  if (!u.ok()) {
    std::ostringstream s;
    s << m.source << ": the equivalent link position is not guaranteed unique (docs/method.md §2): lambda_min(K_t) = "
      << u.lambda_min_K_t << " N m/rad but max ||dg/dq||_2 = " << u.max_dgdq_norm << " N m/rad at q = ["
      << u.q_worst.transpose() << "]; short by " << -u.margin()
      << " N m/rad (stiffen the transmissions or lighten the links)";
    throw ModelError(s.str());
  }
  m.max_dgdq_norm = u.max_dgdq_norm;
  m.J_U_min = u.margin();
  // the fastest mode of the plant, for the default integration step (plant.hpp)
  const FastestMode fm = find_fastest_mode(m);
  m.fastest_mode_frequency = fm.frequency;
  m.fastest_mode_rate = fm.rate;
  m.fastest_mode_joint = fm.joint;
}

}  // namespace psmc
