#pragma once
// Gain design for any robot (docs/gain_design.md): K_P, K_D, D_a and λ per joint from the model
// (actuator K_t, D_t, B, D_m, Γ; the link inertia M_ii(q) over the joint ranges) and the sample
// period T, verified on the sampled closed loop of the cascade (q̄ → PSMC → eq. 31 torque loop,
// zero-order hold at T) linearised at a set of poses spread over the joint ranges.
//
// Targets (checked on the full k-joint linearisation, SampledLoopMap, at every pose):
//   - stable: spectral radius ρ(A_d) < 1 with the designed gains,
//   - with margin: still ρ < 1 with every gain (K_P, K_D, D_a) ×margin and ×1/margin (default 2),
//   - damped: every dominant mode (slower than dominance · ω_j, ω_j = √(K_P,j / M̄_j) the bandwidth
//     of the mode's joint) has ζ ≥ min_damping (0.5),
//   - as fast as that allows: per joint the largest bandwidth ω_i that passes these checks on a
//     reduced single-joint loop, then searched again below backoff · ω_i for the joints that own
//     the failing modes of the full loop, until it passes; below ω_n / dominance as well when the
//     failing mode is a poorly damped resonance well above the joint's bandwidth (ω_n > 2 ω_i).
// Per joint, from ω_i and the largest link inertia M̄_i = max_q M_ii(q) the joint carries:
//   K_P = M̄_i ω_i²,  K_D = 2 ζ_p M̄_i ω_i  (the rigid PD loop M̄ s² + K_D s + K_P critically damped),
//   λ = K_D / K_P (PSMC's proxy then pushes at a jump with K_D/λ = K_P, no harder than the PD of
//   the same gains, whose saturated sliding has the time constant K_D/K_P: property (v)), but at
//   least √(2 M̄_i Δ / Γ_i): on the sliding surface after a jump Δ the link moves at up to Δ/λ and
//   must be stopped within λ by at most half of Γ_i,
//   D_a from damping_factors · √(K_t B), at most d_max B / T, the value that lets the reduced
//   single-joint loops (inertias M_eff,i, the link mode's with the coupling of M⁻¹, and M̄_i) pass
//   with the largest ω_i; the torque loop's μ (eq. 29) from mu_T / T, the one with the largest
//   geometric mean of the ω_i.
// When eq. (31) misses a target, the same design is made for the passive torque loop with K_T = 0
// (docs/gain_design.md, "The torque loop") and kept if it meets every target.
// The real-time core does not need this file: a robot loads the result as parameters.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/plant.hpp"

namespace psmc {

struct GainDesignOptions {
  int poses = 64;                 ///< poses spread over the joint ranges (Halton set incl. the range centre), ≥ 1
  std::vector<Eigen::VectorXd> extra_poses;  ///< [k] each: also checked (a scenario's initial pose, its reference)
  int inertia_samples = 512;      ///< poses sampled for the range of M_ii(q) and 1/(M⁻¹)_ii(q)
  double margin = 2.0;            ///< the loop must stay stable with all gains ×margin and ×1/margin
  double min_damping = 0.5;       ///< ζ of the dominant modes at the designed gains
  double dominance = 4.0;         ///< dominant: min_i ω_i / dominance ≤ ω_n ≤ dominance · max_i ω_i
  double zeta_position = 1.0;     ///< ζ_p of the rigid PD loop at the largest inertia
  double jump = 0.1;              ///< reference jump Δ [rad] the saturated step is designed for: λ ≥ √(2 M̄ Δ / Γ)
  double d_max = 0.5;             ///< D_a ≤ d_max B / T (the discrete motor damping D_a T / B)
  double omega_max_T = 0.3;       ///< upper end of the bandwidth search: ω ≤ omega_max_T / T [rad/s]
  int search_steps = 12;          ///< halvings of ω below omega_max_T / T before a D_a is given up
  double backoff = 0.7;           ///< bandwidth factor per back-off step of a joint
  int max_backoff = 8;            ///< back-off rounds before the design gives up (ok = false)
  IntegratorOptions integrator;   ///< plant integration of the sampled map (the scenario's)
  LqWeights lq;                   ///< the torque loop's LQ weights Q, R (kept); μ is chosen from mu_T
  std::vector<double> mu_T = {0.01, 0.03, 0.1};  ///< candidate degrees of stability μ·T of the torque loop (empty: lq.mu)
  std::vector<double> damping_factors = {0.0, 0.25, 1.0, 4.0, 16.0};  ///< candidate D_a / √(K_t B)
  /// When eq. (31) misses a target, design again on the passive torque loop with K_T = passive_K_T
  /// (docs/gain_design.md, "The torque loop") and return that design if it meets every target.
  bool passive_fallback = true;
  double passive_K_T = 0.0;       ///< the passive loop's torque feedback gain of the fallback
  /// Threads of the full-loop verification over the poses (0: one per core). Each pose's check
  /// is a pure function of the gains, so the design does not depend on this number.
  int threads = 0;
};

/// What the design found for one joint.
struct JointGainDesign {
  double K_P = 0, K_D = 0, D_a = 0, lambda = 0;  ///< the designed gains
  double omega = 0;          ///< position bandwidth ω_i [rad/s] (after back-off)
  double omega_reduced = 0;  ///< ω_i found on the reduced single-joint loop [rad/s]
  double M_min = 0, M_max = 0;  ///< range of M_ii(q) over the sampled poses [kg m²]
  double M_eff_min = 0;      ///< min over the poses of 1 / Σ_j |(M⁻¹)_ij| √(K_t,j/K_t,i) (the inertia of the link mode the FL term of eq. 31 sees) [kg m²]
  double damping = 0;        ///< smallest ζ of the dominant modes attributed to this joint (1 if none)
  int backoffs = 0;          ///< back-off steps applied on the full loop
};

struct GainDesign {
  bool ok = false;                   ///< every target met at every pose
  ControllerParams params;           ///< the designed parameters (kind psmc, discrete, T, the model's Γ, K_I = 0)
  std::vector<JointGainDesign> joints;  ///< [k]
  std::vector<Eigen::VectorXd> poses;   ///< the poses checked [k] each
  double spectral_radius = 0;        ///< worst ρ(A_d) over the poses, designed gains
  double spectral_radius_high = 0;   ///< worst ρ with every gain ×margin
  double spectral_radius_low = 0;    ///< worst ρ with every gain ×1/margin
  Eigen::VectorXd worst_pose;        ///< [k] where the designed gains' ρ is largest
  double min_damping = 0;            ///< smallest ζ of the dominant modes over the poses
  double seconds = 0;                ///< wall time of the design
  std::vector<std::string> account;  ///< what was done and why, one line each
};

/// Designs K_P, K_D, D_a, λ per joint for (model, T) as described in the file comment.
/// Throws InputError for T ≤ 0 or poses of the wrong size, DesignError if the LQ torque loop
/// cannot be designed. A design that misses a target returns ok = false with the reason in
/// `account` and the slowest gains it tried.
GainDesign design_gains(const Model& model, double T, const GainDesignOptions& opt = {});

/// The verification used by design_gains, on its own: ρ and dominant damping of params at every
/// pose, with the gains as given and ×margin, ×1/margin. Fills spectral_radius*, worst_pose,
/// min_damping and joints[i].damping of `out` (joints resized to k) and returns whether all pass.
bool check_gains(const Model& model, const ControllerParams& params, const std::vector<Eigen::VectorXd>& poses,
                 const GainDesignOptions& opt, GainDesign& out);

/// The poses design_gains checks: the centre of the joint ranges (q = 0 when inside), n − 1
/// points of a Halton sequence over the ranges, then `extra` (clamped to the ranges).
std::vector<Eigen::VectorXd> design_poses(const Model& model, int n, const std::vector<Eigen::VectorXd>& extra = {});

/// True when the model is the built-in compact4 of docs/model.md (chain, inertias, actuators and
/// ranges equal to its published values within 1e-9 relative).
bool is_compact4(const Model& model);

/// The user-facing default parameters of a robot at sample period T: for the built-in compact4
/// the paper's values (paper_params, with T); for any other robot design_gains(model, T, opt).params.
/// Throws DesignError naming the robot when the design misses its targets.
ControllerParams default_params(const Model& model, double T = 1e-3, const GainDesignOptions& opt = {});

}  // namespace psmc
