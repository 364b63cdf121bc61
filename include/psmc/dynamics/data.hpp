#pragma once
// Workspace of the dynamics algorithms (Model/Data split): every buffer an algorithm
// needs, sized once from the model. After construction no algorithm allocates. A Data serves the
// model it was built from (it keeps the joints' axis class); build a new one after editing links.
#include <Eigen/Core>
#include <vector>

#include "psmc/dynamics/cholesky.hpp"
#include "psmc/dynamics/compiled_kernels.hpp"
#include "psmc/model/model.hpp"

namespace psmc {

/// One body of the articulated-body algorithm (`aba`, docs/dynamics.md), in body-i coordinates
/// about the body-i origin, spatial vectors as (angular; linear). The articulated inertia is
/// [A B; Bᵀ C] (A, C symmetric), the bias force (pn; pf).
struct ArticulatedLink {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero(), B = Eigen::Matrix3d::Zero(), C = Eigen::Matrix3d::Zero();  ///< articulated inertia blocks [kg m², kg m, kg]
  Eigen::Vector3d pn = Eigen::Vector3d::Zero(), pf = Eigen::Vector3d::Zero();  ///< articulated bias force: moment [N m], force [N]
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cl = Eigen::Vector3d::Zero();  ///< velocity-product acceleration v × s q̇: angular, linear
  Eigen::Vector3d Ua = Eigen::Vector3d::Zero(), Ul = Eigen::Vector3d::Zero();  ///< U = IA s (angular, linear parts)
  Eigen::Vector3d vl = Eigen::Vector3d::Zero();  ///< linear velocity of the body origin
  double Dinv = 0.0;            ///< 1 / (sᵀ U)
  double u = 0.0;               ///< τ_i − sᵀ pn
};

struct Data {
  explicit Data(const Model& model);

  int k = 0;
  /// false (the default): the kernels specialised for the model (its compiled kernels below, or
  /// k fixed at compile time for 2–8 joints; sin/cos from cell centres); true: the generic loops
  /// and std::sin/std::cos, the reference of test_specialised_kernels.cpp and
  /// test_compiled_kernels.cpp. They agree to round-off.
  bool generic_kernels = false;
  /// The kernels compiled for the model's structure (compiled_kernels.hpp; docs/dynamics.md,
  /// "Compiled kernels"), or nullptr. When set (and generic_kernels is false) forward_dynamics,
  /// crba, gravity and their *_at_last forms run them: they read cos_q, sin_q and leave R and the
  /// world-frame kinematics (R_w, p_w, z_w, c_w, h_w) to forward_kinematics.
  const CompiledKernels* compiled = nullptr;
  std::vector<double> compiled_P;  ///< [compiled->derived] their derived parameters, from this model's values
  // Joint structure, read from the model once (the rotations skip the general case).
  std::vector<int> axis_index;     ///< [k] 0, 1, 2 when joint i turns about ±x, ±y, ±z; −1 for another axis
  std::vector<double> axis_sign;   ///< [k] +1 or −1: the sign of that coordinate axis (1 for another axis)
  std::vector<char> R0_identity;   ///< [k] 1 when R0_i = I (no fixed rotation before the joint)
  std::vector<char> p0_zero;       ///< [k] 1 when p0_i = 0 (joint i at the origin of its parent body)
  std::vector<int> coord_axis;     ///< [k] axis_index when R0_i = I too (R_i turns in a coordinate plane), else −1
  std::vector<Eigen::Matrix3d> I_o;  ///< [k] body inertia about its own origin: I_c + m (|c|² I − c cᵀ)
  // Per-link kinematics (index i = 0..k-1), filled by the algorithms.
  std::vector<Eigen::Matrix3d> R;      ///< [k] rotation parent body → body i: R0_i · Rot(s_i, q_i)
  std::vector<double> cos_q, sin_q;    ///< [k] cos, sin of axis_sign_i · q_i (with R, for coordinate-axis joints)
  // sin/cos of a coordinate-axis joint from the nearest cell centre a_c = j/32 rad by the angle sum
  // (docs/hardening.md, instructions per sample): a function of a = axis_sign_i · q_i alone; the
  // centre's own sin/cos are kept while a stays in its cell (RK4 stages, Newton steps move a by far less).
  std::vector<double> cell_a, cell_cos, cell_sin;  ///< [k] the last cell centre a_c [rad] (NaN: none yet), cos a_c, sin a_c
  std::vector<Eigen::Matrix3d> R_w;    ///< [k] body i orientation in the world frame
  std::vector<Eigen::Vector3d> p_w;    ///< [k] joint i origin in the world frame
  std::vector<Eigen::Vector3d> z_w;    ///< [k] joint i axis in the world frame
  std::vector<Eigen::Vector3d> c_w;    ///< [k] body i centre of mass in the world frame
  std::vector<Eigen::Vector3d> h_w;    ///< [k] Σ_{j≥i} m_j (c_j − p_i), subtree first moment about joint i
  // RNEA recursion buffers (body frames).
  std::vector<Eigen::Vector3d> w, dw, a, f, n;  ///< [k] ω, ω̇, origin acceleration, force, moment
  // CRBA composite bodies (body frames): mass, first moment, inertia about the origin.
  std::vector<double> mc;
  std::vector<Eigen::Vector3d> hc;
  std::vector<Eigen::Matrix3d> Ic;
  // Articulated-body algorithm (aba), one entry per body.
  std::vector<ArticulatedLink> ab;

  Eigen::VectorXd tau;     ///< [k] RNEA output
  Eigen::VectorXd g;       ///< [k] gravity torque g(q)
  Eigen::MatrixXd dgdq;    ///< [k×k] ∂g/∂q (symmetric)
  Eigen::MatrixXd M;       ///< [k×k] link inertia matrix M(q)
  Eigen::VectorXd nle;     ///< [k] c(q, q̇) + g(q)
  SmallCholesky M_llt;     ///< Cholesky of M (forward dynamics)
  Eigen::VectorXd ddq;     ///< [k] link acceleration q̈
  Eigen::VectorXd ddtheta; ///< [k] motor acceleration θ̈
  Eigen::VectorXd tau_t;   ///< [k] transmission torque τ_t = K_t φ + D_t φ̇
  Eigen::VectorXd tmp;     ///< [k] scratch
};

}  // namespace psmc
