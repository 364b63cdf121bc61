#pragma once
// The checks of a robot Model that need its dynamics (docs/model.md): the per-body, actuator and
// range rules, M(q) positive definite over the joint ranges, the uniqueness condition of q̄
// (docs/method.md §2) and the fastest mode of the plant linearised at rest (docs/simulator.md).
// check_model returns everything it found; require_valid_model throws the first problem.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "psmc/model/model.hpp"

namespace psmc {

/// The fastest modes of the plant linearised about rest, see find_fastest_mode.
struct FastestMode {
  double frequency = 0.0;   ///< largest |Im s| over the modes and poses [rad/s] (oscillation)
  double rate = 0.0;        ///< largest |s| over the modes and poses [1/s] (oscillation or real decay)
  int joint = 0;            ///< 0-based joint with the largest component (q or θ) in the eigenvector of `frequency`
  Eigen::VectorXd q;        ///< [k] the pose of `frequency`
  int samples = 0;          ///< poses sampled
};

/// Result of the uniqueness check of docs/method.md §2: λ_min(K_t) > max_q ‖∂g/∂q‖₂.
struct UniquenessReport {
  double lambda_min_K_t = 0.0;     ///< λ_min(K_t)
  double max_dgdq_norm = 0.0;      ///< max ‖∂g/∂q‖₂ over the samples
  Eigen::VectorXd q_worst;         ///< [k] where the maximum was found
  int samples = 0;                 ///< number of configurations sampled
  bool ok() const { return lambda_min_K_t > max_dgdq_norm; }
  /// Lower bound of λ_min(J_U) = λ_min(K_t) − max_q ‖∂g/∂q‖₂ over the samples (> 0 when ok()).
  double margin() const { return lambda_min_K_t - max_dgdq_norm; }
};

/// Result of the mass-matrix check: M(q) of eq. (3) must be positive definite at every pose.
struct MassMatrixReport {
  double ratio_min = 0.0;   ///< smallest λ_min(M)/λ_max(M) over the samples
  double lambda_min = 0.0;  ///< λ_min(M) at the worst pose [kg m^2]
  double lambda_max = 0.0;  ///< λ_max(M) at the worst pose [kg m^2]
  Eigen::VectorXd q_worst;  ///< [k] the worst pose
  int joint = 0;            ///< 0-based joint dominating the eigenvector of λ_min at q_worst
  int samples = 0;          ///< number of poses sampled
  /// M is taken as singular below this ratio: a point mass on a joint axis gives round-off (≈ 1e-30),
  /// the lightest wrist of a real arm ≈ 1e-5.
  static constexpr double singular_ratio = 1e-10;
  bool ok() const { return ratio_min > singular_ratio; }
};

/// Everything check_model found. A report whose `samples` is 0 was not computed: the mass-matrix
/// and uniqueness checks run only when the sizes, bodies, actuators and ranges are valid, the
/// fastest mode only when M(q) is positive definite as well.
struct ModelReport {
  /// Every problem, in the order require_valid_model checks them (its first is what it throws):
  /// sizes, gravity, each body, K_t, D_t, B, D_m, torque_limit, ranges, M(q), uniqueness.
  std::vector<std::string> problems;
  MassMatrixReport mass;          ///< M(q) over min(uniqueness_samples, 512) poses
  UniquenessReport uniqueness;    ///< docs/method.md §2 over uniqueness_samples poses
  FastestMode fastest;            ///< find_fastest_mode(model) (64 poses)
  bool ok() const { return problems.empty(); }
};

/// Calls for_each_sampled_pose(model, samples) and returns the largest |Im s| (the transmission
/// modes, ≈ sqrt(K_t (1/B + 1/M_ii)) when lightly damped) and the largest |s| (which also holds
/// the damping rates ≈ D_t/M_ii, (D_t + D_m)/B) of the eigenvalues s of the plant eq. (3)–(5)
/// linearised at the equilibrium at rest at pose q (θ = q + K_t⁻¹ g(q), τ_m = g(q), τ_ext = 0),
/// x = [q; θ; q̇; θ̇] [4k]:
///   M δq̈ = −(K_t + ∂g/∂q) δq + K_t δθ + D_t (δθ̇ − δq̇)                   (eq. 3, 5)
///   B δθ̈ = K_t (δq − δθ) + D_t (δq̇ − δθ̇) − D_m δθ̇                          (eq. 4, 5)
/// (at rest the Coriolis terms and the derivative of M⁻¹ vanish).
/// Without `with_vectors` the eigenvectors are not computed (2.5x fewer flops) and `joint` stays 0;
/// frequency, rate and q are the same to the bit.
FastestMode find_fastest_mode(const Model& model, int samples = 64, bool with_vectors = true);

/// λ_min(M(q))/λ_max(M(q)) of eq. (3) over the poses of for_each_sampled_pose (M by CRBA).
MassMatrixReport check_mass_matrix(const Model& model, int samples = 512);

/// max ‖∂g/∂q‖₂ over the poses of for_each_sampled_pose against λ_min(K_t) (docs/method.md §2).
UniquenessReport check_uniqueness(const Model& model, int samples = 4096);

/// Checks sizes, the merged bodies (mass >= 0, inertia positive semi-definite with the triangle
/// inequality, not both zero), the actuator values (K_t, B, torque limit > 0; D_t, D_m >= 0), the
/// ranges, M(q) positive definite (check_mass_matrix) and the uniqueness condition of
/// docs/method.md §2 (check_uniqueness), and finds the fastest mode (find_fastest_mode).
/// Never throws for a bad model: every problem is a message naming the joint/body and the
/// expected value (docs/errors.md §3.3).
ModelReport check_model(const Model& model, int uniqueness_samples = 4096);

class ScaledModelCheck;

/// The checks of check_model up to the first problem (without the fastest mode); throws it as a
/// ModelError. With `scaled` (built for a base model, see ScaledModelCheck) the sampled checks of
/// M(q) and of the uniqueness condition are decided by its bounds where they can be: the same
/// verdict and the same first problem, without the samples.
void require_valid_model(const Model& model, int uniqueness_samples = 4096, const ScaledModelCheck* scaled = nullptr);

/// The sampled checks of require_valid_model (M(q) over 512 poses, the uniqueness condition over
/// 4096) for the models of a Monte Carlo study: a base model's samples kept, a model that differs
/// from it only by positive factors on the link masses (f_i) and inertias (b_i) and by its
/// actuator values (K_t, D_t, B, D_m, Γ, the motor limits) is decided by bounds:
///   - M'(q) = Σ_i J_iᵀ (f_i S_i^mass + b_i S_i^rot) J_i ⪰ min(f, b) M(q) and ⪯ max(f, b) M(q), so at
///     every pose λ_min/λ_max of M' ≥ min/max · that of M: passes when min/max · ratio_min > 2 ·
///     MassMatrixReport::singular_ratio;
///   - ∂g'/∂q = Σ_i f_i ∂g_i/∂q (g is linear in the masses at fixed centres of mass), so
///     ‖∂g'/∂q‖₂ ≤ Σ_i f_i ‖∂g_i/∂q‖₂ at each of the same 4096 poses (the poses depend on the joint
///     ranges only): passes when λ_min(K_t') exceeds the largest of these sums.
/// A bound that does not decide, or any other difference (centres of mass, geometry, gravity,
/// ranges), falls back to the sampled check itself, so the verdict is always require_valid_model's.
class ScaledModelCheck {
 public:
  /// Samples the base model (valid, k > 0) once: M(q) at 512 poses, ∂g_i/∂q of each link at 4096.
  explicit ScaledModelCheck(const Model& base);
  /// The factors f_i, b_i of `m` against the base, or false when `m` is not such a scaling.
  bool factors(const Model& m, Eigen::VectorXd& f, Eigen::VectorXd& b) const;
  /// M(q) of `m` positive definite by the bound (false: not decided, run the sampled check).
  bool mass_matrix_ok(const Model& m) const;
  /// The uniqueness condition of `m` by the bound (false: not decided, run the sampled check).
  bool uniqueness_ok(const Model& m) const;

 private:
  Model base_;
  double ratio_min_ = 0.0;          // check_mass_matrix(base, 512).ratio_min
  Eigen::MatrixXd link_norms_;      // [k × 4096] ‖∂g_i/∂q‖₂ of link i alone at each sampled pose
};

/// The ScaledModelCheck of a base model, built once per process for each distinct base (the key
/// is every field the check reads: k, gravity, the ranges and each link's geometry, mass, centre
/// of mass and inertia, bit for bit). Thread-safe.
std::shared_ptr<const ScaledModelCheck> scaled_model_check(const Model& base);

}  // namespace psmc
