#pragma once
// Random serial chains for cross-checks (MuJoCo, KDL): header-only and self-contained.
//
// psmc::test::random_chain(k, seed) returns a validated Model with
//   - random unit joint axes, random joint-frame orientations R0 and origins p0 (|p0_i| ≤ 0.3√3 m),
//   - masses in [0.2, 3] kg, CoMs in [−0.2, 0.2]³ m,
//   - inertias of solid boxes (edges 0.02–0.3 m) in random orientations, so the principal
//     moments satisfy the triangle inequality strictly,
//   - actuators K_t ∈ [50, 300], D_t ∈ [0.5, 3], B ∈ [0.05, 1], D_m ∈ [0.1, 2], Γ ∈ [10, 50],
//     ranges [−π, π]; K_t is doubled until require_valid_model() accepts the uniqueness bound of docs/method.md §2.
// Same (k, seed) → same model (std::mt19937_64; libstdc++'s distributions).
// random_chain(k, seed, ActuatorDraw::wide): the same chain with K_t log-uniform in [50, 5000] and
// B log-uniform in [0.005, 2] (the gain design's test range); the default draw is unchanged.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/errors.hpp"
#include "psmc/model/model.hpp"

namespace psmc::test {

namespace detail {

// Uniformly distributed rotation (normalised Gaussian quaternion).
inline Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q.toRotationMatrix();
}

// Uniformly distributed unit vector.
inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(n(rng), n(rng), n(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

inline Eigen::Vector3d random_box(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Eigen::Vector3d(u(rng), u(rng), u(rng));
}

}  // namespace detail

/// How random_chain draws K_t and B (see the file comment).
enum class ActuatorDraw { narrow, wide };

/// The same draw as random_chain, not validated: for the rigid-body algorithms alone on long
/// chains (k up to 64), where the uniqueness bound is beside the point and its check is slow.
inline Model random_chain_unchecked(int k, std::uint64_t seed, ActuatorDraw draw = ActuatorDraw::narrow) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };

  Model m;
  m.name = "random" + std::to_string(k) + "_" + std::to_string(seed);
  m.source = "random_chain(" + std::to_string(k) + ", " + std::to_string(seed) + ")";
  m.k = k;
  m.links.resize(k);
  for (int i = 0; i < k; ++i) {
    Link& L = m.links[i];
    L.joint_name = "j" + std::to_string(i + 1);
    L.body_name = "b" + std::to_string(i + 1);
    L.R0 = detail::random_rotation(rng);
    L.p0 = i == 0 ? Eigen::Vector3d::Zero() : detail::random_box(rng, -0.3, 0.3);
    L.axis = detail::random_unit(rng);
    L.mass = uniform(0.2, 3.0);
    L.com = detail::random_box(rng, -0.2, 0.2);
    // solid box with edges (a, b, c): I = m/12 diag(b²+c², a²+c², a²+b²), then rotated
    const Eigen::Vector3d e = detail::random_box(rng, 0.02, 0.3);
    const Eigen::Vector3d d = L.mass / 12.0 * Eigen::Vector3d(e[1] * e[1] + e[2] * e[2], e[0] * e[0] + e[2] * e[2],
                                                             e[0] * e[0] + e[1] * e[1]);
    const Eigen::Matrix3d Q = detail::random_rotation(rng);
    const Eigen::Matrix3d I = Q * d.asDiagonal() * Q.transpose();
    L.inertia = 0.5 * (I + I.transpose());
  }
  m.K_t.resize(k);
  m.D_t.resize(k);
  m.B.resize(k);
  m.D_m.resize(k);
  m.Gamma.resize(k);
  for (int i = 0; i < k; ++i) {
    const bool wide = draw == ActuatorDraw::wide;
    m.K_t[i] = wide ? std::exp(uniform(std::log(50.0), std::log(5000.0))) : uniform(50.0, 300.0);
    m.D_t[i] = uniform(0.5, 3.0);
    m.B[i] = wide ? std::exp(uniform(std::log(0.005), std::log(2.0))) : uniform(0.05, 1.0);
    m.D_m[i] = uniform(0.1, 2.0);
    m.Gamma[i] = uniform(10.0, 50.0);
  }
  const double pi = 3.14159265358979323846;
  m.q_min = Eigen::VectorXd::Constant(k, -pi);
  m.q_max = Eigen::VectorXd::Constant(k, pi);
  return m;
}

/// A random k-joint revolute chain with actuators, validated (see the file comment).
/// Throws ModelError if no stiffness scaling makes it valid (does not happen for k ≤ 10).
inline Model random_chain(int k, std::uint64_t seed, ActuatorDraw draw = ActuatorDraw::narrow) {
  Model m = random_chain_unchecked(k, seed, draw);

  // stiffen until the equivalent position is unique (docs/method.md §2)
  for (int attempt = 0;; ++attempt) {
    try {
      require_valid_model(m);
      return m;
    } catch (const ModelError&) {
      if (attempt >= 30) throw;
      m.K_t *= 2.0;
    }
  }
}

}  // namespace psmc::test
