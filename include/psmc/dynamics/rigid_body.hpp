#pragma once
// Rigid-body dynamics of the link side, eq. (3): M(q) q̈ + c(q, q̇) + g(q) = τ.
// Free functions on (model, data, inputs); results go into data; no allocation. When the model has
// compiled kernels (data.compiled, compiled_kernels.hpp) forward_dynamics, crba, gravity and their
// *_at_last forms run those; the others, and Data::generic_kernels, the generic algorithms below.
#include <Eigen/Core>

#include "psmc/dynamics/data.hpp"
#include "psmc/fwd.hpp"
#include "psmc/model/model.hpp"

namespace psmc {

/// Forward kinematics: fills data.R, R_w, p_w, z_w, c_w for configuration q [k].
void forward_kinematics(const Model& model, Data& data, const VecRef& q);

/// Recursive Newton–Euler: data.tau = M(q) q̈ + c(q, q̇) + g(q)   (eq. 3, left side).
/// with_gravity = false drops g(q). Returns data.tau.
const Eigen::VectorXd& rnea(const Model& model, Data& data, const VecRef& q, const VecRef& dq,
                            const VecRef& ddq, bool with_gravity = true);

/// Non-linear effects: data.nle = c(q, q̇) + g(q) (RNEA with q̈ = 0). Returns data.nle.
const Eigen::VectorXd& nonlinear_effects(const Model& model, Data& data, const VecRef& q, const VecRef& dq);

/// Composite-rigid-body algorithm: data.M = M(q) [k×k], symmetric positive definite.
const Eigen::MatrixXd& crba(const Model& model, Data& data, const VecRef& q);

/// M(q) at the configuration of the preceding kinematics call on the same data (rnea, crba,
/// forward_kinematics, gravity, …): reuses its joint rotations (no sin/cos). Returns data.M.
const Eigen::MatrixXd& crba_at_last(const Model& model, Data& data);

/// Gravity torque g(q) = ∂U/∂q [k] (eq. 6) into data.g (runs forward_kinematics; with compiled
/// kernels only the joint angles: call forward_kinematics for the world-frame kinematics).
const Eigen::VectorXd& gravity(const Model& model, Data& data, const VecRef& q);

/// g(q) and its analytic Jacobian ∂g/∂q = ∂²U/∂q² [k×k] (eq. 8) into data.g, data.dgdq.
void gravity_and_jacobian(const Model& model, Data& data, const VecRef& q);

/// ∂g/∂q at the configuration of the preceding gravity() call on the same data (reuses its
/// kinematics and subtree moments; O(k²); with compiled kernels, the joint angles of the preceding
/// kinematics call). Fills data.dgdq.
void gravity_jacobian_at_last(const Model& model, Data& data);

/// Link-side forward dynamics: data.ddq = M(q)^{-1} (tau − c(q, q̇) − g(q)). The compiled kernel
/// when there is one; else below aba_min_joints joints forward_dynamics_crba, from aba_min_joints
/// on aba (docs/dynamics.md §2). Only data.ddq is its result (data.M, data.nle may be left as they were).
const Eigen::VectorXd& forward_dynamics(const Model& model, Data& data, const VecRef& q, const VecRef& dq,
                                        const VecRef& tau);

/// Forward dynamics by RNEA (data.nle = c + g) + CRBA (data.M) + Cholesky (data.M_llt): O(k²) to O(k³).
const Eigen::VectorXd& forward_dynamics_crba(const Model& model, Data& data, const VecRef& q, const VecRef& dq,
                                             const VecRef& tau);

/// Forward dynamics by Featherstone's articulated-body algorithm (O(k); workspace data.ab):
/// data.ddq = M(q)^{-1} (tau − c(q, q̇) − g(q)) without forming M. Leaves data.M, data.nle untouched.
const Eigen::VectorXd& aba(const Model& model, Data& data, const VecRef& q, const VecRef& dq, const VecRef& tau);

/// The number of joints from which forward_dynamics uses aba: the crossover measured by
/// bench/bench_scaling.cpp (docs/dynamics.md §4); below it, CRBA + Cholesky is faster.
extern const int aba_min_joints;

/// Potential energy U(q) = −Σ m_j g0ᵀ c_j [J] (for energy checks).
double potential_energy(const Model& model, Data& data, const VecRef& q);

/// Kinetic energy of the links ½ q̇ᵀ M(q) q̇ [J] (runs crba).
double kinetic_energy(const Model& model, Data& data, const VecRef& q, const VecRef& dq);

}  // namespace psmc
