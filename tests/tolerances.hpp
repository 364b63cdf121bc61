#pragma once
// Every numerical tolerance of the test suite, in one place, with the reason for its size.
namespace psmc::tol {

// Dynamics
inline constexpr double fd_step = 1e-6;            ///< central finite-difference step [rad]
inline constexpr double fd_jacobian = 1e-7;        ///< ∂g/∂q vs central differences (O(h²) + round-off/h)
inline constexpr double symmetric = 1e-12;         ///< relative asymmetry of M, ∂g/∂q
inline constexpr double closed_form = 1e-12;       ///< general code vs hand-derived 2-link arm (relative)
inline constexpr double crba_vs_rnea = 1e-12;      ///< M from CRBA vs columns of RNEA (relative)
inline constexpr double mujoco_rel = 1e-9;         ///< our dynamics vs MuJoCo 2.2.2 (issue: 1e-9 relative)
inline constexpr double kdl_rel = 1e-9;            ///< our dynamics vs KDL ChainDynParam (relative)

// Equivalent position (spec §2)
inline constexpr double qbar_residual = 1e-12;     ///< ‖g(q̄) − K_t(θ − q̄)‖∞ [N m]

// Control (spec §3, §5)
inline constexpr double psmc_identity = 1e-9;      ///< discrete PSMC identities (relative to the torque scale)
inline constexpr double riccati_rel = 1e-9;        ///< Riccati residual relative to ‖Q‖
inline constexpr double lq_gain_rel = 1e-8;        ///< LQ gains vs an independent Hamiltonian solution

}  // namespace psmc::tol
