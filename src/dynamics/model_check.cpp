// The checks of a robot Model that need its dynamics: M(q) positive definite, the uniqueness
// condition of docs/method.md §2, the fastest mode of the plant eq. (3)–(5) at rest.
#include "psmc/dynamics/model_check.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <sstream>
#include <utility>

#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/model/model_key.hpp"

namespace psmc {

namespace {

std::string joint_label(const Model& m, int i) {
  return "joint " + std::to_string(i + 1) + " ('" + m.links[i].joint_name + "')";
}

// A problem found: thrown at once by require_valid_model, collected by check_model.
struct Problems {
  bool first_only;
  std::vector<std::string>& list;
  void operator()(std::string message) {
    if (first_only) throw ModelError(message);
    list.push_back(std::move(message));
  }
};

void check_vector(const Model& m, const Eigen::VectorXd& v, const char* name, bool strictly_positive, Problems& problem) {
  if (v.size() != m.k) {
    problem(m.source + ": " + name + " has " + std::to_string(v.size()) + " entries, expected " +
            std::to_string(m.k) + " (one per joint)");
    return;
  }
  for (int i = 0; i < m.k; ++i) {
    const bool bad = !std::isfinite(v[i]) || (strictly_positive ? v[i] <= 0.0 : v[i] < 0.0);
    if (bad)
      problem(m.source + ": " + joint_label(m, i) + ": " + name + " must be " + (strictly_positive ? "> 0" : ">= 0") +
              " and finite, got " + std::to_string(v[i]));
  }
}

// The actuator limits: each vector empty (no limit) or of k entries; tau_m_max, dtheta_max > 0
// (+∞ allowed), 0 ≤ dtheta_knee < dtheta_max where the speed limit is finite.
void check_motor_limits(const Model& m, Problems& problem) {
  for (auto [v, name] : {std::pair{&m.tau_m_max, "motor_torque_limit"}, {&m.dtheta_max, "motor_speed_limit"},
                         {&m.dtheta_knee, "motor_speed_knee"}})
    if (v->size() != 0 && v->size() != m.k)
      return problem(m.source + ": " + name + " has " + std::to_string(v->size()) + " entries, expected " +
                     std::to_string(m.k) + " (one per joint) or none");
  for (int i = 0; i < m.k; ++i) {
    if (m.tau_m_max.size() && !(m.tau_m_max[i] > 0.0))
      problem(m.source + ": " + joint_label(m, i) + ": motor_torque_limit must be > 0, got " + std::to_string(m.tau_m_max[i]));
    const double w = m.dtheta_max.size() ? m.dtheta_max[i] : INFINITY;
    if (!(w > 0.0))
      problem(m.source + ": " + joint_label(m, i) + ": motor_speed_limit must be > 0, got " + std::to_string(w));
    if (m.dtheta_knee.size() && std::isfinite(w) && !(m.dtheta_knee[i] >= 0.0 && m.dtheta_knee[i] < w))
      problem(m.source + ": " + joint_label(m, i) + ": motor_speed_knee must be in [0, motor_speed_limit), got " +
              std::to_string(m.dtheta_knee[i]));
  }
}

// ‖∂g/∂q‖₂ of a symmetric matrix = largest absolute eigenvalue.
double spectral_norm_sym(const Eigen::MatrixXd& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A, Eigen::EigenvaluesOnly);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace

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

FastestMode find_fastest_mode(const Model& model, int samples, bool with_vectors) {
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
    // (the Schur form, so the eigenvalues, is the same with or without the vectors)
    es.compute(A, with_vectors);
    const Eigen::VectorXcd s = es.eigenvalues();
    r.rate = std::max(r.rate, s.cwiseAbs().maxCoeff());
    int i_max = 0;
    const double w = s.imag().cwiseAbs().maxCoeff(&i_max);
    if (r.samples == 0 || w > r.frequency) {
      r.frequency = w;
      r.q = q;
      if (!with_vectors) {
        ++r.samples;
        return;
      }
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

namespace {

// Every check of check_model in require_valid_model's order; the fastest mode only with_fastest.
void check(const Model& m, int uniqueness_samples, Problems problem, bool with_fastest, ModelReport& r,
           const ScaledModelCheck* scaled = nullptr) {
  if (m.k <= 0 || static_cast<int>(m.links.size()) != m.k) {
    // nothing else can be indexed
    problem(m.source + ": the model has " + std::to_string(m.links.size()) + " links for k = " + std::to_string(m.k));
    return;
  }
  if (!m.gravity.allFinite()) problem(m.source + ": gravity must be finite");
  for (int i = 0; i < m.k; ++i) {
    const Link& L = m.links[i];
    const std::string where = m.source + ": body '" + L.body_name + "' (" + joint_label(m, i) + ")";
    // each merged body: mass >= 0, inertia PSD with the triangle inequality; zero mass or zero
    // inertia alone is a valid body (a point mass, a massless frame), both at once is not
    if (!std::isfinite(L.mass) || L.mass < 0.0)
      problem(where + ": mass must be >= 0 and finite [kg], got " + std::to_string(L.mass));
    if (!L.com.allFinite() || !L.p0.allFinite() || !L.R0.allFinite() || !L.inertia.allFinite()) {
      // the inertia checks below need finite values
      problem(where + ": non-finite geometry or inertia");
      continue;
    }
    if (std::fabs(L.axis.norm() - 1.0) > 1e-9) problem(where + ": joint axis must be a unit vector");
    if ((L.inertia - L.inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + L.inertia.cwiseAbs().maxCoeff()))
      problem(where + ": inertia must be symmetric");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(L.inertia, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d ev = es.eigenvalues();
    const double slack = 1e-12 * ev.cwiseAbs().sum();
    if (ev.minCoeff() < -slack) problem(where + ": inertia must be positive semi-definite (principal moments >= 0)");
    if (ev[0] + ev[1] < ev[2] - slack)
      problem(where + ": principal moments violate the triangle inequality (I1 + I2 >= I3)");
    if (L.mass == 0.0 && L.inertia.isZero(0.0))
      problem(where + ": the body has no mass and no inertia, so the mass matrix M(q) would be singular; "
                      "expected mass > 0 or a non-zero inertia");
  }
  check_vector(m, m.K_t, "K_t", true, problem);
  check_vector(m, m.D_t, "D_t", false, problem);
  check_vector(m, m.B, "B", true, problem);
  check_vector(m, m.D_m, "D_m", false, problem);
  check_vector(m, m.Gamma, "torque_limit", true, problem);
  check_motor_limits(m, problem);
  if (m.q_min.size() != m.k || m.q_max.size() != m.k) {
    problem(m.source + ": joint ranges must have k entries");
  } else {
    for (int i = 0; i < m.k; ++i)
      if (!std::isfinite(m.q_min[i]) || !std::isfinite(m.q_max[i]) || !(m.q_min[i] < m.q_max[i]))
        problem(m.source + ": " + joint_label(m, i) + ": range must be finite with lower < upper");
  }
  // the dynamics need valid sizes and values
  if (!r.problems.empty()) return;
  // M(q) positive definite over the joint range (a point mass on the axis of the last joint
  // passes every per-body check but leaves that joint without inertia)
  // (a scaled base model's bound decides without the samples: ScaledModelCheck)
  const bool mass_by_bound = scaled && uniqueness_samples == 4096 && scaled->mass_matrix_ok(m);
  if (!mass_by_bound) r.mass = check_mass_matrix(m, std::min(uniqueness_samples, 512));
  const MassMatrixReport& mr = r.mass;
  if (!mass_by_bound && !mr.ok()) {
    std::ostringstream s;
    s << m.source << ": the mass matrix M(q) is singular at q = [" << mr.q_worst.transpose() << "] (smallest eigenvalue "
      << mr.lambda_min << " kg m^2 against the largest " << mr.lambda_max << "): " << joint_label(m, mr.joint)
      << " carries (with the links after it) no inertia about its axis there, e.g. only a point mass on the axis or "
         "a massless body; expected M(q) positive definite over the joint range (give body '"
      << m.links[mr.joint].body_name << "' a mass off the axis or an inertia about it)";
    problem(s.str());
  }
  // uniqueness of q̄ (docs/method.md §2): λ_min(K_t) > max ‖∂g/∂q‖₂ over the joint range
  const bool unique_by_bound = scaled && uniqueness_samples == 4096 && scaled->uniqueness_ok(m);
  if (!unique_by_bound) r.uniqueness = check_uniqueness(m, uniqueness_samples);
  const UniquenessReport& u = r.uniqueness;
  if (!unique_by_bound && !u.ok()) {
    std::ostringstream s;
    s << m.source << ": the equivalent link position is not guaranteed unique (docs/method.md §2): lambda_min(K_t) = "
      << u.lambda_min_K_t << " N m/rad but max ||dg/dq||_2 = " << u.max_dgdq_norm << " N m/rad at q = ["
      << u.q_worst.transpose() << "]; short by " << -u.margin()
      << " N m/rad (stiffen the transmissions or lighten the links)";
    problem(s.str());
  }
  // the fastest mode of the plant (plant.hpp's default integration step) needs M⁻¹
  if (with_fastest && mr.ok()) r.fastest = find_fastest_mode(m);
}

}  // namespace

ModelReport check_model(const Model& model, int uniqueness_samples) {
  ModelReport r;
  check(model, uniqueness_samples, Problems{false, r.problems}, true, r);
  return r;
}

void require_valid_model(const Model& model, int uniqueness_samples, const ScaledModelCheck* scaled) {
  ModelReport r;
  check(model, uniqueness_samples, Problems{true, r.problems}, false, r, scaled);
}

ScaledModelCheck::ScaledModelCheck(const Model& base) : base_(base) {
  const int k = base.k;
  ratio_min_ = check_mass_matrix(base, 512).ratio_min;
  // ∂g_i/∂q of link i alone: the model with every other link's mass zero
  std::vector<Model> alone(static_cast<std::size_t>(k), base);
  std::vector<Data> data;
  for (int i = 0; i < k; ++i) {
    for (int j = 0; j < k; ++j)
      if (j != i) alone[static_cast<std::size_t>(i)].links[static_cast<std::size_t>(j)].mass = 0.0;
    data.emplace_back(alone[static_cast<std::size_t>(i)]);
  }
  link_norms_.resize(k, 4096);
  Eigen::Index s = 0;
  for_each_sampled_pose(base, 4096, [&](const Eigen::VectorXd& q) {
    if (s >= link_norms_.cols()) link_norms_.conservativeResize(Eigen::NoChange, s + 1);  // the corners of k > 12
    for (int i = 0; i < k; ++i) {
      gravity_and_jacobian(alone[static_cast<std::size_t>(i)], data[static_cast<std::size_t>(i)], q);
      link_norms_(i, s) = spectral_norm_sym(data[static_cast<std::size_t>(i)].dgdq);
    }
    ++s;
  });
  link_norms_.conservativeResize(Eigen::NoChange, s);
}

bool ScaledModelCheck::factors(const Model& m, Eigen::VectorXd& f, Eigen::VectorXd& b) const {
  return link_scale_factors(base_, m, f, b);
}

bool ScaledModelCheck::mass_matrix_ok(const Model& m) const {
  Eigen::VectorXd f, b;
  if (!factors(m, f, b)) return false;
  const double lo = std::min(f.minCoeff(), b.minCoeff()), hi = std::max(f.maxCoeff(), b.maxCoeff());
  return lo / hi * ratio_min_ > 2.0 * MassMatrixReport::singular_ratio;
}

bool ScaledModelCheck::uniqueness_ok(const Model& m) const {
  Eigen::VectorXd f, b;
  if (!factors(m, f, b) || m.K_t.size() != base_.k) return false;
  const double bound = (f.transpose() * link_norms_).maxCoeff();
  // a relative margin far above the round-off of the sums and of the eigenvalues
  return m.K_t.minCoeff() > bound * (1.0 + 1e-9) + 1e-12;
}

std::shared_ptr<const ScaledModelCheck> scaled_model_check(const Model& base) {
  // the fields ScaledModelCheck reads: the geometry, inertias, ranges and gravity
  return once_per_model<ScaledModelCheck>(base, false);
}

}  // namespace psmc
