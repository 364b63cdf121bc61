// Adversarial tests (docs/hardening.md): every controller fed with more than 10⁶ sensor samples
// in total, drawn from plausible motion, extreme values, NaN, ±Inf, denormals, exact range
// boundaries and sudden jumps; and the LQ design on random valid and invalid actuator sets.
//
// The expected fault bits are computed here from the conditions of docs/controllers.md
// ("Faults and the safe state"), not from the controller's own checks:
//   bit 1  any of θ, θ̇, q, q̇ is NaN or ±Inf (the range of a non-finite sample is not judged)
//   bit 2  θ or q outside [q_min − range_margin, q_max + range_margin], or |θ̇|, |q̇| > max_speed
//   bit 4  q_d or q̇_d is NaN or ±Inf
//   bit 8  Newton–Raphson not converged in r_max steps (cascade only): accepted only when the
//          command reports r_max steps or a non-finite residual
//   bit 16 τ_m not finite: for Tomei predicted exactly from the documented law
// A fault latches (the bits of the first faulty sample stay until reset), the safe state has
// τ_c = 0 and τ_m = g(q̄_last) − D_a θ̇ (or g(q̄_last) when θ̇ is unusable).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "psmc/control/controller.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/control/lq_design.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "tolerances.hpp"

using namespace psmc;
using Kind = ControllerParams::Kind;
using Form = ControllerParams::Form;

namespace {

using Lim = std::numeric_limits<double>;

/// Samples per controller: six controllers share the 10⁶ samples of the issue.
constexpr long kSamplesPerController = 350000;

const Model& robot() {
  static const Model m = io::load_default_robot();
  return m;
}

/// One controller under test.
struct Subject {
  const char* name;
  Kind kind;
  Form form;
  double K_I;  ///< > 0: the PID variant
};

std::ostream& operator<<(std::ostream& os, const Subject& s) { return os << s.name; }

const Subject kSubjects[] = {
    {"psmc_discrete", Kind::psmc, Form::discrete, 0.0},   {"psmc_continuous", Kind::psmc, Form::continuous, 0.0},
    {"pd_discrete", Kind::pd, Form::discrete, 0.0},       {"pd_continuous", Kind::pd, Form::continuous, 0.0},
    {"pid_discrete", Kind::pd, Form::discrete, 50.0},     {"tomei", Kind::tomei, Form::discrete, 0.0},
};

/// Classes of samples drawn by the adversary (counted for the report).
enum Cls { kPlausible, kExtreme, kNaN, kInf, kDenormal, kJump, kBoundary, kBadReference, kClsCount };
const char* const kClsName[kClsCount] = {"plausible", "extreme", "nan", "inf", "denormal", "jump", "boundary",
                                         "bad_reference"};

/// Draws sensor samples: a slowly moving plausible "true" state, and per sample one of the
/// adversarial classes applied to a copy of it (a jump moves the true state itself).
class Adversary {
 public:
  Adversary(const Model& m, const ControllerParams& p, std::uint64_t seed)
      : m_(m), p_(p), rng_(seed), d_(m), base_(m.k), ref_(m.k) {
    new_base();
  }

  const Sensors& base() const { return base_; }
  const Reference& base_reference() const { return ref_; }

  /// A fresh plausible state near static equilibrium, and a plausible reference.
  void new_base() {
    const int k = m_.k;
    for (int i = 0; i < k; ++i) base_.q[i] = 0.8 * u(rng_);
    gravity(m_, d_, base_.q);
    base_.theta = base_.q + (d_.g.array() / m_.K_t.array()).matrix();
    for (int i = 0; i < k; ++i) {
      base_.theta[i] += 0.01 * u(rng_);
      base_.dtheta[i] = 0.5 * u(rng_);
      base_.dq[i] = 0.5 * u(rng_);
      ref_.q_d[i] = 1.5 * u(rng_);
      ref_.dq_d[i] = u(rng_);
    }
  }

  /// Advances the plausible state by a small random step (kept inside the joint range).
  void drift() {
    for (int i = 0; i < m_.k; ++i) {
      base_.q[i] = clamp_in_range(i, base_.q[i] + 1e-3 * u(rng_));
      base_.theta[i] = clamp_in_range(i, base_.theta[i] + 1e-3 * u(rng_));
      base_.dtheta[i] = std::clamp(base_.dtheta[i] + 0.05 * u(rng_), -5.0, 5.0);
      base_.dq[i] = std::clamp(base_.dq[i] + 0.05 * u(rng_), -5.0, 5.0);
      ref_.q_d[i] = std::clamp(ref_.q_d[i] + 1e-3 * u(rng_), -2.0, 2.0);
    }
  }

  /// Draws one sample into s, r; returns its class.
  Cls draw(Sensors& s, Reference& r) {
    drift();
    const double x = u01(rng_);
    Cls c = kPlausible;
    if (x < 0.55) c = kPlausible;
    else if (x < 0.62) c = kExtreme;
    else if (x < 0.68) c = kNaN;
    else if (x < 0.74) c = kInf;
    else if (x < 0.84) c = kDenormal;
    else if (x < 0.90) c = kJump;
    else if (x < 0.96) c = kBoundary;
    else c = kBadReference;
    if (c == kJump) jump();
    s = base_;
    r = ref_;
    switch (c) {
      case kPlausible:
      case kJump:
        break;
      case kExtreme:
        mutate(s, r, [this](bool) { return extreme(); }, true);
        break;
      case kNaN:
        mutate(s, r, [this](bool) { return coin() ? Lim::quiet_NaN() : -Lim::quiet_NaN(); }, false);
        break;
      case kInf:
        mutate(s, r, [this](bool) { return coin() ? Lim::infinity() : -Lim::infinity(); }, false);
        break;
      case kDenormal:
        mutate(s, r, [this](bool) { return denormal(); }, true);
        break;
      case kBoundary:
        boundary(s);
        break;
      case kBadReference:
        reference_only(r);
        break;
      default:
        break;
    }
    return c;
  }

 private:
  static double u(std::mt19937_64& g) { return std::uniform_real_distribution<double>(-1.0, 1.0)(g); }
  static double u01(std::mt19937_64& g) { return std::uniform_real_distribution<double>(0.0, 1.0)(g); }
  bool coin() { return (rng_() & 1u) != 0; }
  int index(int n) { return static_cast<int>(rng_() % static_cast<std::uint64_t>(n)); }
  double clamp_in_range(int i, double v) const { return std::clamp(v, m_.q_min[i] + 0.1, m_.q_max[i] - 0.1); }

  // Finite values far from plausible: huge magnitudes, the largest double, mid-size values.
  double extreme() {
    const double sign = coin() ? 1.0 : -1.0;
    switch (index(5)) {
      case 0: return sign * Lim::max();
      case 1: return sign * 1e300;
      case 2: return sign * std::pow(10.0, 308.0 * u01(rng_));  // log-uniform over the whole range
      case 3: return sign * (1.0 + 1e4 * u01(rng_));
      default: return sign * Lim::min();  // smallest normal: finite and in range
    }
  }

  // Subnormal values (finite, in range: they must not fault).
  double denormal() {
    const double sign = coin() ? 1.0 : -1.0;
    switch (index(3)) {
      case 0: return sign * Lim::denorm_min();
      case 1: return sign * Lim::min() * u01(rng_);  // any subnormal (or 0)
      default: return sign * 1e-310;
    }
  }

  // Replaces 1..k components of one or more of the six vectors by values from gen.
  template <class Gen>
  void mutate(Sensors& s, Reference& r, Gen gen, bool several_vectors) {
    Eigen::VectorXd* vs[6] = {&s.theta, &s.dtheta, &s.q, &s.dq, &r.q_d, &r.dq_d};
    const int n_vec = several_vectors ? 1 + index(3) : 1;
    for (int v = 0; v < n_vec; ++v) {
      Eigen::VectorXd& x = *vs[index(6)];
      const int n = 1 + index(m_.k);
      for (int j = 0; j < n; ++j) x[index(m_.k)] = gen(true);
    }
  }

  // A sudden jump of the true state: positions anywhere in the joint range, speeds up to the
  // plausibility bound, the reference anywhere in the range.
  void jump() {
    for (int i = 0; i < m_.k; ++i) {
      const double lo = m_.q_min[i], hi = m_.q_max[i];
      if (coin()) base_.theta[i] = lo + (hi - lo) * u01(rng_);
      if (coin()) base_.q[i] = lo + (hi - lo) * u01(rng_);
      if (coin()) base_.dtheta[i] = p_.max_speed * u(rng_);
      if (coin()) base_.dq[i] = p_.max_speed * u(rng_);
      if (coin()) ref_.q_d[i] = lo + (hi - lo) * u01(rng_);
    }
  }

  // A position exactly on, or one ulp beyond, the plausibility bound; or a speed exactly at,
  // or one ulp above, max_speed.
  void boundary(Sensors& s) {
    const int i = index(m_.k);
    const double lo = m_.q_min[i] - p_.range_margin, hi = m_.q_max[i] + p_.range_margin;
    const bool beyond = coin();
    switch (index(4)) {
      case 0: (coin() ? s.theta : s.q)[i] = beyond ? std::nextafter(hi, Lim::infinity()) : hi; break;
      case 1: (coin() ? s.theta : s.q)[i] = beyond ? std::nextafter(lo, -Lim::infinity()) : lo; break;
      case 2: (coin() ? s.dtheta : s.dq)[i] = beyond ? std::nextafter(p_.max_speed, Lim::infinity()) : p_.max_speed; break;
      default: (coin() ? s.dtheta : s.dq)[i] = beyond ? -std::nextafter(p_.max_speed, Lim::infinity()) : -p_.max_speed; break;
    }
  }

  // Only the reference is bad: non-finite or extreme.
  void reference_only(Reference& r) {
    Eigen::VectorXd& x = coin() ? r.q_d : r.dq_d;
    const int i = index(m_.k);
    switch (index(3)) {
      case 0: x[i] = Lim::quiet_NaN(); break;
      case 1: x[i] = coin() ? Lim::infinity() : -Lim::infinity(); break;
      default: x[i] = extreme(); break;
    }
  }

  const Model& m_;
  const ControllerParams& p_;
  std::mt19937_64 rng_;
  Data d_;
  Sensors base_;
  Reference ref_;
};

/// Input fault bits of one sample, from the documented conditions.
std::uint32_t expected_input_bits(const Model& m, const ControllerParams& p, const Sensors& s, const Reference& r) {
  bool sensor_nonfinite = false, out_of_range = false, ref_nonfinite = false;
  for (int i = 0; i < m.k; ++i) {
    for (double v : {s.theta[i], s.dtheta[i], s.q[i], s.dq[i]})
      if (!std::isfinite(v)) sensor_nonfinite = true;
    for (double v : {r.q_d[i], r.dq_d[i]})
      if (!std::isfinite(v)) ref_nonfinite = true;
    const double lo = m.q_min[i] - p.range_margin, hi = m.q_max[i] + p.range_margin;
    for (double v : {s.theta[i], s.q[i]})
      if (v < lo || v > hi) out_of_range = true;
    for (double v : {s.dtheta[i], s.dq[i]})
      if (std::fabs(v) > p.max_speed) out_of_range = true;
  }
  std::uint32_t f = ref_nonfinite ? kFaultReferenceNonFinite : 0u;
  if (sensor_nonfinite) return f | kFaultSensorNonFinite;
  return f | (out_of_range ? kFaultSensorOutOfRange : 0u);
}

/// True when some reference entry has a magnitude beyond any physical meaning.
bool absurd_reference(const Reference& r) {
  return r.q_d.cwiseAbs().maxCoeff() > 1e100 || r.dq_d.cwiseAbs().maxCoeff() > 1e100;
}

/// Tomei's law recomputed from docs/controllers.md: θ_d = q_d + K_t⁻¹ g(q_d),
/// τ_m = K_P (θ_d − θ) − K_D θ̇ + g(q_d).
Eigen::VectorXd tomei_torque(const Model& m, const ControllerParams& p, Data& d, const Sensors& s, const Reference& r) {
  const Eigen::VectorXd g_d = gravity(m, d, r.q_d);
  Eigen::VectorXd tau(m.k);
  for (int i = 0; i < m.k; ++i) {
    const double theta_d = r.q_d[i] + g_d[i] / m.K_t[i];
    tau[i] = (p.K_P[i] * (theta_d - s.theta[i]) - p.K_D[i] * s.dtheta[i]) + g_d[i];
  }
  return tau;
}

/// Counts and the first violation of a run.
struct Tally {
  long samples = 0;
  long per_class[kClsCount] = {};
  long faulted_samples = 0;
  long bit[5] = {};  // first-sample occurrences of each fault bit
  long resets = 0;
  long recoveries = 0;
  long failures = 0;
  std::string first_failure;

  void fail(const std::string& what, long n) {
    if (failures++ == 0) {
      first_failure = "sample ";
      first_failure.append(std::to_string(n)).append(": ").append(what);
    }
  }
};

class AdversarialController : public ::testing::TestWithParam<Subject> {};

TEST_P(AdversarialController, OutputsFiniteBoundedAndFaultsExactlyAsDocumented) {
  const Subject& su = GetParam();
  const Model& m = robot();
  const int k = m.k;
  ControllerParams p = default_params(m);
  p.kind = su.kind;
  p.form = su.form;
  p.K_I = Eigen::VectorXd::Constant(k, su.K_I);
  auto c = make_controller(m, p);
  const bool cascade = su.kind != Kind::tomei;

  Adversary adv(m, p, 0x5eed0000u + static_cast<std::uint64_t>(su.kind) * 16u + static_cast<std::uint64_t>(su.form) +
                          (su.K_I > 0 ? 8u : 0u));
  std::mt19937_64 rng(42);
  Data d(m);
  Sensors s(k);
  Reference r(k);
  Command out(k);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(continuous_state_size(*c)), dz = z;
  Tally t;
  const auto t0 = std::chrono::steady_clock::now();

  // One sample in the controller's form; the continuous state is integrated by Euler.
  auto run = [&](double time, const Sensors& ss, const Reference& rr) {
    if (continuous_form(*c)) {
      continuous_form(*c)->evaluate(time, ss, rr, z, dz, out);
      if (out.faults == 0) z += p.T * dz;
    } else {
      c->update(time, c->period(), ss, rr, out);
    }
  };
  auto reset = [&](const Sensors& ss) {
    c->reset(ss);
    z.setZero();  // the continuous form starts from zeros
    ++t.resets;
  };

  reset(adv.base());
  std::uint32_t latched = 0;
  bool g_safe_known = false;
  Eigen::VectorXd g_safe = Eigen::VectorXd::Zero(k);
  long since_fault = 0;
  long episode_left = 1 + static_cast<long>(rng() % 400);

  while (t.samples < kSamplesPerController) {
    const long n = t.samples;
    const Cls cls = adv.draw(s, r);
    ++t.per_class[cls];
    ++t.samples;
    run(static_cast<double>(n) * p.T, s, r);

    // 1. every output finite; |τ_c| ≤ Γ for the cascade; the API agrees with the command
    if (!out.tau_m.allFinite()) t.fail(std::string("non-finite tau_m, class ") + kClsName[cls], n);
    if (cascade && (out.tau_c.cwiseAbs().array() > p.Gamma.array()).any())
      t.fail(std::string("|tau_c| > Gamma, class ") + kClsName[cls], n);
    if (c->faults() != out.faults) t.fail("faults() differs from command.faults", n);
    // the continuous form's ż is finite too (frozen at 0 in the safe state)
    if (continuous_form(*c) && !dz.allFinite()) t.fail("non-finite dz", n);

    // 2. the fault bits
    if (latched != 0) {
      if (out.faults != latched) t.fail("latched bits changed before reset", n);
    } else {
      const std::uint32_t expect = expected_input_bits(m, p, s, r);
      if (expect != 0) {
        if (out.faults != expect) {
          std::string msg = "input fault bits ";
          msg.append(std::to_string(out.faults)).append(", expected ").append(std::to_string(expect));
          t.fail(msg.append(", class ").append(kClsName[cls]), n);
        }
      } else if (out.faults != 0) {
        // only the runtime bits may appear without an input fault (oscillation: random inputs
        // can make τ_m alternate at the sample rate, which is what that bit reports)
        if ((out.faults & ~std::uint32_t(kFaultQbarNotConverged | kFaultOutputNonFinite | kFaultOscillation)) != 0)
          t.fail("input bit raised on valid input, class " + std::string(kClsName[cls]), n);
        if (out.faults & kFaultQbarNotConverged) {
          if (!cascade) t.fail("Tomei raised the q-bar bit", n);
          if (out.nr_iterations != p.qbar.r_max && std::isfinite(out.nr_residual))
            t.fail("q-bar bit without r_max iterations or a non-finite residual", n);
        }
        if ((out.faults & kFaultOutputNonFinite) && cascade && !absurd_reference(r))
          t.fail("cascade output non-finite with a physical reference, class " + std::string(kClsName[cls]), n);
      }
      if (!cascade && expect == 0) {
        // Tomei: bit 16 exactly when the documented law overflows; otherwise the law itself
        const Eigen::VectorXd tau = tomei_torque(m, p, d, s, r);
        const bool overflow = !tau.allFinite();
        if (overflow != ((out.faults & kFaultOutputNonFinite) != 0)) t.fail("Tomei bit 16 disagrees with the law", n);
        if (!overflow && out.faults == 0 &&
            (out.tau_m - tau).cwiseAbs().maxCoeff() > psmc::tol::torque_formula_rel * (1.0 + tau.cwiseAbs().maxCoeff()))
          t.fail("Tomei torque differs from the documented law", n);
      }
      latched = out.faults;
      if (latched != 0) {
        ++t.faulted_samples;
        for (int b = 0; b < 5; ++b)
          if (latched & (1u << b)) ++t.bit[b];
      }
    }

    if (out.faults == 0) {
      // a healthy cascade sample: q̄ really solves g(q̄) = K_t(θ − q̄) (checked here), and its
      // gravity compensation becomes the safe state's
      if (cascade) {
        const Eigen::VectorXd& g = gravity(m, d, out.qbar);
        const double res = (g.array() - m.K_t.array() * (s.theta - out.qbar).array()).abs().maxCoeff();
        if (!(res <= psmc::tol::qbar_residual_accepted)) t.fail("accepted q-bar has residual " + std::to_string(res), n);
        g_safe = g;
        g_safe_known = true;
      }
    } else {
      // 3. the safe state: τ_c = 0, τ_m = g(q̄_last) − D θ̇ (θ̇ usable; D = safe_damping(), D_a
      // capped for T) or g(q̄_last)
      if (cascade && !out.tau_c.isZero(0.0)) t.fail("tau_c not zero in the safe state", n);
      if (cascade && g_safe_known) {
        Eigen::VectorXd expect = g_safe;
        if (s.dtheta.allFinite() && s.dtheta.cwiseAbs().maxCoeff() <= p.max_speed)
          expect.array() -= c->safe_damping().array() * s.dtheta.array();
        if ((out.tau_m - expect).cwiseAbs().maxCoeff() > psmc::tol::torque_formula_rel * (1.0 + expect.cwiseAbs().maxCoeff()))
          t.fail("safe torque is not g(qbar_last) - D_a dtheta", n);
      }
      ++since_fault;
    }

    // 4. end of an episode: a few samples after a fault, or at random; then reset and check
    // that a plausible sample is healthy again
    if (--episode_left <= 0 || since_fault > 5) {
      if (rng() % 10 == 0) {
        // reset on a garbage sample must not crash; then a clean reset follows
        reset(s);
        run(static_cast<double>(n) * p.T, s, r);
        if (!out.tau_m.allFinite()) t.fail("non-finite tau_m after a reset on garbage", n);
        ++t.samples;
      }
      if (rng() % 4 == 0) adv.new_base();
      reset(adv.base());
      run(static_cast<double>(n) * p.T, adv.base(), adv.base_reference());
      ++t.samples;
      if (out.faults != 0 || c->faults() != 0 || !out.tau_m.allFinite())
        t.fail("no recovery after reset: faults " + std::to_string(out.faults), n);
      else
        ++t.recoveries;
      latched = 0;
      since_fault = 0;
      g_safe_known = false;
      episode_left = 1 + static_cast<long>(rng() % 400);
    }
  }

  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[adversarial] %s: %ld samples in %.2f s, resets %ld, recoveries %ld, faulted samples %ld\n", su.name,
              t.samples, secs, t.resets, t.recoveries, t.faulted_samples);
  std::printf("[adversarial]   classes:");
  for (int i = 0; i < kClsCount; ++i) std::printf(" %s=%ld", kClsName[i], t.per_class[i]);
  std::printf("\n[adversarial]   first-fault bits: 1=%ld 2=%ld 4=%ld 8=%ld 16=%ld\n",
              t.bit[0], t.bit[1], t.bit[2], t.bit[3], t.bit[4]);
  EXPECT_EQ(t.failures, 0) << t.first_failure;
  EXPECT_GE(t.samples, kSamplesPerController);
  // the mix really reached every class and every input bit
  for (int i = 0; i < kClsCount; ++i) EXPECT_GT(t.per_class[i], 1000) << kClsName[i];
  for (int b = 0; b < 3; ++b) EXPECT_GT(t.bit[b], 100) << "bit " << (1u << b);
  EXPECT_GT(t.recoveries, 1000);
}

INSTANTIATE_TEST_SUITE_P(EveryController, AdversarialController, ::testing::ValuesIn(kSubjects),
                         [](const ::testing::TestParamInfo<Subject>& i) { return std::string(i.param.name); });

// ---- LQ design ------------------------------------------------------------------------

/// Log-uniform in [lo, hi].
double log_uniform(std::mt19937_64& g, double lo, double hi) {
  return lo * std::pow(hi / lo, std::uniform_real_distribution<double>(0.0, 1.0)(g));
}

/// A random valid actuator set for k in [1, 6]: B > 0 in [1e-4, 10] kg m², K_t = B ω_n² > 0 with
/// the transmission's natural frequency ω_n in [1, 5000] rad/s (compact4: 18–32), D_t = 2 ζ B ω_n
/// with damping ratio ζ in [0, 2] (under- to overdamped); default weights when `random_weights`
/// is false.
struct ActuatorSet {
  Eigen::VectorXd K_t, D_t, B;
  LqWeights w;
};

ActuatorSet random_valid(std::mt19937_64& g, bool random_weights = true) {
  const int k = 1 + static_cast<int>(g() % 6);
  ActuatorSet a;
  a.K_t.resize(k);
  a.D_t.resize(k);
  a.B.resize(k);
  for (int i = 0; i < k; ++i) {
    a.B[i] = log_uniform(g, 1e-4, 10.0);
    const double omega = log_uniform(g, 1.0, 5000.0);
    a.K_t[i] = a.B[i] * omega * omega;
    a.D_t[i] = (g() % 5 == 0) ? 0.0 : 2.0 * log_uniform(g, 1e-3, 2.0) * a.B[i] * omega;
  }
  a.w.mu = (g() % 5 == 0) ? 0.0 : log_uniform(g, 1e-2, 5.0);
  if (!random_weights) return a;
  a.w.q_phi = log_uniform(g, 1e-1, 1e4);
  a.w.q_dphi = log_uniform(g, 1e-1, 1e3);
  a.w.q_tauI = log_uniform(g, 1e-1, 1e3);
  a.w.r = log_uniform(g, 1e-2, 1e2);
  return a;
}

/// Independent check of a design: the scaled residual of eq. (30), recomputed here from Ā, F̄,
/// P and the weights, ‖Res‖_F / (‖Q‖_F + 2‖(Ā+μI)ᵀP‖_F + ‖P F̄ R⁻¹ F̄ᵀ P‖_F), and the same
/// residual relative to ‖Q‖_F.
void lq_residuals(const ActuatorSet& a, const LqDesign& d, double& scaled, double& rel_q) {
  const int k = static_cast<int>(a.K_t.size());
  Eigen::VectorXd qd(3 * k);
  qd << Eigen::VectorXd::Constant(k, a.w.q_phi), Eigen::VectorXd::Constant(k, a.w.q_dphi),
      Eigen::VectorXd::Constant(k, a.w.q_tauI);
  const Eigen::MatrixXd Q = qd.asDiagonal();
  const Eigen::MatrixXd As = d.A_bar + a.w.mu * Eigen::MatrixXd::Identity(3 * k, 3 * k);
  const Eigen::MatrixXd AtP = As.transpose() * d.P;
  const Eigen::MatrixXd quad = d.P * d.F_bar * d.F_bar.transpose() * d.P / a.w.r;
  const Eigen::MatrixXd res = AtP + AtP.transpose() + Q - quad;
  scaled = res.norm() / (Q.norm() + 2.0 * AtP.norm() + quad.norm());
  rel_q = res.norm() / std::max(1.0, Q.norm());
}

TEST(AdversarialLq, RandomValidActuatorSetsAlwaysDesign) {
  std::mt19937_64 g(2024);
  int designed = 0, refined = 0;
  double worst_scaled = 0, worst_rel_q[2] = {0, 0}, worst_margin = Lim::infinity();
  for (int n = 0; n < 600; ++n) {
    // even sets: the default weights; odd sets: random weights
    const bool random_weights = n % 2 == 1;
    const ActuatorSet a = random_valid(g, random_weights);
    const int k = static_cast<int>(a.K_t.size());
    LqDesign d;
    try {
      d = design_lq(a.K_t, a.D_t, a.B, a.w);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "set " << n << " (k = " << k << ") threw: " << e.what();
      continue;
    }
    ++designed;
    refined += d.newton_steps > 0;
    // closed-loop spectrum recomputed here from Ā, F̄ and K
    const Eigen::MatrixXd Acl = d.A_bar - d.F_bar * d.K;
    const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(Acl).eigenvalues();
    const double max_re = ev.real().maxCoeff();
    EXPECT_LT(max_re, -a.w.mu) << "set " << n;
    worst_margin = std::min(worst_margin, -a.w.mu - max_re);
    EXPECT_TRUE(d.K.allFinite() && d.P.allFinite()) << "set " << n;
    // Riccati residual recomputed here: the documented acceptance tolerance holds
    double scaled = 0, rel_q = 0;
    lq_residuals(a, d, scaled, rel_q);
    EXPECT_LE(scaled, tol::riccati_scaled) << "set " << n << " (k = " << k << ")";
    worst_scaled = std::max(worst_scaled, scaled);
    worst_rel_q[random_weights] = std::max(worst_rel_q[random_weights], rel_q);
  }
  std::printf("[adversarial] LQ valid: %d/600 designed (%d refined by Newton), worst scaled Riccati residual %.3g, "
              "worst residual relative to ||Q|| %.3g (default weights), %.3g (random weights), worst margin beyond "
              "-mu %.3g\n",
              designed, refined, worst_scaled, worst_rel_q[0], worst_rel_q[1], worst_margin);
  EXPECT_EQ(designed, 600);
}

TEST(AdversarialLq, RandomInvalidActuatorSetsAlwaysThrowDesignError) {
  std::mt19937_64 g(4048);
  const char* const kind_name[] = {"K_t = 0", "K_t < 0", "NaN", "+-Inf", "B = 0", "B < 0", "mu < 0", "size"};
  int per_kind[8] = {};
  for (int n = 0; n < 1600; ++n) {
    ActuatorSet a = random_valid(g);
    const int k = static_cast<int>(a.K_t.size());
    const int i = static_cast<int>(g() % static_cast<std::uint64_t>(k));
    const int kind = n % 8;
    Eigen::VectorXd* vecs[3] = {&a.K_t, &a.D_t, &a.B};
    switch (kind) {
      case 0: a.K_t[i] = (g() % 2) ? 0.0 : -0.0; break;                   // unstabilisable
      case 1: a.K_t[i] = -log_uniform(g, 1e-6, 1e4); break;                 // negative stiffness
      case 2: (*vecs[g() % 3])[i] = Lim::quiet_NaN(); break;
      case 3: (*vecs[g() % 3])[i] = (g() % 2) ? Lim::infinity() : -Lim::infinity(); break;
      case 4: a.B[i] = 0.0; break;
      case 5: a.B[i] = -log_uniform(g, 1e-6, 10.0); break;
      case 6: a.w.mu = -log_uniform(g, 1e-9, 10.0); break;
      default: a.D_t.conservativeResize(k + 1); a.D_t[k] = 1.0; break;  // size mismatch
    }
    ++per_kind[kind];
    try {
      design_lq(a.K_t, a.D_t, a.B, a.w);
      ADD_FAILURE() << "set " << n << " (" << kind_name[kind] << ") was designed silently";
    } catch (const DesignError& e) {
      EXPECT_GT(std::string(e.what()).size(), 10u) << "set " << n;  // a message that says something
    } catch (const std::exception& e) {
      ADD_FAILURE() << "set " << n << " (" << kind_name[kind] << ") threw a non-DesignError: " << e.what();
    }
  }
  std::printf("[adversarial] LQ invalid: 1600 sets (200 per kind) all rejected with DesignError\n");
}

// ---- Findings, fixed: their reproducers stay as regression tests -------------------------

// Finding (fixed): design_lq reported "not stabilisable" for valid stiff, light actuators
// (ω_n = √(K_t/B) above about 400 rad/s), e.g. K_t = 1000 N m/rad, B = 0.005 kg m². Every joint
// with K_t > 0 and B > 0 is controllable; the old PBH test compared σ_min with 1e-8 × ‖[Ā F̄]‖_F,
// a threshold that grows with K_t/B while σ_min at the integrator mode (≈ B) does not. The
// check is now the controllability staircase of the balanced pair (lq_design.cpp). Each set
// must design, with the residual and the degree of stability recomputed here.
TEST(AdversarialFindings, StiffLightActuatorIsStabilisable) {
  for (double omega : {400.0, 600.0, 1000.0, 2000.0, 5000.0})
    for (double B : {1e-4, 0.005, 10.0}) {
      ActuatorSet a;
      a.B = Eigen::VectorXd::Constant(1, B);
      a.K_t = Eigen::VectorXd::Constant(1, B * omega * omega);
      a.D_t = Eigen::VectorXd::Constant(1, 0.5);
      for (double mu : {0.0, 0.1, 1.0})
        for (double q_tauI : {0.1, 10.0, 1000.0}) {
          a.w = LqWeights{};
          a.w.mu = mu;
          a.w.q_tauI = q_tauI;
          LqDesign d;
          try {
            d = design_lq(a.K_t, a.D_t, a.B, a.w);
          } catch (const DesignError& e) {
            ADD_FAILURE() << "omega_n " << omega << " B " << B << " mu " << mu << " q_tauI " << q_tauI << ": " << e.what();
            continue;
          }
          double scaled = 0, rel_q = 0;
          lq_residuals(a, d, scaled, rel_q);
          EXPECT_LE(scaled, tol::riccati_scaled) << "omega_n " << omega << " B " << B;
          const double max_re = Eigen::EigenSolver<Eigen::MatrixXd>(d.A_bar - d.F_bar * d.K).eigenvalues().real().maxCoeff();
          EXPECT_LT(max_re, -mu) << "omega_n " << omega << " B " << B << " mu " << mu;
        }
    }
}

// Finding (fixed): design_lq returned silently with a Riccati residual of 0.13 relative to ‖Q‖
// for soft, heavily damped joints (Ď = D_t/B ≈ 640 and 1090 1/s; the slow pole nearly cancels the
// zero of τ_t, so ‖P‖ ≈ 7e9), with the default weights. The problem is well posed (stabilisable,
// detectable), so the design must now succeed accurately: SB02OD on balanced data, then Newton
// refinement, and the result is only accepted with a scaled residual ≤ 1e-9 (otherwise
// design_lq throws; see SolveCare.NearlyUncontrollablePairIsAccurateOrThrows).
TEST(AdversarialFindings, DesignIsAccurateOrThrows) {
  ActuatorSet a;
  a.K_t.resize(3);
  a.D_t.resize(3);
  a.B.resize(3);
  a.K_t << 2.5770986291297699, 0.91502436900222028, 71.617851212082613;
  a.D_t << 6.9631117181155879, 19.756649815759797, 0.0;
  a.B << 0.010890372124596093, 0.0180595034355308, 0.41159104152079534;
  a.w.mu = 1.2008326194723207;
  LqDesign d;
  ASSERT_NO_THROW(d = design_lq(a.K_t, a.D_t, a.B, a.w));
  double scaled = 0, rel_q = 0;
  lq_residuals(a, d, scaled, rel_q);
  EXPECT_LE(scaled, tol::riccati_scaled);
  EXPECT_LT(rel_q, psmc::tol::riccati_rel_ill_conditioned);
  EXPECT_LT(d.residual, psmc::tol::riccati_rel_ill_conditioned);
  const double max_re = Eigen::EigenSolver<Eigen::MatrixXd>(d.A_bar - d.F_bar * d.K).eigenvalues().real().maxCoeff();
  EXPECT_LT(max_re, -a.w.mu);
  std::printf("[adversarial] soft damped set: residual relative to ||Q|| %.3g, scaled %.3g, %d Newton steps, "
              "max Re lambda %.6g (-mu = %.6g)\n",
              rel_q, scaled, d.newton_steps, max_re, -a.w.mu);
}

// Finding: on the sample whose τ_m is not finite (bit 16, e.g. a PD with q_d = +max, q̇_d = −max,
// where K_P e + K_D ė = ∞ − ∞ and saturate(NaN) passes NaN through), evaluate_continuous returns
// with the non-finite ż it computed before the check (src/control/controller.cpp,
// CascadeController::evaluate_continuous → end_sample → safe_state leaves dz as is), so the
// simulator integrates NaN into z.
TEST(AdversarialFindings, ContinuousFormLeavesFiniteStateDerivativeOnOutputFault) {
  const Model& m = robot();
  ControllerParams p = default_params(m);
  p.kind = Kind::pd;
  p.form = Form::continuous;
  auto c = make_controller(m, p);
  Adversary adv(m, p, 1);
  c->reset(adv.base());
  Reference r(m.k);
  r.q_d.setConstant(Lim::max());
  r.dq_d.setConstant(-Lim::max());
  Eigen::VectorXd z = Eigen::VectorXd::Zero(continuous_state_size(*c)), dz = z;
  Command out(m.k);
  continuous_form(*c)->evaluate(0.0, adv.base(), r, z, dz, out);
  EXPECT_EQ(out.faults, kFaultOutputNonFinite);
  EXPECT_TRUE(dz.allFinite()) << dz.transpose();
}

}  // namespace
