// Sensor models (docs/method.md §6).
#include "psmc/sim/sensors.hpp"

#include <cmath>
#include <numbers>

namespace psmc {

double quantise(double x, double counts) {
  if (counts <= 0.0) return x;
  // Δ = 2π / counts; nearest encoder count
  const double delta = 2.0 * std::numbers::pi / counts;
  return delta * std::round(x / delta);
}

SensorModel::SensorModel(int k, const SensorParams& params)
    : k_(k), params_(params), rng_(params.seed), current_(k), previous_(k) {}

void SensorModel::reset() {
  rng_.seed(params_.seed);
  normal_.reset();
  first_ = true;
}

void SensorModel::ideal(const VecRef& x, Sensors& out) {
  const Eigen::Index k = x.size() / 4;
  out.q = x.segment(0, k);
  out.theta = x.segment(k, k);
  out.dq = x.segment(2 * k, k);
  out.dtheta = x.segment(3 * k, k);
}

void SensorModel::measure(const VecRef& x, Sensors& out) {
  if (params_.ideal()) {
    ideal(x, out);
    return;
  }
  // the delay line keeps the previous sample's reading
  if (params_.delay) std::swap(previous_, current_);
  ideal(x, current_);
  for (int i = 0; i < k_; ++i) {
    current_.q[i] = quantise(current_.q[i], params_.link_counts_per_rev);
    current_.theta[i] = quantise(current_.theta[i], params_.motor_counts_per_rev);
    // noise drawn in a fixed order (θ̇ then q̇ per joint) so runs are reproducible
    if (params_.motor_velocity_noise > 0.0) current_.dtheta[i] += params_.motor_velocity_noise * normal_(rng_);
    if (params_.link_velocity_noise > 0.0) current_.dq[i] += params_.link_velocity_noise * normal_(rng_);
  }
  const Sensors& src = (params_.delay && !first_) ? previous_ : current_;
  out.q = src.q;
  out.theta = src.theta;
  out.dq = src.dq;
  out.dtheta = src.dtheta;
  first_ = false;
}

}  // namespace psmc
