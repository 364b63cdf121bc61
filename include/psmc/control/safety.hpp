#pragma once
// Two safety functions of the real-time controllers (docs/controllers.md, "Oscillation
// detector" and "The safe state's damping bound"):
//  - OscillationDetector: sample-rate chatter / limit cycles of τ_m (update: noexcept, no allocation);
//  - safe_state_damping: the motor damping of the safe state, capped so that the sampled
//    safe state (zero-order hold, θ̇ sampled) is stable at the configured T (offline, in configure).
#include <Eigen/Core>

#include "psmc/fwd.hpp"
#include "psmc/model/model.hpp"

namespace psmc {

/// Thresholds of the oscillation detector (ControllerParams::oscillation, YAML `oscillation:`).
struct OscillationOptions {
  /// Amplitude threshold A_i as a fraction of the joint's torque limit Γ_i: a sample counts
  /// when τ_m,i changed by at least 2 A_i in the opposite direction of the previous change.
  double amplitude = 0.05;
  /// Consecutive such samples that raise the fault (0: detector off).
  int samples = 30;
};

/// Checks OscillationOptions (ControllerParams::oscillation, YAML `oscillation:`): amplitude finite
/// and > 0, samples in [0, 10⁶]. Throws InputError("", "oscillation", …).
void validate_oscillation(const OscillationOptions& options);

/// Detects a near-Nyquist oscillation of a [k] signal (the motor torque τ_m): per joint, with
/// d_n = τ(n) − τ(n−1), a sample n alternates when d_n d_{n−1} < 0 and |d_n|, |d_{n−1}| ≥ 2 A_i
/// (a period-2 oscillation of amplitude ≥ A_i). It fires when some joint has alternated at
/// `samples` consecutive samples. A few comparisons per joint and sample.
class OscillationDetector {
 public:
  OscillationDetector() = default;
  /// A [k] amplitude thresholds A_i [N m] (> 0), `samples` consecutive alternations (0: off).
  /// Allocates.
  OscillationDetector(const Eigen::VectorXd& amplitude, int samples);
  /// Forgets the history (the next two samples cannot alternate).
  void reset() noexcept;
  /// New amplitude thresholds A [k] (same size; a gain change at a sample boundary). No allocation.
  void set_amplitude(const VecRef& amplitude) noexcept;
  /// Feeds sample n of τ [k]; true when the detector fires (at this or an earlier sample).
  bool update(const VecRef& tau) noexcept;
  /// True once fired (until reset).
  bool fired() const noexcept { return fired_; }
  /// The joint that fired first (0-based), −1 if none.
  int joint() const noexcept { return joint_; }
  /// Longest run of consecutive alternations seen on any joint since reset.
  int longest_run() const noexcept { return longest_; }

 private:
  Eigen::VectorXd threshold_;  // [k] 2 A_i: the smallest counted change [N m]
  Eigen::VectorXd prev_, d_prev_;  // [k] τ(n−1), d_{n−1}
  Eigen::VectorXi run_;        // [k] consecutive alternations ending at the last sample
  int samples_ = 0;
  long n_ = 0;                 // samples fed since reset
  bool fired_ = false;
  int joint_ = -1, longest_ = 0;
};

/// Largest damping D [N m s/rad] for which the sampled motor alone, B θ̈ = −D_m θ̇ − D θ̇(t_n)
/// held over [t_n, t_n + T), is deadbeat or slower: the velocity map θ̇_{n+1} = ρ θ̇_n with
/// ρ = e^{−D_m T/B} − (D/D_m)(1 − e^{−D_m T/B}) has ρ ≥ 0 for D ≤ D_m / (e^{D_m T/B} − 1)
/// (→ B/T − D_m/2 for small D_m T/B; B/T when D_m = 0). Stability needs ρ > −1, i.e.
/// D < D_m coth(D_m T / (2B)) (→ 2B/T): the deadbeat value keeps a factor 2 to it.
double deadbeat_damping(double B, double D_m, double T);

/// The safe-state damping of each joint [k], computed once in configure:
///   D_i = min(D_a,i, deadbeat_damping(B_i, D_m,i, T))                     when ω_i T ≤ 1,
///   D_i = min(D_a,i, deadbeat_damping(B_i, D_m,i, T), D_m,i + D_t,i)      when ω_i T > 1,
/// with ω_i = sqrt(K_t,i (1/B_i + max_q (M⁻¹(q))_ii)) the fastest motor–spring–link mode of the
/// joint (the link as light as it gets over `poses` poses spread over the joint ranges): a
/// sampled velocity feedback cannot damp a mode near or above the Nyquist frequency (its
/// effective damping D sin(ωT)/(ωT) turns negative), so there it stays within the plant's own
/// damping. Derivation and checks in docs/controllers.md. D_a [k] ≥ 0; T > 0.
Eigen::VectorXd safe_state_damping(const Model& model, const Eigen::VectorXd& D_a, double T, int poses = 64);

}  // namespace psmc
