#pragma once
// The robot description: an immutable serial chain of revolute joints with one
// series viscoelastic actuator per joint (docs/method.md §1, §7). Built by io/robot_files.hpp
// (URDF + actuator YAML) or in code; validated by validate_model().
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

namespace psmc {

/// One revolute joint and the rigid body it moves (the child link, with every fixed
/// descendant lumped into it).
struct Link {
  std::string joint_name;   ///< URDF joint name
  std::string body_name;    ///< URDF child link name
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();  ///< joint frame orientation in the parent body frame (URDF origin rpy)
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();      ///< joint frame origin in the parent body frame [m]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   ///< unit rotation axis s in the joint (= body) frame
  double mass = 0.0;                                 ///< body mass m [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();     ///< centre of mass c in the body frame [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero(); ///< inertia about the CoM, body frame axes [kg m^2]
};

/// Immutable robot model: k links, k actuators (diagonal B, D_m, K_t, D_t), limits.
struct Model {
  std::string name;                 ///< robot name (URDF <robot name>)
  std::string source;               ///< where it came from (file paths), for messages
  int k = 0;                        ///< number of joints
  std::vector<Link> links;          ///< [k] from base to tip
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  ///< g0 in the world (= base) frame [m/s^2]

  Eigen::VectorXd K_t;    ///< [k] transmission stiffness [N m/rad]       (eq. 5)
  Eigen::VectorXd D_t;    ///< [k] transmission damping [N m s/rad]       (eq. 5)
  Eigen::VectorXd B;      ///< [k] motor inertia (reflected) [kg m^2]     (eq. 4)
  Eigen::VectorXd D_m;    ///< [k] motor viscous damping [N m s/rad]      (eq. 4)
  Eigen::VectorXd Gamma;  ///< [k] torque limit Γ of the position loop [N m] (eq. 12)
  Eigen::VectorXd q_min;  ///< [k] joint range lower bound [rad]
  Eigen::VectorXd q_max;  ///< [k] joint range upper bound [rad]

  /// Lower bound of λ_min(J_U) = λ_min(K_t) − max_q ‖∂g/∂q‖₂ over the sampled range (docs/method.md §2);
  /// > 0 for a valid model. Filled by validate_model(); used by the Newton–Raphson stop rule.
  double J_U_min = 0.0;
  /// max_q ‖∂g/∂q‖₂ found by sampling the joint range (docs/method.md §2).
  double max_dgdq_norm = 0.0;
  /// Largest |Im s| of the plant eq. (3)–(5) linearised at rest, over the sampled poses
  /// [rad/s] (find_fastest_mode); with fastest_mode_rate it sets the default RK4 sub-steps
  /// (plant.hpp). Filled by validate_model().
  double fastest_mode_frequency = 0.0;
  /// Largest |s| of the same linearisation [1/s] (real decay rates included).
  double fastest_mode_rate = 0.0;
  /// Joint (0-based) dominating the mode of fastest_mode_frequency.
  int fastest_mode_joint = 0;
};

/// The fastest modes of the plant linearised about rest, see find_fastest_mode.
struct FastestMode {
  double frequency = 0.0;   ///< largest |Im s| over the modes and poses [rad/s] (oscillation)
  double rate = 0.0;        ///< largest |s| over the modes and poses [1/s] (oscillation or real decay)
  int joint = 0;            ///< 0-based joint with the largest component (q or θ) in the eigenvector of `frequency`
  Eigen::VectorXd q;        ///< [k] the pose of `frequency`
  int samples = 0;          ///< poses sampled
};

/// Result of the uniqueness check of docs/method.md §2.
struct UniquenessReport {
  double lambda_min_K_t = 0.0;     ///< λ_min(K_t)
  double max_dgdq_norm = 0.0;      ///< max ‖∂g/∂q‖₂ over the samples
  Eigen::VectorXd q_worst;         ///< [k] where the maximum was found
  int samples = 0;                 ///< number of configurations sampled
  bool ok() const { return lambda_min_K_t > max_dgdq_norm; }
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

/// Checks sizes, the merged bodies (mass >= 0, inertia positive semi-definite with the
/// triangle inequality, not both zero), M(q) positive definite over sampled poses
/// (check_mass_matrix), actuator values and the uniqueness condition; fills model.J_U_min and
/// model.max_dgdq_norm. Throws ModelError naming the joint/body and the expected value.
void validate_model(Model& model, int uniqueness_samples = 4096);

/// Calls f(q) for `samples` poses of the joint range box: its centre, every corner (k <= 10,
/// even beyond `samples`), then deterministic pseudo-random points (mt19937_64, seed 12345).
void for_each_sampled_pose(const Model& model, int samples, const std::function<void(const Eigen::VectorXd&)>& f);

/// Eigenvalues s of the plant eq. (3)–(5) linearised at the equilibrium at rest at pose q
/// (θ = q + K_t⁻¹ g(q), τ_m = g(q), τ_ext = 0), x = [q; θ; q̇; θ̇] [4k]:
///   M δq̈ = −(K_t + ∂g/∂q) δq + K_t δθ + D_t (δθ̇ − δq̇)                   (eq. 3, 5)
///   B δθ̈ = K_t (δq − δθ) + D_t (δq̇ − δθ̇) − D_m δθ̇                          (eq. 4, 5)
/// (at rest the Coriolis terms and the derivative of M⁻¹ vanish). Returns the largest |Im s|
/// (the transmission modes, ≈ sqrt(K_t (1/B + 1/M_ii)) when lightly damped) and the largest |s|
/// (which also holds the damping rates ≈ D_t/M_ii, (D_t + D_m)/B) over the poses of
/// for_each_sampled_pose(model, samples).
FastestMode find_fastest_mode(const Model& model, int samples = 64);

/// λ_min(M(q))/λ_max(M(q)) over the poses of for_each_sampled_pose (M by CRBA).
MassMatrixReport check_mass_matrix(const Model& model, int samples = 512);

/// Samples the joint range (corners, centre and a deterministic pseudo-random set) and
/// returns max ‖∂g/∂q‖₂ against λ_min(K_t) (docs/method.md §2).
UniquenessReport check_uniqueness(const Model& model, int samples = 4096);

}  // namespace psmc
