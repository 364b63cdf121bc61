#pragma once
// The safety metrics of an interaction run (docs/interaction.md): peak force, impulse,
// transmission energy and the behaviour after the release, from the samples of a finished run
// and the interaction model that drove it.
#include <optional>
#include <string>
#include <vector>

#include "psmc/sim/interaction.hpp"
#include "psmc/sim/recorder.hpp"

namespace psmc {

/// Safety measures of one interaction item.
struct InteractionItemMetrics {
  std::string name;
  InteractionKind kind = InteractionKind::wall;
  double peak_force_N = 0.0;            ///< max_n ‖F(t_n)‖
  double impulse_Ns = 0.0;              ///< Σ_n ‖F(t_n)‖ T
  std::optional<double> contact_start_s;  ///< first sample with F ≠ 0
  std::optional<double> contact_end_s;    ///< first sample after the last with F ≠ 0 (null: still in contact at the end)
  double peak_penetration_m = 0.0;      ///< wall: max penetration d; clamp: max ‖p − p_a‖ in the window; push: 0
  std::vector<double> force_N;          ///< ‖F(t_n)‖ at every sample (for plots; not in metrics.json)
  std::vector<double> speed_mps;        ///< ‖v(t_n)‖ of the item's point at every sample [m/s] (for plots)
};

/// Per-joint measures after the release.
struct InteractionJointMetrics {
  double error_at_release_rad = 0.0;             ///< q_d − q at n_r
  double peak_error_after_release_rad = 0.0;     ///< max_{n ≥ n_r} |q_d − q| (catches excursions on either side)
  double peak_dq_after_release = 0.0;            ///< max_{n ≥ n_r} |q̇|
  double peak_tau_m_after_release = 0.0;         ///< max_{n ≥ n_r} |τ_m|
  std::optional<double> overshoot_after_release_rad;  ///< max(0, max_{n ≥ n_r} (q − q_d) sgn(e_r)); null if |e_r| ≤ band
  std::optional<double> settling_time_after_release_s;  ///< t_{m+1} − t_r, m the last sample ≥ n_r outside the band (null: never)
};

/// The safety metrics of an interaction run (docs/interaction.md). The release
/// time t_r = n_r T is the latest contact end over the items; every "after release" metric
/// is over n_r ≤ n ≤ N and null when there is no release.
struct InteractionMetrics {
  std::vector<InteractionItemMetrics> items;
  double settle_band_rad = 0.01;
  std::optional<double> release_time_s;
  std::optional<double> transmission_energy_at_release_J;  ///< ½ φᵀ K_t φ at t_r
  double peak_transmission_energy_J = 0.0;                  ///< max over the recorded samples
  std::optional<double> peak_point_speed_after_release;     ///< max ‖v‖ of the first item's point [m/s]
  std::optional<double> peak_dq_after_release;              ///< max over joints [rad/s]
  std::optional<double> peak_tau_m_after_release;           ///< max over joints [N m]
  std::optional<double> peak_error_after_release_rad;       ///< max over joints of max_{n ≥ n_r} |q_d − q|
  std::optional<double> overshoot_after_release_rad;        ///< max over joints (null if every joint's is)
  std::optional<double> settling_time_after_release_s;      ///< max over joints (null if any never settles)
  std::vector<InteractionJointMetrics> joints;              ///< [k], empty when there is no release
  /// Every number is finite (NaN/∞ anywhere: false).
  bool finite() const;
};

/// The metrics on the controller samples of a finished run; `model` is the instance that drove it
/// (clamp anchors, energy record).
InteractionMetrics compute_interaction_metrics(InteractionModel& model, const SampleTrace& trace);

}  // namespace psmc
