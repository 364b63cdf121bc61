#pragma once
// The robot description as pure data: an immutable serial chain of revolute joints with one
// series viscoelastic actuator per joint (docs/method.md §1, §7). Built by io/robot_files.hpp
// (URDF + actuator YAML) or in code; checked by dynamics/model_check.hpp (check_model,
// require_valid_model), which also computes what follows from it (the uniqueness margin of
// docs/method.md §2, the fastest mode). Nothing here needs the dynamics.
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

  /// Actuator limits the plant applies to τ_m (docs/model.md, "Actuator limits"); an empty
  /// vector (a model built in code) or an entry +∞ means no limit.
  Eigen::VectorXd tau_m_max;    ///< [k] peak motor torque: |τ_m| ≤ tau_m_max [N m] (motor_torque_limit)
  Eigen::VectorXd dtheta_max;   ///< [k] no-load motor speed: no motoring torque at |θ̇| ≥ it [rad/s] (motor_speed_limit)
  Eigen::VectorXd dtheta_knee;  ///< [k] the full tau_m_max up to |θ̇| = knee, then linear to 0 at dtheta_max [rad/s] (motor_speed_knee)
};

/// Calls f(q) for `samples` poses of the joint range box: its centre, every corner (k <= 10,
/// even beyond `samples`), then deterministic pseudo-random points (mt19937_64, seed 12345).
void for_each_sampled_pose(const Model& model, int samples, const std::function<void(const Eigen::VectorXd&)>& f);

}  // namespace psmc
