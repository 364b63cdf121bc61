// Pure-data helpers of the robot Model (no dynamics): the poses sampled over its joint ranges, the
// key of a model's fields, the factors of a scaled model.
#include "psmc/model/model.hpp"

#include <cmath>
#include <random>

#include "psmc/model/model_key.hpp"

namespace psmc {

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

std::string model_key(const Model& m, bool actuators) {
  std::string key;
  auto put = [&key](const double* p, std::size_t n) { key.append(reinterpret_cast<const char*>(p), n * sizeof(double)); };
  auto put_vector = [&](const Eigen::VectorXd& v) {
    const auto n = static_cast<std::size_t>(v.size());
    key.append(reinterpret_cast<const char*>(&n), sizeof n);
    put(v.data(), n);
  };
  key.append(reinterpret_cast<const char*>(&m.k), sizeof m.k);
  put(m.gravity.data(), 3);
  put_vector(m.q_min);
  put_vector(m.q_max);
  if (actuators)
    for (const Eigen::VectorXd* v : {&m.K_t, &m.D_t, &m.B, &m.D_m}) put_vector(*v);
  // the links of a k-joint model: R0 [3×3], p0 [3], axis [3], mass, com [3], inertia [3×3]
  for (const Link& L : m.links) {
    put(L.R0.data(), 9);
    put(L.p0.data(), 3);
    put(L.axis.data(), 3);
    put(&L.mass, 1);
    put(L.com.data(), 3);
    put(L.inertia.data(), 9);
  }
  return key;
}

bool link_scale_factors(const Model& base, const Model& m, Eigen::VectorXd& f, Eigen::VectorXd& b) {
  const int k = base.k;
  if (m.k != k || static_cast<int>(m.links.size()) != k || m.gravity != base.gravity || m.q_min.size() != k ||
      m.q_max.size() != k || m.q_min != base.q_min || m.q_max != base.q_max)
    return false;
  f.resize(k);
  b.resize(k);
  for (int i = 0; i < k; ++i) {
    const Link &L = m.links[static_cast<std::size_t>(i)], &L0 = base.links[static_cast<std::size_t>(i)];
    if (L.com != L0.com || L.p0 != L0.p0 || L.R0 != L0.R0 || L.axis != L0.axis) return false;
    // mass = f m₀ (a massless base link stays massless)
    if (L0.mass > 0.0) f[i] = L.mass / L0.mass;
    else if (L.mass == 0.0) f[i] = 1.0;
    else return false;
    // inertia = b I₀ to round-off (the bounds that use it keep a margin far above it)
    const double i0 = L0.inertia.cwiseAbs().maxCoeff();
    if (i0 > 0.0) {
      Eigen::Index r = 0, c = 0;
      L0.inertia.cwiseAbs().maxCoeff(&r, &c);
      b[i] = L.inertia(r, c) / L0.inertia(r, c);
      if (!((L.inertia - b[i] * L0.inertia).cwiseAbs().maxCoeff() <= 1e-14 * L.inertia.cwiseAbs().maxCoeff())) return false;
    } else if (L.inertia.isZero(0.0)) {
      b[i] = 1.0;
    } else {
      return false;
    }
    if (!(f[i] > 0.0) || !(b[i] > 0.0) || !std::isfinite(f[i]) || !std::isfinite(b[i])) return false;
  }
  return true;
}

}  // namespace psmc
