// Per-sample PSMC laws (eq. 10–19, docs/method.md §3) and the torque-limited PID (docs/method.md §4).
// All loops are over scalars so that nothing here can allocate.
#include "psmc/control/psmc_law.hpp"

#include <cmath>
#include <initializer_list>
#include <string>

#include "psmc/errors.hpp"

namespace psmc {
namespace {

// True when every size equals k (the laws' only precondition they can check without throwing).
bool all_sized(Eigen::Index k, std::initializer_list<Eigen::Index> sizes) noexcept {
  for (Eigen::Index n : sizes)
    if (n != k) return false;
  return true;
}

// "joint j+1: NAME = VALUE, expected WHAT" for an InputError message (joints counted from 1, as
// in the model and controller messages).
std::string joint_message(Eigen::Index j, const char* name, double value, const char* expected) {
  return "joint " + std::to_string(j + 1) + ": " + name + " = " + std::to_string(value) +
         ", expected " + expected;
}

// Sizes and signs shared by every validation. lambda_needed: λ must have size k and be ≥ 0.
void validate_common(const PsmcGains& g, bool lambda_needed) {
  const Eigen::Index k = g.K_P.size();
  if (k < 1) throw InputError("", "K_P", "no joints (K_P is empty)");
  auto same_size = [k](const Eigen::VectorXd& v, const char* key) {
    if (v.size() != k)
      throw InputError("", key,
                       "has " + std::to_string(v.size()) + " entries, K_P has " +
                           std::to_string(k));
  };
  same_size(g.K_I, "K_I");
  same_size(g.K_D, "K_D");
  same_size(g.Gamma, "Gamma");
  if (lambda_needed) same_size(g.lambda, "lambda");
  for (Eigen::Index j = 0; j < k; ++j) {
    // Gains: finite and non-negative.
    if (!std::isfinite(g.K_P[j]) || g.K_P[j] < 0.0)
      throw InputError("", "K_P", joint_message(j, "K_P", g.K_P[j], "finite and >= 0"));
    if (!std::isfinite(g.K_I[j]) || g.K_I[j] < 0.0)
      throw InputError("", "K_I", joint_message(j, "K_I", g.K_I[j], "finite and >= 0"));
    if (!std::isfinite(g.K_D[j]) || g.K_D[j] < 0.0)
      throw InputError("", "K_D", joint_message(j, "K_D", g.K_D[j], "finite and >= 0"));
    // Γ: positive; +∞ (no torque limit, property iv) is allowed, NaN is not.
    if (std::isnan(g.Gamma[j]) || !(g.Gamma[j] > 0.0))
      throw InputError("", "Gamma", joint_message(j, "Gamma", g.Gamma[j], "> 0 (inf allowed)"));
    if (lambda_needed && (!std::isfinite(g.lambda[j]) || g.lambda[j] < 0.0))
      throw InputError("", "lambda", joint_message(j, "lambda", g.lambda[j], "finite and >= 0"));
  }
}

// T must be a positive finite sample time.
void validate_T(double T) {
  if (!std::isfinite(T) || !(T > 0.0))
    throw InputError("", "T", "sample time T = " + std::to_string(T) + ", expected finite and > 0");
}

}  // namespace

void validate_gains(const PsmcGains& gains, PsmcLaw law, double T) {
  const bool pid = law == PsmcLaw::saturated_pid || law == PsmcLaw::saturated_pid_continuous;
  validate_common(gains, !pid);
  if (law != PsmcLaw::continuous) validate_T(T);
  for (Eigen::Index j = 0; j < gains.K_P.size(); ++j) {
    if (law == PsmcLaw::discrete) {
      // K_A = K_D + K_P T + K_I T² is the divisor of the a_n update.
      const double K_A = gains.K_D[j] + gains.K_P[j] * T + gains.K_I[j] * T * T;
      if (!(K_A > 0.0) || !std::isfinite(K_A))
        throw InputError("", "K_A",
                         joint_message(j, "K_A = K_D + K_P T + K_I T^2", K_A,
                                       "> 0 (K_D, K_P and K_I cannot all be 0)"));
    }
    // Eq. (18) divides by λ (the PSMC) and by K_D.
    if (law == PsmcLaw::continuous && !(gains.lambda[j] > 0.0))
      throw InputError("", "lambda",
                       joint_message(j, "lambda", gains.lambda[j], "> 0 for the continuous form"));
    if ((law == PsmcLaw::continuous || law == PsmcLaw::saturated_pid_continuous) && !(gains.K_D[j] > 0.0))
      throw InputError("", "K_D",
                       joint_message(j, "K_D", gains.K_D[j], "> 0 for the continuous form"));
  }
}

bool discrete_psmc_step(const PsmcGains& gains, double T,
                        const VecRef& sigma,
                        const VecRef& qbar, DiscretePsmcState& state,
                        DiscretePsmcOutput& out) noexcept {
  const Eigen::Index k = gains.K_P.size();
  if (!all_sized(k, {gains.K_I.size(), gains.K_D.size(), gains.Gamma.size(), gains.lambda.size(), sigma.size(),
                     qbar.size(), state.a1.size(), state.da1.size(), out.tau_c.size(), out.a.size(), out.da.size(),
                     out.dda.size(), out.sigma.size(), out.p.size()}))
    return false;
  for (Eigen::Index j = 0; j < k; ++j) {
    const double K_P = gains.K_P[j], K_I = gains.K_I[j], K_D = gains.K_D[j];
    const double lambda = gains.lambda[j];
    const double a1 = state.a1[j], da1 = state.da1[j];
    // K_A = K_D + K_P T + K_I T²: the torque per unit ȧ_n, times T.
    const double K_A = K_D + K_P * T + K_I * T * T;
    // τ*: the torque that makes the discrete sliding variable s_n vanish.
    const double tau_star = K_A * sigma[j] / (T + lambda) + K_I * a1 +
                            ((K_P + K_I * T) * lambda - K_D) * da1 / (T + lambda);
    // τ_c = Γ sat(τ*/Γ), as an exact clamp (also for Γ = +∞).
    const double tau_c = saturate(tau_star, gains.Gamma[j]);
    // ȧ_n from τ_c = K_D ä_n + K_P ȧ_n + K_I a_n with the backward differences.
    const double da = ((tau_c - K_I * a1) * T + K_D * da1) / K_A;
    const double a = a1 + T * da;
    out.tau_c[j] = tau_c;
    out.a[j] = a;
    out.da[j] = da;
    out.dda[j] = (da - da1) / T;
    out.sigma[j] = sigma[j];
    out.p[j] = qbar[j] + da;
    // Advance: a_{n−1} ← a_n, ȧ_{n−1} ← ȧ_n.
    state.a1[j] = a;
    state.da1[j] = da;
  }
  return true;
}

bool continuous_psmc(const PsmcGains& gains, const VecRef& sigma,
                     const VecRef& a,
                     const VecRef& da, VecMut tau_c,
                     VecMut dda) noexcept {
  const Eigen::Index k = gains.K_P.size();
  if (!all_sized(k, {gains.K_I.size(), gains.K_D.size(), gains.Gamma.size(), gains.lambda.size(), sigma.size(),
                     a.size(), da.size(), tau_c.size(), dda.size()}))
    return false;
  for (Eigen::Index j = 0; j < k; ++j) {
    const double K_P = gains.K_P[j], K_I = gains.K_I[j], K_D = gains.K_D[j];
    // ψ = σ − ȧ, the sliding error seen by the proxy.
    const double psi = sigma[j] - da[j];
    // PID coupling torque without the derivative term.
    const double tau_PI = K_P * da[j] + K_I * a[j];
    // Eq. (19) without g: τ_c = Γ sat(Γ^{-1}(K_D λ^{-1} ψ + K_P ȧ + K_I a)).
    const double t = saturate(K_D * psi / gains.lambda[j] + tau_PI, gains.Gamma[j]);
    tau_c[j] = t;
    // Eq. (18): ä = K_D^{-1}(τ_c − K_P ȧ − K_I a).
    dda[j] = (t - tau_PI) / K_D;
  }
  return true;
}

bool saturated_pid_step(const PsmcGains& gains, double T,
                        const VecRef& e,
                        const VecRef& de, PdState& state,
                        VecMut tau) noexcept {
  const Eigen::Index k = gains.K_P.size();
  if (!all_sized(k, {gains.K_I.size(), gains.K_D.size(), gains.Gamma.size(), e.size(), de.size(),
                     state.integral.size(), tau.size()}))
    return false;
  for (Eigen::Index j = 0; j < k; ++j) {
    // Backward-Euler integral, current sample included.
    state.integral[j] += T * e[j];
    // τ = Γ sat(Γ^{-1}(K_P e + K_D ė + K_I ∫e)).
    tau[j] = saturate(gains.K_P[j] * e[j] + gains.K_D[j] * de[j] + gains.K_I[j] * state.integral[j],
                      gains.Gamma[j]);
  }
  return true;
}

}  // namespace psmc
