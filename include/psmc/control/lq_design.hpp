#pragma once
// Offline LQ design of the torque loop (docs/method.md §5, paper eq. 22–30): the augmented
// transmission model (Ā, F̄), the Riccati solution P with prescribed degree of
// stability μ, the gain K_LQ = R⁻¹F̄ᵀP split into its blocks K_φ, K_φ̇, K_τI, and the
// checks that make the design trustworthy (Riccati residual, closed-loop spectrum).
#include <Eigen/Core>
#include <string>

#include "psmc/math/care.hpp"

namespace psmc {

/// Scalar weights of the default LQ cost (docs/method.md §5; the paper's "Q = diag(10³K_I, 10²D_I,
/// 10 I_4)" is garbled, the project reads it as below):
///   Q = diag(q_phi I_k, q_dphi I_k, q_tauI I_k) [3k×3k],  R = r I_k [k×k],
/// and mu is the prescribed degree of stability μ of eq. (29).
struct LqWeights {
  double q_phi = 1e3;   ///< weight of the transmission deflection φ
  double q_dphi = 1e2;  ///< weight of the deflection rate φ̇
  double q_tauI = 10.0; ///< weight of the integrated torque error τ̃_I, eq. (26)
  double r = 1.0;       ///< weight of the feedback input v_fb
  double mu = 1.0;      ///< degree of stability μ ≥ 0 [1/s]
};

/// Checks the weights of ControllerParams::lq (docs/method.md §5): q_phi, q_dphi, q_tauI and r
/// > 0, mu >= 0, all finite. Throws InputError("", "lq", …) naming the rule.
void validate_lq_weights(const LqWeights& w);

/// Result of design_lq: every quantity of the design, so callers can inspect and report it.
struct LqDesign {
  Eigen::MatrixXd A_bar;  ///< [3k×3k] Ā = [[A, 0], [−C, 0]], eq. (27)
  Eigen::MatrixXd F_bar;  ///< [3k×k]  F̄ = [F; 0], eq. (27)
  Eigen::MatrixXd K;      ///< [k×3k]  K_LQ = R⁻¹F̄ᵀP, below eq. (30)
  Eigen::VectorXd K_phi;  ///< [k] diagonal of K(:, 0:k)    (gain on φ)
  Eigen::VectorXd K_dphi; ///< [k] diagonal of K(:, k:2k)   (gain on φ̇)
  Eigen::VectorXd K_tauI; ///< [k] diagonal of K(:, 2k:3k)  (gain on τ̃_I)
  Eigen::MatrixXd P;      ///< [3k×3k] stabilising solution of eq. (30), symmetric positive definite
  Eigen::VectorXcd eigenvalues;  ///< [3k] spectrum of Ā − F̄K (all real parts < −μ)
  /// ‖(Ā+μI)ᵀP + P(Ā+μI) + Q − P F̄ R⁻¹ F̄ᵀ P‖_F / max(1, ‖Q‖_F)
  double residual = 0;
  /// Scaled residual ‖Res‖_F / (‖Q‖_F + 2‖(Ā+μI)ᵀP‖_F + ‖P F̄ R⁻¹ F̄ᵀ P‖_F) ≤ 1e-9 (the
  /// acceptance test, see CareSolution)
  double scaled_residual = 0;
  int newton_steps = 0;  ///< Newton refinement steps applied to SB02OD's solution
  /// Largest |entry| of K outside the diagonals of its three k×k blocks (0 for decoupled joints).
  double max_off_diagonal = 0;
  double mu = 1;  ///< degree of stability used
};

/// LQ design of the torque loop with degree of stability μ, eq. (29)–(30), general weights.
/// Model (docs/method.md §5, eq. 22–27): Ǩ = B⁻¹K_t, Ď = B⁻¹D_t, A = [[0, I], [−Ǩ, −Ď]], F = [0; I],
/// C = [K_t, D_t]; Ā = [[A, 0], [−C, 0]], F̄ = [F; 0]. Solves the CARE for (Ā + μI, F̄, Q, R)
/// on the full 3k-state system (solve_care: balancing, SB02OD, Newton refinement, scaled
/// residual ≤ 1e-9) and checks every eigenvalue of Ā − F̄K has real part < −μ.
/// K_t, D_t, B: [k] diagonals (K_t > 0, B > 0); Q: [3k×3k] symmetric PSD; R: [k×k]
/// symmetric PD; mu ≥ 0. Throws LqDesignError (message names the reason) on bad sizes,
/// non-finite input, B ≤ 0 or K_t < 0, Q not PSD, R not PD, (Ā+μI, F̄) not stabilisable
/// (e.g. a joint with K_t = 0), (Q^{1/2}, Ā+μI) not detectable, solver failure, an
/// inaccurate or non-stabilising solution, or a closed-loop eigenvalue with real part ≥ −μ;
/// the messages of the Riccati stage end with the actuator set (K_t, D_t, B, mu).
LqDesign design_lq(const Eigen::VectorXd& K_t, const Eigen::VectorXd& D_t, const Eigen::VectorXd& B,
                   const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, double mu);

/// Same as above with Q = diag(q_phi I_k, q_dphi I_k, q_tauI I_k), R = r I_k, μ = w.mu.
LqDesign design_lq(const Eigen::VectorXd& K_t, const Eigen::VectorXd& D_t, const Eigen::VectorXd& B,
                   const LqWeights& w = {});

/// The LQ weight a design_lq failure is about (docs/errors.md, section 6), so that a caller can
/// name the key or option the user wrote: q (Q, its weights q_phi, q_dphi, q_tauI), r (R), mu.
enum class LqWeight { none, q, r, mu };

/// What design_lq throws: what() is "design_lq: " + text; `weight` is the weight it is about.
struct LqDesignError : DesignError {
  LqDesignError(LqWeight weight_, const std::string& text_)
      : DesignError("design_lq: " + text_), weight(weight_), text(text_) {}
  LqWeight weight;   ///< the weight the failure is about (none: the actuators, the solver, ...)
  std::string text;  ///< the message without "design_lq: "
};

}  // namespace psmc
