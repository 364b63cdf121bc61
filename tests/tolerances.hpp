#pragma once
// Every numerical tolerance of the test suite, in one place, with the reason for its size.
namespace psmc::tol {

// Arithmetic
inline constexpr double few_ulps = 1e-15;          ///< a value the code forms with the same few operations as the test (sums and products of O(1) numbers); relative where it multiplies a scale

// Dense linear algebra (tests/test_cholesky.cpp)
inline constexpr double cholesky_backward = 1e-14; ///< ‖LLᵀ − A‖/‖A‖ and the solve's backward error: n·eps for n ≤ 24
inline constexpr double cholesky_forward = 1e-9;   ///< forward error of the solve, relative: cond ≤ 1e6 gives ≤ ~1e-10

// Dynamics
inline constexpr double fd_step = 1e-6;            ///< central finite-difference step [rad]
inline constexpr double fd_jacobian = 1e-7;        ///< ∂g/∂q vs central differences (O(h²) + round-off/h)
inline constexpr double symmetric = 1e-12;         ///< relative asymmetry of M, ∂g/∂q
inline constexpr double closed_form = 1e-12;       ///< general code vs hand-derived 2-link arm (relative)
inline constexpr double crba_vs_rnea = 1e-12;      ///< M from CRBA vs columns of RNEA (relative)
inline constexpr double mujoco_rel = 1e-9;         ///< our dynamics vs MuJoCo 2.2.2 (issue: 1e-9 relative)
inline constexpr double kdl_rel = 1e-9;            ///< our dynamics vs KDL ChainDynParam (relative)
inline constexpr double kdl_frames = 1e-13;        ///< link frames (R, p) vs KDL's forward kinematics: products of k rotations
inline constexpr double specialised_vs_generic = 1e-12;  ///< the specialised dynamics kernels vs the generic path (Data::generic_kernels), relative: the same operations but the sin/cos of the joints (≤ 2 ulp apart)
inline constexpr double compiled_vs_generic = 1e-12;  ///< the compiled kernels (psmc codegen) vs the generic path, relative to each result's largest entry: the same equations with the parameter-only products folded and the sums in another order
inline constexpr double compiled_vs_generic_solve = 1e-10;  ///< q̈ of the generator vs the generic path on random chains: M factored in two operation orders, each solve within cond(M)·eps (random inertias give cond(M) up to ~1e5; 1.2e-12 seen with Clang)
inline constexpr double lanes_vs_scalar = 1e-12;  ///< a run in SIMD lanes vs the scalar loop, relative to each signal's largest value over the run: the same operations in the same order but the sin/cos (a few ulp apart), carried through a stable closed loop
inline constexpr double sincos_cells = 4.5e-16;    ///< sin/cos of a joint from its 1/32-rad cell centre vs std::sin/std::cos (absolute, values ≤ 1): 2 ulp of 1
inline constexpr double gravity_vs_rnea = 1e-12;   ///< g(q) vs RNEA(q, 0, 0) with gravity (relative)
inline constexpr double aba_vs_crba = 1e-10;       ///< q̈ by the articulated-body algorithm vs CRBA + Cholesky (relative to max(1, |q̈|)), random chains to k = 64: two solves of M, each within cond(M)·eps
inline constexpr double forward_inverse_roundtrip = 1e-11;  ///< RNEA of the forward dynamics' q̈ vs the τ it was given (relative to max(1, |τ|)): a solve with M
inline constexpr double coriolis_power_fd = 1e-7;  ///< q̇ᵀ c vs dT/dt by central differences (step 1e-6: O(h²) + round-off/h), relative to max(1, |dT/dt|)
inline constexpr double link_equation_residual = 1e-11;   ///< eq. (3) residual of the flexible-joint accelerations, recomputed by RNEA, relative to max(1, |τ_t|)
inline constexpr double motor_equation_residual = 1e-12;  ///< eq. (4) residual, relative to max(1, |τ_m|)
inline constexpr double flexible_joint_consistency = 1e-13;  ///< flexible_joint_derivative vs flexible_joint_accelerations: the same equations evaluated in another order (relative)
inline constexpr double point_jacobian_fd = 1e-8;  ///< point Jacobian vs central differences of the point's position [m/rad]
inline constexpr double point_jacobian_identity = 1e-12;  ///< Jᵀ F and J q̇ vs add_point_force and point_velocity: the same products

// Equivalent position (docs/method.md §2)
inline constexpr double qbar_residual = 1e-12;     ///< ‖g(q̄) − K_t(θ − q̄)‖∞ [N m]
inline constexpr double qbar_residual_accepted = 1e-9;  ///< the same residual of a q̄ the controller accepted on adversarial input [N m]: solver 1e-12 + round-off of |g| ~ 30
inline constexpr double qbar_converged = 1e-14;    ///< Newton error after 4 steps: round-off [rad]
inline constexpr double qbar_quadratic_floor = 1e-7;  ///< Newton error below which e_{j+1}/e_j² is round-off, not the quadratic rate [rad]
inline constexpr double qbar_at_equilibrium = 1e-12;  ///< q̄ vs q at a static equilibrium [rad]: the Newton stop tolerance

// Control (docs/method.md §3, §5)
inline constexpr double psmc_identity = 1e-9;      ///< discrete PSMC identities (relative to the torque scale)
inline constexpr double riccati_rel = 1e-9;        ///< Riccati residual relative to ‖Q‖
inline constexpr double lq_gain_rel = 1e-8;        ///< LQ gains vs an independent Hamiltonian solution
inline constexpr double riccati_scaled = 1e-9;     ///< scaled CARE residual ‖Res‖/(‖Q‖+2‖AᵀP‖+‖PGR⁻¹GᵀP‖): solve_care's acceptance tolerance
inline constexpr double riccati_rel_ill_conditioned = 1e-6;  ///< Riccati residual relative to ‖Q‖ of the ill-conditioned actuator set of an adversarial finding (its scaled residual meets riccati_scaled)
inline constexpr double riccati_scalar = 1e-12;    ///< P of a scalar CARE vs its closed form (relative to max(1, P))
inline constexpr double riccati_refusal_delta = 1e-4;  ///< a mode separation δ below which solve_care may refuse a nearly uncontrollable problem; a refusal above it is a bug
inline constexpr double scaled_residual_recomputed = 1e-3;  ///< design_lq's scaled residual vs the one recomputed in the test (relative: another evaluation order)
inline constexpr double scaled_residual_floor = 1e-14;  ///< the same, absolute: near the round-off floor both values are noise of a few ulps
inline constexpr double lq_spectrum_rel = 1e-8;    ///< the reported spectrum of Ā − F̄K vs an eigensolver run here (relative) ...
inline constexpr double lq_spectrum_abs = 1e-9;    ///< ... plus this absolute part
inline constexpr double lq_decoupling = 1e-9;      ///< off-block-diagonal gains, and equal actuators' gains, relative to ‖K‖ (the 3k-state design of decoupled joints)
inline constexpr double torque_formula_rel = 1e-12;  ///< τ_m vs the formula recomputed in the test, relative to 1 + |τ_m|
inline constexpr double feedback_linearisation = 1e-9;  ///< φ̈ + Ǩφ + Ďφ̇ vs v of eq. (22) at a sample, relative to 1 + |v|
inline constexpr double state_transfer = 1e-9;     ///< τ_m of a controller given another's state or staged gains vs that one's [N m]: their q̄ warm starts differ within the Newton tolerance
inline constexpr double safe_state_recomputed = 1e-6;  ///< the safe state's τ_m vs g(q̄) − D_a θ̇ recomputed from a cold-started q̄ [N m]
inline constexpr double bumpless_start = 1e-9;   ///< the first τ_m after a reset at a static equilibrium vs the holding torque g(q), relative to 1 + |g|: q̄'s Newton tolerance through K_φ/K_τI
inline constexpr double torque_loop_settled = 1e-3;  ///< settled transmission torque vs τ_r, relative to |τ_r|
inline constexpr double pd_static_error = 1e-3;    ///< link position of the settled saturated PD vs q_d [rad] (K_I = 0: its static error)
inline constexpr double saturate_rounding = 4e-16; ///< saturate(x, Γ) vs Γ sat(x/Γ), relative to Γ: the division and product round twice
inline constexpr double rate_from_integrals = 1e-14;  ///< ȧ_n vs (a_n − a_{n−1})/T, relative to (|a_n| + |a_{n−1}|)/T: round-off of the difference
inline constexpr double continuous_unsaturated = 1e-12;  ///< ä of the continuous PSMC below saturation vs (σ − ȧ)/λ [rad/s²]
inline constexpr double lambda_continuity = 1e-6;  ///< τ_c at λ → 0 (λ = 1e-12) vs λ = 0, relative to the torque scale
inline constexpr double memory_visible = 1e-6;     ///< a difference of τ_c from the memoryless PID counted as visible, relative to Γ
inline constexpr double euler_order_ratio_min = 1.6;  ///< discrete PSMC error ratio when halving T (first order: 2; pre-asymptotic spread)
inline constexpr double euler_order_ratio_max = 2.5;
inline constexpr double discrete_to_continuous_a = 5e-3;  ///< discrete PSMC vs the continuous one at the smallest T: a, relative to its scale
inline constexpr double discrete_to_continuous_tau = 1e-2;  ///< the same for τ_c, relative to Γ
inline constexpr double jump_push = 0.02;          ///< τ_c at a jump Δ vs K_D Δ/λ, relative: O(T/λ) and the K_P share
inline constexpr double proxy_lag = 1.0;           ///< proxy vs the continuous lag Δ(1 − e^{−t/λ}), in units of Δ T/λ (an O(T/λ) error)
inline constexpr double pid_settled = 0.05;        ///< settled τ_c vs K_P Δ, relative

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
inline constexpr double metrics_exact = 1e-12;       ///< metrics of synthetic signals (and recorded energies) vs hand-computed values
/// rise time of a sampled 1 − e^{−t/τ} vs τ ln 9: linear interpolation between samples puts each
/// crossing at most h²/(8τ) late (2.5e-6 s for h = 1 ms, τ = 50 ms), two crossings
inline constexpr double metrics_interpolation = 5e-6;
inline constexpr double reference_sampler = 1e-12;   ///< ReferenceSampler vs evaluate() over 400 s of slow sines, relative to A (A ω for q̇_d); evaluate's own ψ is rounded by ~2e-13 rad there
inline constexpr double reference_sampler_drift = 1e-13;  ///< what the sampler's phasor recurrence may add to the direct evaluation's error (relative to A)
inline constexpr double reference_rate = 1e-14;    ///< q̇_d of a sine term vs A ω cos(…) written in the test [rad/s]: a few ulps of A ω
inline constexpr double reference_fd = 1e-8;       ///< q̇_d vs central differences of q_d (step 1e-6) [rad/s]
inline constexpr double summation_order = 1e-12;   ///< two sums of the same terms in another order [rad]
inline constexpr double noise_rms = 3e-4;          ///< RMS of 20000 Gaussian samples vs σ = 0.01 [rad/s]: 6 standard errors (σ/√(2n) = 5e-5)
inline constexpr double sample_time = 1e-12;       ///< a reported time vs n T [s]
inline constexpr double equilibrium_acceleration = 1e-12;  ///< accelerations at an equilibrium state [rad/s²]
inline constexpr double mujoco_rotor_bias = 1e-12; ///< bias torque of MuJoCo's rotor bodies (1e-12 kg on a principal axis through the CoM) [N m]
inline constexpr double mujoco_timestep = 1e-18;   ///< MuJoCo's timestep vs T / substeps [s]: a few ulps of 5e-4
inline constexpr double hook_run_agreement = 1e-12;  ///< the MuJoCo plant vs ours over one sample with the same RK4 and a zero external torque hook [state units]
inline constexpr double fastest_mode_closed_form = 1e-9;  ///< |s| of one link on one actuator vs sqrt(K_t (1/I + 1/B)) [rad/s]


// Controller safety (docs/controllers.md)
inline constexpr double deadbeat_pole = 1e-9;      ///< θ̇(T)/θ̇_n of the sampled motor damper at the deadbeat damping vs 0
inline constexpr double bound_slack = 1e-12;       ///< relative slack of a computed damping against its analytic bound (round-off)
inline constexpr double safe_state_torque = 1e-9;  ///< τ_r of the safe state vs the held g(q̄), relative to 1 + |g|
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

// Stability analysis (docs/stability.md)
inline constexpr double sampled_jacobian_fd = 1e-7;  ///< sampled-loop Jacobian vs the closed form: FD (O(h²) ≈ 1e-12) + RK4 with 50 sub-steps vs exp (≈ 1e-12) + round-off/h
inline constexpr double sampled_eigenvalue_fd = 1e-7;  ///< eigenvalues of two matrices that agree to sampled_jacobian_fd (simple eigenvalues)
inline constexpr double decoupled_eigenvalue = 1e-12;  ///< eigenvalue of a state that does not couple to the loop vs 1
inline constexpr double mode_from_eigenvalue = 1e-9;  ///< a mode's s vs ln(z)/T [1/s]
inline constexpr double continuous_jacobian_fd = 1e-5;  ///< continuous-loop Jacobian vs the closed form, relative to its largest entry: FD only (no integrator)
inline constexpr double continuous_spectrum_rel = 1e-6;  ///< its eigenvalues vs the closed form's (relative) ...
inline constexpr double continuous_spectrum_abs = 1e-9;  ///< ... plus this absolute part [1/s]
inline constexpr double sampled_vs_continuous_rate = 0.05;  ///< max Re s of the sampled loop at a short T vs the continuous one's, relative (z ≈ e^{sT})
inline constexpr double jacobian_step_independence = 1e-6;  ///< sampled Jacobians with FD steps 1e-5 and 1e-7, relative to the largest entry
inline constexpr double spectral_radius_step_independence = 1e-8;  ///< their spectral radii
inline constexpr double equilibrium_residual = 1e-12;  ///< analyze_stability's fixed-point residual at compact4's rest equilibrium (closed-form equilibrium: round-off)
inline constexpr double guard_natural_frequency = 5.0;  ///< the guard's worst mode vs the 130 rad/s of docs/stability.md [rad/s]

// Interaction (docs/interaction.md)
inline constexpr double contact_force = 1e-9;      ///< spring and pulse forces (~1e3 N) and their joint torques vs the formula written in the test [N, N m]
inline constexpr double contact_off_axis = 1e-12;  ///< the components of a wall force along the wall [N]

// Rendered video (docs/render.md, tests/render/test_render.cpp)
inline constexpr double log_interpolation = 1e-12;  ///< sample_log vs the hand-computed linear interpolation of two rows
inline constexpr double video_duration = 1e-3;     ///< ffprobe's duration vs frames / fps [s]: the MP4 time base
inline constexpr double frame_not_blank_stddev = 10.0;  ///< a rendered frame's pixel standard deviation is above this (0..255; a blank frame has 0)
inline constexpr double arm_moved_pixels = 0.01;   ///< fraction of pixels that change between the first and the last frame of the step run (without the overlay)
inline constexpr int pixel_change = 24;            ///< a pixel channel differing by more than this has changed (H.264 noise is below it)

// Studies (docs/studies.md)
inline constexpr double scaled_model_bound = 1e-12;  ///< λ_min/λ_max of M(q) of a scaled model vs min/max factor × the base's: eigenvalue round-off (relative)

}  // namespace psmc::tol
