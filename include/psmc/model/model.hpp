#pragma once
// The robot description: an immutable serial chain of revolute joints with one
// series viscoelastic actuator per joint (spec §1, §7). Built by io/robot_files.hpp
// (URDF + actuator YAML) or in code; validated by validate_model().
#include <Eigen/Core>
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

  /// Lower bound of λ_min(J_U) = λ_min(K_t) − max_q ‖∂g/∂q‖₂ over the sampled range (spec §2);
  /// > 0 for a valid model. Filled by validate_model(); used by the Newton–Raphson stop rule.
  double J_U_min = 0.0;
  /// max_q ‖∂g/∂q‖₂ found by sampling the joint range (spec §2).
  double max_dgdq_norm = 0.0;
};

/// Result of the uniqueness check of spec §2.
struct UniquenessReport {
  double lambda_min_K_t = 0.0;     ///< λ_min(K_t)
  double max_dgdq_norm = 0.0;      ///< max ‖∂g/∂q‖₂ over the samples
  Eigen::VectorXd q_worst;         ///< [k] where the maximum was found
  int samples = 0;                 ///< number of configurations sampled
  bool ok() const { return lambda_min_K_t > max_dgdq_norm; }
  double margin() const { return lambda_min_K_t - max_dgdq_norm; }
};

/// Checks sizes, masses, inertias (positive definite, triangle inequality), actuator values
/// and the uniqueness condition; fills model.J_U_min and model.max_dgdq_norm.
/// Throws ModelError naming the joint/body and the expected value.
void validate_model(Model& model, int uniqueness_samples = 4096);

/// Samples the joint range (corners, centre and a deterministic pseudo-random set) and
/// returns max ‖∂g/∂q‖₂ against λ_min(K_t) (spec §2).
UniquenessReport check_uniqueness(const Model& model, int samples = 4096);

}  // namespace psmc
