#pragma once
// Results computed once per model and shared (the sampled bounds of a sweep's checks and
// sub-steps, docs/studies.md): a key that says two models are equal, the cache keyed by it, and
// the factors by which a perturbed model scales the base's links.
#include <Eigen/Core>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "psmc/model/model.hpp"

namespace psmc {

/// The bytes of every field of m a per-model result may depend on: k, gravity, the joint ranges,
/// every link's frame (R0, p0), axis, mass, CoM and inertia, and with `actuators` K_t, D_t, B and
/// D_m too (each vector with its size). Equal keys mean equal fields, bit for bit.
std::string model_key(const Model& m, bool actuators);

/// True when m differs from base only by positive, finite factors on the link masses,
/// mass_i = f_i mass₀_i, and inertias, I_i = b_i I₀_i to round-off (1e-14 relative), with the
/// same chain (k, R0, p0, axis, CoM), gravity and joint ranges; f, b [k] are then filled. A
/// massless or inertia-free base link must stay so (its factor is 1). The actuators are not
/// compared.
bool link_scale_factors(const Model& base, const Model& m, Eigen::VectorXd& f, Eigen::VectorXd& b);

/// The T(base) made once per process for each distinct model_key(base, actuators), shared by every
/// caller and thread (T is immutable; its constructor takes the model).
template <class T>
std::shared_ptr<const T> once_per_model(const Model& base, bool actuators) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const T>> cache;
  const std::string key = model_key(base, actuators);
  {
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = cache.find(key);
    if (it != cache.end()) return it->second;
  }
  // made outside the lock (it may take a while); the first one stored wins
  auto made = std::make_shared<const T>(base);
  std::lock_guard<std::mutex> lock(mutex);
  return cache.emplace(key, std::move(made)).first->second;
}

}  // namespace psmc
