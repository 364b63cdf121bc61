#pragma once
// Sensor models of docs/method.md §6: encoder quantisation of θ and q, Gaussian noise on θ̇ and q̇,
// a one-sample delay. The default (all off) is ideal sensing: the controller reads the
// plant state exactly.
#include <Eigen/Core>
#include <cstdint>
#include <random>

#include "psmc/control/controller.hpp"
#include "psmc/dynamics/rigid_body.hpp"

namespace psmc {

struct SensorParams {
  double motor_counts_per_rev = 0.0;  ///< θ encoder resolution [counts/rev]; 0: not quantised
  double link_counts_per_rev = 0.0;   ///< q encoder resolution [counts/rev]; 0: not quantised
  double motor_velocity_noise = 0.0;  ///< std of the Gaussian noise on θ̇ [rad/s]
  double link_velocity_noise = 0.0;   ///< std of the Gaussian noise on q̇ [rad/s]
  bool delay = false;                 ///< one-sample delay: sample n reads the state of sample n − 1
  std::uint64_t seed = 1;             ///< seed of the noise generator (runs are reproducible)

  bool ideal() const {
    return motor_counts_per_rev == 0.0 && link_counts_per_rev == 0.0 && motor_velocity_noise == 0.0 &&
           link_velocity_noise == 0.0 && !delay;
  }
};

/// Quantises x to the resolution of an encoder with `counts` counts per revolution:
/// x_meas = Δ·round(x/Δ), Δ = 2π/counts (counts = 0: x unchanged).
double quantise(double x, double counts);

/// Measures the plant state x = [q; θ; q̇; θ̇] (4k) once per sample. Preallocated; no
/// allocation in measure().
class SensorModel {
 public:
  SensorModel(int k, const SensorParams& params);
  /// Restarts the noise sequence and the delay line; the first measure() after reset
  /// (sample 0) reads x itself even with the delay on.
  void reset();
  /// Sensor readings of sample n from the state x [4k] into out.
  void measure(const VecRef& x, Sensors& out);
  /// Ideal readings of x [4k] (what the continuous-time loop uses at every RK stage).
  static void ideal(const VecRef& x, Sensors& out);
  const SensorParams& params() const { return params_; }

 private:
  int k_;
  SensorParams params_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Sensors current_, previous_;
  bool first_ = true;
};

}  // namespace psmc
