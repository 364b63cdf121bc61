// The real-time controllers: the cascade of docs/method.md §3–5 (q̄ → PSMC or saturated PD → τ_r →
// feedback-linearising LQ torque loop, eq. 31) and Tomei's motor PD (docs/method.md §4).
// configure = constructor (validates, designs, allocates); reset; update (noexcept, no allocation).
// Gains staged by set_gains() are swapped in at a sample boundary through a one-slot handoff.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"

namespace psmc {

std::vector<std::string> fault_names(std::uint32_t faults) {
  static const char* names[] = {"sensor_non_finite", "sensor_out_of_range", "reference_non_finite",
                                "qbar_not_converged", "output_non_finite", "oscillation", "size_mismatch"};
  constexpr std::uint32_t n_names = sizeof(names) / sizeof(names[0]);
  std::vector<std::string> out;
  for (std::uint32_t b = 0; b < 32; ++b)
    if (faults & (1u << b)) out.push_back(b < n_names ? names[b] : "unknown_bit_" + std::to_string(b));
  return out;
}

Command::Command(int k)
    : tau_m(Eigen::VectorXd::Zero(k)),
      qbar(Eigen::VectorXd::Zero(k)),
      dqbar(Eigen::VectorXd::Zero(k)),
      p(Eigen::VectorXd::Zero(k)),
      tau_r(Eigen::VectorXd::Zero(k)),
      tau_c(Eigen::VectorXd::Zero(k)),
      tau_t(Eigen::VectorXd::Zero(k)),
      tau_I(Eigen::VectorXd::Zero(k)) {}

ControllerParams paper_params(const Model& model) {
  const int k = model.k;
  if (k != 4)
    throw InputError("", "K_P", "the paper's gains are for its 4-joint arm, this robot has " + std::to_string(k) +
                                    " joints: design them (psmc tune, docs/gain_design.md)");
  ControllerParams p;
  p.K_P.resize(k);
  p.K_D.resize(k);
  p.D_a.resize(k);
  // the paper's values (§4.2): first two joints / elbow joints
  p.K_P << 200, 200, 100, 100;
  p.K_D << 50, 50, 20, 20;
  p.D_a << 20, 20, 10, 10;
  p.K_I = Eigen::VectorXd::Zero(k);
  p.Gamma = model.Gamma;
  p.lambda = Eigen::VectorXd::Constant(k, 0.1);
  return p;
}

namespace {

void require_size(const Eigen::VectorXd& v, int k, const char* key) {
  if (v.size() != k)
    throw InputError("", key, "expected " + std::to_string(k) + " values (one per joint), got " + std::to_string(v.size()));
}

void require_finite_nonneg(const Eigen::VectorXd& v, const char* key) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]) || v[i] < 0.0)
      throw InputError("", key, "joint " + std::to_string(i + 1) + ": expected a finite value >= 0, got " + std::to_string(v[i]));
}

PsmcGains law_gains(const ControllerParams& p) { return {p.K_P, p.K_I, p.K_D, p.Gamma, p.lambda}; }

}  // namespace

ControllerGains gains_of(const ControllerParams& p) { return {law_gains(p), p.D_a}; }

void validate_params(const Model& model, const ControllerParams& p) {
  const int k = model.k;
  for (auto [v, key] : {std::pair{&p.K_P, "K_P"}, {&p.K_I, "K_I"}, {&p.K_D, "K_D"}, {&p.Gamma, "Gamma"},
                        {&p.lambda, "lambda"}, {&p.D_a, "D_a"}})
    require_size(*v, k, key);
  require_finite_nonneg(p.D_a, "D_a");
  if (p.K_T.size() != 0) {
    require_size(p.K_T, k, "K_T");
    require_finite_nonneg(p.K_T, "K_T");
  }
  validate_sample_period(p.T);
  validate_qbar_options(p.qbar);
  if (!(p.max_speed > 0.0)) throw InputError("", "max_speed", "must be > 0");
  if (!(p.range_margin >= 0.0)) throw InputError("", "range_margin", "must be >= 0");
  if (!(p.period_tolerance > 0.0 && p.period_tolerance < 1.0))
    throw InputError("", "period_tolerance", "must be in (0, 1), got " + std::to_string(p.period_tolerance));
  validate_oscillation(p.oscillation);
  const bool continuous = p.form == ControllerParams::Form::continuous;
  switch (p.kind) {
    case ControllerParams::Kind::psmc:
      validate_gains(law_gains(p), continuous ? PsmcLaw::continuous : PsmcLaw::discrete, p.T);
      break;
    case ControllerParams::Kind::pd:
      validate_gains(law_gains(p), continuous ? PsmcLaw::saturated_pid_continuous : PsmcLaw::saturated_pid, p.T);
      break;
    case ControllerParams::Kind::tomei:
      require_finite_nonneg(p.K_D, "K_D");
      for (int i = 0; i < k; ++i)
        if (!std::isfinite(p.K_P[i]) || p.K_P[i] <= 0.0)
          throw InputError("", "K_P", "joint " + std::to_string(i + 1) + ": Tomei's motor PD needs K_P > 0");
      break;
  }
  // Q, R, μ of the torque loop's design (eq. 29–30)
  validate_lq_weights(p.lq);
}

void validate_sample_period(double T) {
  if (!std::isfinite(T) || T <= 0.0) throw InputError("", "T", "sample period must be > 0 and finite");
}

Eigen::VectorXd passive_torque_gain(const Model& model, double T, const Eigen::VectorXd& D_a) {
  Eigen::VectorXd K_T = Eigen::VectorXd::Zero(model.k);
  for (int i = 0; i < model.k; ++i) {
    const double B = model.B[i], Da = D_a.size() > i ? D_a[i] : 0.0;
    // velocity gain of the shaped motor loop: (D_a (1 + K) + K D_t + D_m) T / B ≤ 0.5
    const double kv = (0.5 * B / T - Da - model.D_m[i]) / (Da + model.D_t[i]);
    // its stiffness mode: K_t (1 + K) T² / B ≤ 0.25
    const double kw = 0.25 * B / (model.K_t[i] * T * T) - 1.0;
    K_T[i] = std::clamp(std::min(Da + model.D_t[i] > 0.0 ? kv : kPassiveTorqueGainMax, kw), 0.0, kPassiveTorqueGainMax);
  }
  return K_T;
}

bool integral_pushes_beyond_limit(const Model& model, int i, double dtheta, double tau_m, double push) noexcept {
  const MotorTorqueRange r = motor_torque_range(model, i, dtheta);
  return (tau_m > r.hi && push > 0.0) || (tau_m < r.lo && push < 0.0);
}

namespace {

// The gains in use and what is derived from them outside the loop.
struct ActiveGains {
  ControllerGains gains;          // as given; the laws take them as PsmcGains
  Eigen::VectorXd safe_damping;   // [k] min(D_a, the bound at T) (safe_state_damping)
  Eigen::VectorXd oscillation_A;  // [k] chatter thresholds A_i = amplitude · Γ_i [N m]
};

// Everything derived from validated params (allocates; outside the loop).
ActiveGains derive_gains(const Model& model, const ControllerParams& p) {
  ActiveGains a{gains_of(p), safe_state_damping(model, p.D_a, p.T), Eigen::VectorXd(model.k)};
  // A_i = amplitude · Γ_i (the model's torque limit where Γ_i is infinite)
  for (int i = 0; i < model.k; ++i)
    a.oscillation_A[i] = p.oscillation.amplitude * (std::isfinite(p.Gamma[i]) ? p.Gamma[i] : model.Gamma[i]);
  return a;
}

// The vectors of an ActiveGains, in one order, for copying and swapping them one by one.
std::array<Eigen::VectorXd*, 8> vectors(ActiveGains& a) {
  ControllerGains& g = a.gains;
  return {&g.K_P, &g.K_I, &g.K_D, &g.Gamma, &g.lambda, &g.D_a, &a.safe_damping, &a.oscillation_A};
}

// dst = src vector by vector: equal sizes, so no allocation in dst (the staged buffer).
void assign(ActiveGains& dst, ActiveGains& src) {
  const auto d = vectors(dst), v = vectors(src);
  for (std::size_t i = 0; i < d.size(); ++i) *d[i] = *v[i];
}

// Swaps the buffers of a and b (pointers only: no allocation, no free).
void swap(ActiveGains& a, ActiveGains& b) noexcept {
  const auto va = vectors(a), vb = vectors(b);
  for (std::size_t i = 0; i < va.size(); ++i) va[i]->swap(*vb[i]);
}

// Shared by every controller: the model, the q̄ solver, size, period and sensor checks, the
// gain handoff and the safe state.
class ControllerBase : public Controller {
 public:
  ControllerBase(const Model& model, const ControllerParams& params)
      : model_(model), params_(params), active_(derive_gains(model, params)), staged_(active_), qd_(model),
        g_safe_(Eigen::VectorXd::Zero(model.k)), zero_(Eigen::VectorXd::Zero(model.k)),
        tmp_(Eigen::VectorXd::Zero(model.k)), phi_(Eigen::VectorXd::Zero(model.k)),
        dphi_(Eigen::VectorXd::Zero(model.k)), oscillation_(active_.oscillation_A, params.oscillation.samples) {
    // plausibility bounds on positions (documented in docs/controllers.md)
    lo_ = model.q_min.array() - params.range_margin;
    hi_ = model.q_max.array() + params.range_margin;
  }
  int k() const noexcept override { return model_.k; }
  double period() const noexcept override { return params_.T; }
  long period_mismatches() const noexcept override { return period_mismatches_; }
  std::uint32_t faults() const noexcept override { return faults_; }
  const Eigen::VectorXd& safe_damping() const noexcept override { return active_.safe_damping; }
  const ControllerGains& gains() const noexcept override { return active_.gains; }

  bool set_gains(const ControllerGains& g) override {
    // validated as a whole parameter set, so the messages are make_controller's
    ControllerParams p = params_;
    p.K_P = g.K_P, p.K_I = g.K_I, p.K_D = g.K_D, p.Gamma = g.Gamma, p.lambda = g.lambda, p.D_a = g.D_a;
    validate_params(model_, p);
    ActiveGains next = derive_gains(model_, p);
    int expected = 0;
    if (!staged_state_.compare_exchange_strong(expected, 1, std::memory_order_acquire)) return false;
    assign(staged_, next);
    staged_state_.store(2, std::memory_order_release);
    return true;
  }

  void reset(const Sensors& s) noexcept override {
    take_staged_gains();
    faults_ = kFaultNone;
    period_mismatches_ = 0;
    oscillation_.reset();
    g_safe_.setZero();
    reset_state();
    if (!sensors_sized(s)) {
      faults_ = kFaultSizeMismatch;
      reset_qbar(qd_, zero_);
      return;
    }
    reset_qbar(qd_, s.theta);
    // the gravity compensation of the safe state starts from the initial q̄ when it is valid
    if (s.theta.allFinite() && s.dtheta.allFinite() && solve_qbar(model_, qd_, s.theta, s.dtheta, params_.qbar))
      g_safe_ = qd_.g;
    else if (s.theta.allFinite())
      reset_qbar(qd_, s.theta);
    else
      reset_qbar(qd_, zero_);
    if (s.q.allFinite() && s.theta.allFinite() && s.dq.allFinite() && s.dtheta.allFinite()) start_state(s);
  }

 protected:
  virtual void reset_state() noexcept = 0;
  // The law's states at the first sample from finite, sized sensors (after reset_state).
  virtual void start_state(const Sensors&) noexcept {}

  bool sensors_sized(const Sensors& s) const noexcept {
    const Eigen::Index k = model_.k;
    return s.theta.size() == k && s.dtheta.size() == k && s.q.size() == k && s.dq.size() == k;
  }
  bool command_sized(const Command& c) const noexcept {
    const Eigen::Index k = model_.k;
    return c.tau_m.size() == k && c.qbar.size() == k && c.dqbar.size() == k && c.p.size() == k &&
           c.tau_r.size() == k && c.tau_c.size() == k && c.tau_t.size() == k && c.tau_I.size() == k;
  }

  // Sizes of every input and output; on a mismatch the fault latches and, where the command
  // can hold it, τ_m is the last valid gravity compensation. False: nothing more to do.
  bool check_sizes(const Sensors& s, const Reference& r, Command& out) noexcept {
    if (sensors_sized(s) && r.q_d.size() == model_.k && r.dq_d.size() == model_.k && command_sized(out)) return true;
    faults_ |= kFaultSizeMismatch;
    out.faults = faults_;
    if (command_sized(out)) {
      out.tau_m = g_safe_;
      out.tau_c.setZero();
      out.tau_r = g_safe_;
    }
    return false;
  }

  // The start of update(): sizes, the staged gains, the period. False: the sample is done.
  bool begin_update(double period, const Sensors& s, const Reference& r, Command& out) noexcept {
    if (!check_sizes(s, r, out)) return false;
    take_staged_gains();
    // the laws use T; a period outside T (1 ± tolerance) is reported and counted
    out.period_mismatch = !(std::abs(period - params_.T) <= params_.period_tolerance * params_.T);
    if (out.period_mismatch) ++period_mismatches_;
    return true;
  }

  // A staged gain set, if any, becomes the active one (pointer swap).
  void take_staged_gains() noexcept {
    if (staged_state_.load(std::memory_order_acquire) != 2) return;
    swap(active_, staged_);
    oscillation_.set_amplitude(active_.oscillation_A);
    staged_state_.store(0, std::memory_order_release);
  }

  // Checks the inputs of one sample; returns the fault bits found (0 = all good).
  std::uint32_t check_inputs(const Sensors& s, const Reference& r) const noexcept {
    // one pass over the joints (at k ≈ 4 Eigen's ten reductions cost more than the comparisons)
    bool sensors_finite = true, reference_finite = true, out_of_range = false;
    for (Eigen::Index i = 0; i < lo_.size(); ++i) {
      sensors_finite = sensors_finite && std::isfinite(s.theta[i]) && std::isfinite(s.dtheta[i]) &&
                       std::isfinite(s.q[i]) && std::isfinite(s.dq[i]);
      reference_finite = reference_finite && std::isfinite(r.q_d[i]) && std::isfinite(r.dq_d[i]);
      out_of_range = out_of_range || s.theta[i] < lo_[i] || s.theta[i] > hi_[i] || s.q[i] < lo_[i] ||
                     s.q[i] > hi_[i] || std::abs(s.dtheta[i]) > params_.max_speed ||
                     std::abs(s.dq[i]) > params_.max_speed;
    }
    const std::uint32_t reference = reference_finite ? kFaultNone : kFaultReferenceNonFinite;
    if (!sensors_finite) return kFaultSensorNonFinite | reference;
    return (out_of_range ? kFaultSensorOutOfRange : kFaultNone) | reference;
  }

  // q̄ and q̄̇ (eq. 7–9) into out; false when Newton–Raphson did not converge.
  bool equivalent_position(const Sensors& s, Command& out) noexcept {
    const bool ok = solve_qbar(model_, qd_, s.theta, s.dtheta, params_.qbar);
    out.qbar = qd_.qbar;
    out.dqbar = qd_.dqbar;
    out.nr_iterations = qd_.iterations;
    out.nr_residual = qd_.residual_norm;
    return ok;
  }

  // Safe state (latched until reset): τ_m = g(q̄_last valid) − D θ̇ — the last valid gravity
  // compensation plus motor damping D = min(D_a, bound at T) (safe_state_damping); without a
  // usable θ̇, the gravity compensation alone.
  void safe_state(const Sensors& s, Command& out) noexcept {
    out.faults = faults_;
    out.tau_m = g_safe_;
    if (s.dtheta.allFinite() && s.dtheta.lpNorm<Eigen::Infinity>() <= params_.max_speed)
      out.tau_m.array() -= active_.safe_damping.array() * s.dtheta.array();
    out.tau_c.setZero();
    out.tau_r = g_safe_;
  }

  // Latches new faults; returns true if the controller is (now) faulted.
  bool latch(std::uint32_t f) noexcept {
    faults_ |= f;
    return faults_ != kFaultNone;
  }

  // Discrete form: feeds the sample's τ_m to the oscillation detector; when it fires, the
  // fault latches and this sample already outputs the safe state.
  void check_oscillation(const Sensors& s, Command& out) noexcept {
    if (!faults_ && oscillation_.update(out.tau_m) && latch(kFaultOscillation)) safe_state(s, out);
  }

  Model model_;
  ControllerParams params_;  // as configured; the gains in use are active_'s
  ActiveGains active_, staged_;
  std::atomic<int> staged_state_{0};  // the staged_ slot: 0 free, 1 being written, 2 ready
  long period_mismatches_ = 0;
  std::uint32_t faults_ = kFaultNone;
  QbarData qd_;            // q̄ solver (its g holds g(q̄) after a solve)
  Eigen::VectorXd g_safe_; // [k] last valid g(q̄)
  Eigen::VectorXd zero_;   // [k] zeros (cold start without a usable θ)
  Eigen::VectorXd tmp_, phi_, dphi_;  // [k] scratch
  Eigen::ArrayXd lo_, hi_; // [k] position plausibility bounds
  OscillationDetector oscillation_;  // chatter of τ_m (discrete form)
};

// q̄ → position law (PSMC or saturated PD) → τ_r → torque loop of eq. (31).
class CascadeController : public ControllerBase, public DiscreteState {
 public:
  CascadeController(const Model& model, const ControllerParams& params)
      : ControllerBase(model, params),
        lq_(design_lq(model.K_t, model.D_t, model.B, params.lq)),
        sigma_(Eigen::VectorXd::Zero(model.k)),
        e_(Eigen::VectorXd::Zero(model.k)),
        de_(Eigen::VectorXd::Zero(model.k)),
        tau_I_(Eigen::VectorXd::Zero(model.k)),
        dtau_I_(Eigen::VectorXd::Zero(model.k)),
        K_T_(params.K_T.size() ? params.K_T : passive_torque_gain(model, params.T, params.D_a)),
        passive_(params.torque_loop == ControllerParams::TorqueLoop::passive),
        limited_(has_motor_limits(model)) {
    psmc_state_.reset(model.k);
    psmc_out_.resize(model.k);
    pd_state_.reset(model.k);
  }

  std::string name() const override {
    const std::string law = params_.kind == ControllerParams::Kind::psmc ? "psmc" : "pd";
    return law + (params_.form == ControllerParams::Form::continuous ? "(continuous" : "(discrete") +
           (passive_ ? ", passive)" : ")");
  }

  // discrete state [a_{n−1}; ȧ_{n−1}; τ̃_I; ∫e] (4k)
  int discrete_state_size() const noexcept override { return 4 * model_.k; }
  void get_discrete_state(VecMut st) const noexcept override {
    const int k = model_.k;
    if (st.size() != 4 * k) return;
    st.segment(0, k) = psmc_state_.a1;
    st.segment(k, k) = psmc_state_.da1;
    st.segment(2 * k, k) = tau_I_;
    st.segment(3 * k, k) = pd_state_.integral;
  }
  void set_discrete_state(const VecRef& st) noexcept override {
    const int k = model_.k;
    if (st.size() != 4 * k) return;
    psmc_state_.a1 = st.segment(0, k);
    psmc_state_.da1 = st.segment(k, k);
    tau_I_ = st.segment(2 * k, k);
    pd_state_.integral = st.segment(3 * k, k);
  }

  void update(double, double period, const Sensors& s, const Reference& r, Command& out) noexcept override {
    if (!begin_update(period, s, r, out) || !begin_sample(s, r, out)) return;
    const PsmcGains& g = active_.gains;
    bool sized = true;
    if (params_.kind == ControllerParams::Kind::psmc) {
      // one backward-Euler PSMC sample (docs/method.md §3)
      sized = discrete_psmc_step(g, params_.T, sliding_error(r), qd_.qbar, psmc_state_, psmc_out_);
      out.tau_c = psmc_out_.tau_c;
      out.p = psmc_out_.p;
    } else {
      // τ_c = Γ sat(Γ⁻¹(K_P e + K_D ė + K_I ∫e))   (docs/method.md §4)
      tracking_error(r);
      sized = saturated_pid_step(g, params_.T, e_, de_, pd_state_, out.tau_c);
      out.p = r.q_d;
    }
    if (!sized && latch(kFaultSizeMismatch)) return safe_state(s, out);
    reference_torque(s, out);
    // τ̃_I(n) = τ̃_I(n−1) + T (τ_r(n) − τ_t(n))   (eq. 26, backward Euler, docs/method.md §6);
    // the passive torque loop has no integral
    if (!passive_) dtau_I_ = params_.T * (out.tau_r - out.tau_t);
    tau_I_ += dtau_I_;
    out.tau_I = tau_I_;
    end_sample(s, out);
    // anti-wind-up: the increment is undone where it drives a limited τ_m further out
    if (!faults_ && limited_ && !passive_) hold_integral_at_limit(s, out, dtau_I_, true);
    check_oscillation(s, out);
  }

 protected:
  // The continuous form (ContinuousForm through WithContinuousForm): z = [a; ȧ; τ̃_I; ∫e] (4k).
  int continuous_state_size() const noexcept { return 4 * model_.k; }
  // z at reset: zeros but τ̃_I, which starts where reset put it (start_state)
  void continuous_initial_state(VecMut z) const noexcept {
    z.setZero();
    if (z.size() == 4 * model_.k) z.segment(2 * model_.k, model_.k) = tau_I_;
  }
  void evaluate_continuous(const Sensors& s, const Reference& r, const VecRef& z,
                           VecMut dz, Command& out) noexcept {
    const int k = model_.k;
    if (!check_sizes(s, r, out)) return;
    if (z.size() != 4 * k || dz.size() != 4 * k) {
      latch(kFaultSizeMismatch);
      return safe_state(s, out);
    }
    dz.setZero();
    if (!begin_sample(s, r, out)) return;
    const PsmcGains& g = active_.gains;
    if (params_.kind == ControllerParams::Kind::psmc) {
      // eq. (18)–(19): τ_c and ä from σ, a, ȧ
      continuous_psmc(g, sliding_error(r), z.segment(0, k), z.segment(k, k), out.tau_c, dz.segment(k, k));
      dz.segment(0, k) = z.segment(k, k);
      out.p = qd_.qbar + z.segment(k, k);
    } else {
      // continuous saturated PID with ∫e as a state
      tracking_error(r);
      for (int i = 0; i < k; ++i)
        out.tau_c[i] = saturate(g.K_P[i] * e_[i] + g.K_D[i] * de_[i] + g.K_I[i] * z[3 * k + i], g.Gamma[i]);
      dz.segment(3 * k, k) = e_;
      out.p = r.q_d;
    }
    reference_torque(s, out);
    // d τ̃_I / dt = τ_r − τ_t   (eq. 26); 0 for the passive torque loop
    if (!passive_) dz.segment(2 * k, k) = out.tau_r - out.tau_t;
    out.tau_I = z.segment(2 * k, k);
    end_sample(s, out);
    // anti-wind-up: no integration where it drives a limited τ_m further out
    if (!faults_ && limited_ && !passive_) hold_integral_at_limit(s, out, dz.segment(2 * k, k), false);
    // a fault raised by the output check freezes the controller state too
    if (faults_) dz.setZero();
  }

 private:
  void reset_state() noexcept override {
    psmc_state_.a1.setZero();
    psmc_state_.da1.setZero();
    pd_state_.integral.setZero();
    tau_I_.setZero();
  }

  // Bumpless start (docs/controllers.md, "Start"): τ̃_I balances the deflection feedback of
  // eq. (31), K_τI τ̃_I = −(K_φ φ + K_φ̇ φ̇), so that at a static equilibrium the first τ_m is
  // the holding torque τ_t; the passive loop has no integral.
  void start_state(const Sensors& s) noexcept override {
    if (passive_) return;
    for (int i = 0; i < model_.k; ++i)
      if (lq_.K_tauI[i] != 0.0)
        tau_I_[i] = -(lq_.K_phi[i] * (s.theta[i] - s.q[i]) + lq_.K_dphi[i] * (s.dtheta[i] - s.dq[i])) / lq_.K_tauI[i];
  }

  // Input checks and q̄; false when the controller is (now) in its safe state (out filled).
  bool begin_sample(const Sensors& s, const Reference& r, Command& out) noexcept {
    if (faults_ || latch(check_inputs(s, r)) || (!equivalent_position(s, out) && latch(kFaultQbarNotConverged))) {
      safe_state(s, out);
      return false;
    }
    return true;
  }

  // σ = (q_d − q̄) + Λ(q̇_d − q̄̇)   (eq. 14)
  const Eigen::VectorXd& sliding_error(const Reference& r) noexcept {
    sigma_.array() = (r.q_d - qd_.qbar).array() + active_.gains.lambda.array() * (r.dq_d - qd_.dqbar).array();
    return sigma_;
  }

  // e = q_d − q̄, ė = q̇_d − q̄̇
  void tracking_error(const Reference& r) noexcept {
    e_ = r.q_d - qd_.qbar;
    de_ = r.dq_d - qd_.dqbar;
  }

  // τ_r = τ_c + g(q̄) (eq. 19); φ, φ̇ and τ_t = K_t φ + D_t φ̇ (eq. 5) from the measured θ, q.
  void reference_torque(const Sensors& s, Command& out) noexcept {
    out.tau_r = out.tau_c + qd_.g;
    phi_ = s.theta - s.q;
    dphi_ = s.dtheta - s.dq;
    transmission_torque(model_, s.q, s.theta, s.dq, s.dtheta, out.tau_t);
  }

  // The torque loop, then the final check of the output; on success the gravity
  // compensation of the safe state is refreshed.
  void end_sample(const Sensors& s, Command& out) noexcept {
    torque_loop(s, out);
    if (!out.tau_m.allFinite() && latch(kFaultOutputNonFinite)) return safe_state(s, out);
    g_safe_ = qd_.g;
    out.faults = faults_;
  }

  // Conditional integration (docs/controllers.md, "Anti-wind-up"): joint i's actuator cannot
  // deliver τ_m,i (motor_torque_range at θ̇_i) and the integral's change d_i pushes τ_m,i further
  // out (its term −B K_τI d_i has the sign of the excess) → d_i = 0. Discrete (`undo`): this
  // sample's increment d is taken back from τ̃_I and from τ_m; continuous: the rate d is zeroed.
  template <class V>
  void hold_integral_at_limit(const Sensors& s, Command& out, V&& d, bool undo) noexcept {
    for (int i = 0; i < model_.k; ++i) {
      const double push = -model_.B[i] * lq_.K_tauI[i] * d[i];
      if (!integral_pushes_beyond_limit(model_, i, s.dtheta[i], out.tau_m[i], push)) continue;
      if (undo) {
        tau_I_[i] -= d[i];
        out.tau_I[i] = tau_I_[i];
        out.tau_m[i] -= push;
      }
      d[i] = 0.0;
    }
  }

  // Eq. (31): τ_m = τ_r + (D_m − D_a)θ̇ − B K_τI τ̃_I + B M⁻¹(q̄)(K_t φ + D_t φ̇ − g(q̄)) − B K_φ φ − B K_φ̇ φ̇;
  // passive: τ_m = u + K_T (u − τ_t), u = τ_r − D_a θ̇ (docs/controllers.md, "Torque loops")
  void torque_loop(const Sensors& s, Command& out) noexcept {
    if (passive_) {
      // the motor's inertia shaped to B / (1 + K_T), driven by u
      out.tau_m.array() = out.tau_r.array() - active_.gains.D_a.array() * s.dtheta.array();
      out.tau_m.array() += K_T_.array() * (out.tau_m - out.tau_t).array();
      return;
    }
    // M⁻¹(q̄)(τ_t − g(q̄)) with M factored at the q̄ of this sample
    tmp_ = out.tau_t - qd_.g;
    factor_mass_at_qbar(model_, qd_).solve_in_place(tmp_);
    out.tau_m.array() = out.tau_r.array() + (model_.D_m - active_.gains.D_a).array() * s.dtheta.array() +
                        model_.B.array() * (tmp_.array() - lq_.K_tauI.array() * out.tau_I.array() -
                                            lq_.K_phi.array() * phi_.array() - lq_.K_dphi.array() * dphi_.array());
  }

  LqDesign lq_;
  DiscretePsmcState psmc_state_;
  DiscretePsmcOutput psmc_out_;
  PdState pd_state_;
  Eigen::VectorXd sigma_, e_, de_;  // [k]
  Eigen::VectorXd tau_I_;           // [k] τ̃_I of the discrete form
  Eigen::VectorXd dtau_I_;          // [k] this sample's increment of τ̃_I (0 for the passive loop)
  Eigen::VectorXd K_T_;             // [k] torque feedback gain of the passive loop
  bool passive_;                    // torque_loop = passive
  bool limited_;                    // the model has actuator limits (anti-wind-up)
};

// Tomei (1991): θ_d = q_d + K_t⁻¹ g(q_d), τ_m = K_P(θ_d − θ) − K_D θ̇ + g(q_d), applied directly.
class TomeiController : public ControllerBase {
 public:
  TomeiController(const Model& model, const ControllerParams& params)
      : ControllerBase(model, params), dyn_(model), theta_d_(Eigen::VectorXd::Zero(model.k)) {}
  std::string name() const override {
    return params_.form == ControllerParams::Form::continuous ? "tomei(continuous)" : "tomei(discrete)";
  }

  void update(double, double period, const Sensors& s, const Reference& r, Command& out) noexcept override {
    if (!begin_update(period, s, r, out)) return;
    law(s, r, out);
    check_oscillation(s, out);
  }

 protected:
  // The continuous form: a static law, no state.
  int continuous_state_size() const noexcept { return 0; }
  void continuous_initial_state(VecMut z) const noexcept { z.setZero(); }
  void evaluate_continuous(const Sensors& s, const Reference& r, const VecRef&,
                           VecMut, Command& out) noexcept {
    if (check_sizes(s, r, out)) law(s, r, out);
  }

 private:
  void reset_state() noexcept override {}

  void law(const Sensors& s, const Reference& r, Command& out) noexcept {
    if (faults_ || latch(check_inputs(s, r))) return safe_state(s, out);
    // q̄ is only logged here (Tomei's law does not use it); no fault on a slow convergence
    equivalent_position(s, out);
    // θ_d = q_d + K_t⁻¹ g(q_d): the motor position that holds q_d at rest (eq. 6)
    const Eigen::VectorXd& g_d = static_motor_position(model_, dyn_, r.q_d, theta_d_);
    out.tau_c.array() = active_.gains.K_P.array() * (theta_d_ - s.theta).array() -
                        active_.gains.K_D.array() * s.dtheta.array();
    out.tau_m = out.tau_c + g_d;
    out.tau_r = g_d;
    out.p = r.q_d;
    transmission_torque(model_, s.q, s.theta, s.dq, s.dtheta, out.tau_t);
    out.tau_I.setZero();
    if (!out.tau_m.allFinite() && latch(kFaultOutputNonFinite)) return safe_state(s, out);
    if (qd_.converged) g_safe_ = qd_.g;
    out.faults = faults_;
  }

  Data dyn_;                 // g(q_d)
  Eigen::VectorXd theta_d_;  // [k]
};

// A controller configured in continuous form: C's law as a ContinuousForm (t is not used by
// the laws: the reference carries the time dependence).
template <class C>
class WithContinuousForm final : public C, public ContinuousForm {
 public:
  using C::C;
  int state_size() const noexcept override { return C::continuous_state_size(); }
  void initial_state(VecMut z) const noexcept override { C::continuous_initial_state(z); }
  void evaluate(double, const Sensors& s, const Reference& r, const VecRef& z,
                VecMut dz, Command& out) noexcept override {
    C::evaluate_continuous(s, r, z, dz, out);
  }
};

}  // namespace

std::unique_ptr<Controller> make_controller(const Model& model, const ControllerParams& params) {
  validate_params(model, params);
  const bool continuous = params.form == ControllerParams::Form::continuous;
  if (params.kind == ControllerParams::Kind::tomei) {
    if (continuous) return std::make_unique<WithContinuousForm<TomeiController>>(model, params);
    return std::make_unique<TomeiController>(model, params);
  }
  if (continuous) return std::make_unique<WithContinuousForm<CascadeController>>(model, params);
  return std::make_unique<CascadeController>(model, params);
}

ContinuousForm* continuous_form(Controller& c) noexcept { return dynamic_cast<ContinuousForm*>(&c); }
DiscreteState* discrete_state(Controller& c) noexcept { return dynamic_cast<DiscreteState*>(&c); }
const DiscreteState* discrete_state(const Controller& c) noexcept { return dynamic_cast<const DiscreteState*>(&c); }
int continuous_state_size(Controller& c) noexcept {
  const ContinuousForm* f = continuous_form(c);
  return f ? f->state_size() : 0;
}

}  // namespace psmc
