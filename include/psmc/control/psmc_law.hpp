#pragma once
// Proxy-based sliding mode control (PSMC, eq. 10–19) as pure per-sample laws, and the
// torque-limited PID of the baseline (docs/method.md §4). Everything is per joint (diagonal gains held as
// vectors of k entries); no model, no gravity: the controllers that add g(q̄) and form σ from
// q_d, q̄ wrap these functions. The step functions never allocate: outputs go into
// caller-provided vectors or a preallocated state/output struct. docs/psmc.md has the maths.
#include <Eigen/Core>

#include "psmc/fwd.hpp"

namespace psmc {

/// Saturation (footnote 4): sat(x) = max(−1, min(1, x)) = x / max(1, |x|). NaN stays NaN.
constexpr double sat(double x) noexcept { return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); }

/// Γ sat(x / Γ) for Γ > 0, computed as a clamp of x to [−Γ, Γ]: exact (no rounding, so
/// |result| ≤ Γ always) and well defined for Γ = +∞ (then the result is x). NaN stays NaN.
constexpr double saturate(double x, double Gamma) noexcept {
  return x > Gamma ? Gamma : (x < -Gamma ? -Gamma : x);
}

/// Diagonal gains of the PSMC / PID, one entry per joint, all of size k.
struct PsmcGains {
  Eigen::VectorXd K_P;    ///< [k] proportional gain of the virtual coupling (eq. 10) [N m/rad]
  Eigen::VectorXd K_I;    ///< [k] integral gain [N m/(rad s)]
  Eigen::VectorXd K_D;    ///< [k] derivative gain [N m s/rad]
  Eigen::VectorXd Gamma;  ///< [k] torque limit Γ of the sliding mode (eq. 12) [N m]; +∞ allowed
  Eigen::VectorXd lambda; ///< [k] diagonal of Λ, sliding time constant (eq. 13) [s]
};

/// State of the discrete PSMC: the proxy integral and its rate at the previous sample.
/// ȧ_{n−1} is kept instead of a_{n−2} (docs/method.md §3 names these two states) so that the rate is
/// never recovered as a difference of two large integrals. Reset = zeros.
struct DiscretePsmcState {
  Eigen::VectorXd a1;   ///< [k] a_{n−1} = ∫(p − q̄) dt at the previous sample [rad s]
  Eigen::VectorXd da1;  ///< [k] ȧ_{n−1} = (a_{n−1} − a_{n−2})/T = p_{n−1} − q̄_{n−1} [rad]
  /// Sizes both vectors to k and zeroes them (allocates only if k changes).
  void reset(Eigen::Index k) {
    a1.setZero(k);
    da1.setZero(k);
  }
};

/// Everything one discrete PSMC sample produces (preallocate with resize(k)).
struct DiscretePsmcOutput {
  Eigen::VectorXd tau_c;  ///< [k] τ_c, PSMC torque without gravity, |τ_c| ≤ Γ [N m]
  Eigen::VectorXd a;      ///< [k] a_n [rad s]
  Eigen::VectorXd da;     ///< [k] ȧ_n = (a_n − a_{n−1})/T = p_n − q̄_n, proxy error [rad]
  Eigen::VectorXd dda;    ///< [k] ä_n = (ȧ_n − ȧ_{n−1})/T [rad/s]
  Eigen::VectorXd sigma;  ///< [k] σ_n as given (eq. 14) [rad]
  Eigen::VectorXd p;      ///< [k] proxy position p_n = q̄_n + ȧ_n [rad]
  /// Sizes every vector to k (allocates only if k changes); values are left unspecified.
  void resize(Eigen::Index k) {
    tau_c.resize(k);
    a.resize(k);
    da.resize(k);
    dda.resize(k);
    sigma.resize(k);
    p.resize(k);
  }
};

/// One sample of the discrete-time PSMC (docs/method.md §3; backward Euler of eq. 16 solved exactly with
/// the identity of eq. 17, after Kikuuwe et al. 2010). Per joint, with ȧ_{n−1} = state.da1:
///   K_A  = K_D + K_P T + K_I T²
///   τ*   = K_A σ_n/(T+λ) + K_I a_{n−1} + ((K_P + K_I T) λ − K_D) ȧ_{n−1}/(T+λ)
///   τ_c  = Γ sat(τ*/Γ)
///   ȧ_n  = ((τ_c − K_I a_{n−1}) T + K_D ȧ_{n−1}) / K_A,   a_n = a_{n−1} + T ȧ_n
/// (the last line is docs/method.md §3's a_n = (T²τ_c + (2K_D + K_P T) a_{n−1} − K_D a_{n−2})/K_A
/// rewritten in the rate), ä_n = (ȧ_n − ȧ_{n−1})/T, p_n = q̄_n + ȧ_n. Then the state advances
/// (a_{n−1} ← a_n, ȧ_{n−1} ← ȧ_n).
/// sigma, qbar [k]; state and out must already have size k (reset/resize), gains validated by
/// validate_gains(gains, PsmcLaw::discrete, T). Returns false (and changes nothing) on a size mismatch.
/// noexcept, no allocation.
bool discrete_psmc_step(const PsmcGains& gains, double T,
                        const VecRef& sigma,
                        const VecRef& qbar, DiscretePsmcState& state,
                        DiscretePsmcOutput& out) noexcept;

/// Continuous PSMC (eq. 18–19 without g): for the states a, ȧ and the error σ, per joint
///   ψ   = σ − ȧ
///   τ_c = Γ sat(Γ^{-1}(K_D λ^{-1} ψ + K_P ȧ + K_I a))        (eq. 19 minus g(q̄))
///   ä   = K_D^{-1}(τ_c − K_P ȧ − K_I a)                      (eq. 18)
/// sigma, a, da, tau_c, dda [k]; gains validated by validate_gains(gains, PsmcLaw::continuous)
/// (λ > 0, K_D > 0).
/// Returns false (and changes nothing) on a size mismatch. noexcept, no allocation.
bool continuous_psmc(const PsmcGains& gains, const VecRef& sigma,
                     const VecRef& a,
                     const VecRef& da, VecMut tau_c,
                     VecMut dda) noexcept;

/// State of the torque-limited PID: the integral of the error. Reset = zeros.
struct PdState {
  Eigen::VectorXd integral;  ///< [k] ∫e dt up to and including the last sample [rad s]
  void reset(Eigen::Index k) { integral.setZero(k); }
};

/// One sample of the torque-limited PD(+I) on q̄ (docs/method.md §4, after Albu-Schäffer et al. 2012):
///   I_n = I_{n−1} + T e_n   (backward Euler, the current sample included; no anti-windup)
///   τ   = Γ sat(Γ^{-1}(K_P e_n + K_D ė_n + K_I I_n))
/// with e = q_d − q̄, ė = q̇_d − q̄̇ [k]. λ is not used. tau [k]; state sized by reset(k).
/// Gains validated by validate_gains(gains, PsmcLaw::saturated_pid, T). Returns false (and changes nothing) on
/// a size mismatch. noexcept, no allocation.
bool saturated_pid_step(const PsmcGains& gains, double T,
                        const VecRef& e,
                        const VecRef& de, PdState& state,
                        VecMut tau) noexcept;

/// The law a PsmcGains is validated for (validate_gains).
enum class PsmcLaw {
  discrete,                  ///< discrete_psmc_step (docs/method.md §3, eq. 17)
  continuous,                ///< continuous_psmc (eq. 18–19)
  saturated_pid,             ///< saturated_pid_step (docs/method.md §4)
  saturated_pid_continuous,  ///< the saturated PID in the simulator's continuous form
};

/// Checks gains (and the sample time T where the law uses it) for `law`; throws
/// psmc::InputError("", key, msg) with key one of K_P, K_I, K_D, Gamma, lambda, K_A, T. Every law:
/// k ≥ 1 and equal sizes, finite K_P, K_I, K_D ≥ 0, Γ > 0 (+∞ allowed, NaN not); λ of size k,
/// finite and ≥ 0 (not for the saturated PID, which ignores λ). Then:
///   discrete: T > 0 finite and K_A = K_D + K_P T + K_I T² > 0 for every joint (so K_D = 0 or
///     λ = 0 are fine);
///   continuous: λ > 0 and K_D > 0 (eq. 18 divides by both); T is not used;
///   saturated_pid: T > 0 finite;
///   saturated_pid_continuous: T > 0 finite and K_D > 0.
void validate_gains(const PsmcGains& gains, PsmcLaw law, double T = 0.0);

}  // namespace psmc
