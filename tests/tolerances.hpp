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

// Equivalent position (docs/method.md §2)
inline constexpr double qbar_residual = 1e-12;     ///< ‖g(q̄) − K_t(θ − q̄)‖∞ [N m]

// Control (docs/method.md §3, §5)
inline constexpr double psmc_identity = 1e-9;      ///< discrete PSMC identities (relative to the torque scale)
inline constexpr double riccati_rel = 1e-9;        ///< Riccati residual relative to ‖Q‖
inline constexpr double lq_gain_rel = 1e-8;        ///< LQ gains vs an independent Hamiltonian solution
inline constexpr double riccati_scaled = 1e-9;     ///< scaled CARE residual ‖Res‖/(‖Q‖+2‖AᵀP‖+‖PGR⁻¹GᵀP‖): solve_care's acceptance tolerance

// Simulator (docs/simulator.md)
inline constexpr double rk4_order_ratio_min = 14.0;  ///< RK4 error ratio when halving h (4th order: 16; pre-asymptotic spread)
inline constexpr double rk4_order_ratio_max = 18.0;
inline constexpr double rk4_energy_ratio_max = 36.0;  ///< passive energy drift ratio: O(h^5) on oscillatory motion (32) + spread
inline constexpr double dopri5_vs_exact = 1e-9;      ///< dopri5 (tol 1e-12) vs the matrix exponential [rad]
inline constexpr double rk4_vs_dopri5 = 1e-6;        ///< default fixed-step vs the reference on the paper scenarios [rad] (docs/simulator.md)
inline constexpr double discrete_vs_continuous = 1e-3;  ///< discrete PSMC at T = 0.1 ms vs the continuous form [rad] (docs/simulator.md)
inline constexpr double plant_agreement = 1e-6;      ///< our plant vs the MuJoCo plant, same controller, RK4 at the same step [rad] (docs/mujoco.md)
inline constexpr double energy_rel_dopri5 = 1e-9;    ///< passive energy drift over 1 s with dopri5 (tol 1e-12), relative
inline constexpr double energy_monotone_slack = 1e-12;  ///< allowed rise of the damped energy per sample, relative to E0 (round-off)
inline constexpr double metrics_exact = 1e-12;       ///< metrics of synthetic signals vs hand-computed values
/// rise time of a sampled 1 − e^{−t/τ} vs τ ln 9: linear interpolation between samples puts each
/// crossing at most h²/(8τ) late (2.5e-6 s for h = 1 ms, τ = 50 ms), two crossings
inline constexpr double metrics_interpolation = 5e-6;
inline constexpr double reference_sampler = 1e-12;   ///< ReferenceSampler vs evaluate() over 400 s of slow sines, relative to A (A ω for q̇_d); evaluate's own ψ is rounded by ~2e-13 rad there
inline constexpr double reference_sampler_drift = 1e-13;  ///< what the sampler's phasor recurrence may add to the direct evaluation's error (relative to A)


// Controller safety (docs/controllers.md)
/// Allowed rise of the held energy of a faulted plant above its value at the fault, relative:
/// the sampled damper −D θ̇(t_n) can move energy between the motor and the spring within a
/// sample (the 1-DOF analysis of docs/controllers.md finds at most ~20 % from the worst initial
/// direction at the cap); the energy still decays over the run.
inline constexpr double safe_state_energy_transient = 0.2;

// Shipped robots (docs/robots.md)
inline constexpr double start_pose_sigma_min = 0.02;  ///< smallest singular value of the flange Jacobian (6×k) at a scenario's start pose: away from kinematic singularities [m/rad]

// Gain design (docs/gain_design.md)
inline constexpr double gain_design_equilibrium = 1e-9;  ///< analyze_stability's fixed-point residual at a design pose (Gauss–Newton, round-off of the held torques)
/// ρ of the design (closed-form equilibrium, chain-rule Jacobian over the plant and controller
/// halves of Φ) vs analyze_stability (Gauss–Newton equilibrium, central differences of Φ itself);
/// both are central differences with step 1e-6, whose truncation and round-off differ: measured
/// 9e-7 on the paper's gains on compact4 with B₃ = B₄ = 0.3.
inline constexpr double gain_design_rho = 2e-6;
inline constexpr double gain_design_damping = 1e-6;      ///< ζ from the design's Jacobian vs analyze_stability's (different equilibrium solve: FD noise ~1e-8)

}  // namespace psmc::tol
