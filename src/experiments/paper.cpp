// The paper's experiments (docs/method.md §8), the report's extra measures and the claim verdicts.
#include "psmc/experiments/paper.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace psmc {

namespace {

// Short decimal text of a number: integers above 100, three significant digits below.
std::string num(double v) {
  char buf[48];
  if (!std::isfinite(v)) return "n/a";
  if (std::abs(v) >= 100.0) std::snprintf(buf, sizeof buf, "%.0f", v);
  else std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string lambda_text(double lambda) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", lambda);
  return buf;
}

// Joints (0-based) that have a jump at the event.
std::vector<int> jump_joints(const PaperOutcome& o) {
  std::vector<int> js;
  const Eigen::VectorXd& J = o.scenario.metrics.jump;
  for (int j = 0; j < static_cast<int>(J.size()); ++j)
    if (J(j) != 0.0) js.push_back(j);
  return js;
}

// Largest overshoot over the given joints (null overshoot counts as 0).
double max_overshoot(const PaperOutcome& o, const std::vector<int>& js) {
  double m = 0.0;
  for (int j : js) m = std::max(m, o.result.metrics.joints[j].overshoot_pct.value_or(0.0));
  return m;
}

// Largest number of q̇ sign changes after the event over the joints.
int max_dq_sign_changes(const PaperOutcome& o, const std::vector<int>& js) {
  int m = 0;
  for (int j : js) m = std::max(m, o.result.metrics.joints[j].dq_sign_changes_after_event.value_or(0));
  return m;
}

// Largest number of error zero crossings after the event over the joints.
int max_error_crossings(const PaperOutcome& o, const std::vector<int>& js) {
  int m = 0;
  for (int j : js)
    if (j < static_cast<int>(o.extras.size())) m = std::max(m, o.extras[j].error_crossings.value_or(0));
  return m;
}

// Mean rise time over the joints; +inf when a joint never reaches 90 %.
double mean_rise(const PaperOutcome& o, const std::vector<int>& js) {
  double s = 0.0;
  for (int j : js) {
    const auto& r = o.result.metrics.joints[j].rise_time_s;
    if (!r) return std::numeric_limits<double>::infinity();
    s += *r;
  }
  return js.empty() ? 0.0 : s / static_cast<double>(js.size());
}

// Largest settling time over the joints; +inf when a joint never settles.
double max_settling(const PaperOutcome& o, const std::vector<int>& js) {
  double m = 0.0;
  for (int j : js) {
    const auto& s = o.result.metrics.joints[j].settling_time_s;
    if (!s) return std::numeric_limits<double>::infinity();
    m = std::max(m, *s);
  }
  return m;
}

std::string secs(double v) { return std::isinf(v) ? "never (within the run)" : num(v) + " s"; }

Claim claim_step_overdamped(const std::vector<PaperOutcome>& out, const ClaimThresholds& th) {
  Claim c;
  c.number = 1;
  c.statement = "In the step response PSMC tracks the target smoothly and over-damped, an improvement over PD.";
  c.figure = "fig5_step.png";
  c.rule = "a run counts as over-damped when no joint overshoots by more than " + num(th.overdamped_overshoot_pct) +
           " % of the step (the settling band); supported if every PSMC run is, partly if some are";
  const PaperOutcome* pd = find_outcome(out, "step_pd");
  const char* names[] = {"step_psmc_lambda0.1", "step_psmc_lambda0.5", "step_psmc_lambda1"};
  int over = 0, total = 0;
  if (pd) {
    const auto js = jump_joints(*pd);
    c.evidence.push_back("PD: largest overshoot " + num(max_overshoot(*pd, js)) + " %, up to " +
                         std::to_string(max_error_crossings(*pd, js)) + " zero crossing(s) of the error and " +
                         std::to_string(max_dq_sign_changes(*pd, js)) + " sign changes of q̇ in the 1.5 s after the step");
  }
  for (const char* n : names) {
    const PaperOutcome* o = find_outcome(out, n);
    if (!o) continue;
    const auto js = jump_joints(*o);
    const double os = max_overshoot(*o, js);
    const bool od = os <= th.overdamped_overshoot_pct;
    ++total;
    over += od ? 1 : 0;
    std::string line = o->run.label + ": largest overshoot " + num(os) + " %, up to " +
                       std::to_string(max_error_crossings(*o, js)) + " error zero crossing(s), " +
                       std::to_string(max_dq_sign_changes(*o, js)) + " q̇ sign changes → " +
                       (od ? "over-damped" : "not over-damped");
    if (pd) line += std::string(os < max_overshoot(*pd, jump_joints(*pd)) ? " (less overshoot than PD)" : " (more overshoot than PD)");
    c.evidence.push_back(line);
  }
  if (total == 0 || !pd) c.verdict = Verdict::not_evaluated;
  else if (over == total) c.verdict = Verdict::supported;
  else if (over > 0) c.verdict = Verdict::partly;
  else c.verdict = Verdict::not_supported;
  return c;
}

Claim claim_lambda_trend(const std::vector<PaperOutcome>& out) {
  Claim c;
  c.number = 2;
  c.statement = "A larger λ gives more damping and a slower response (the paper also writes that it \"reduces the settling time\").";
  c.figure = "fig5_step.png";
  c.rule = "damping: the largest overshoot and the number of q̇ sign changes do not grow with λ and one of them falls; "
           "slower: the mean rise time grows with λ; supported if both hold, partly if one does";
  std::vector<const PaperOutcome*> os;
  for (const char* n : {"step_psmc_lambda0.1", "step_psmc_lambda0.5", "step_psmc_lambda1"})
    if (const PaperOutcome* o = find_outcome(out, n)) os.push_back(o);
  if (os.size() < 2) return c;
  bool damp_mono = true, damp_strict = false, slower = true;
  for (std::size_t i = 0; i < os.size(); ++i) {
    const auto js = jump_joints(*os[i]);
    const double ov = max_overshoot(*os[i], js), rise = mean_rise(*os[i], js);
    const int sc = max_dq_sign_changes(*os[i], js);
    c.evidence.push_back(os[i]->run.label + ": largest overshoot " + num(ov) + " %, q̇ sign changes up to " +
                         std::to_string(sc) + ", mean rise time " + secs(rise) + ", slowest settling " +
                         secs(max_settling(*os[i], js)));
    if (i == 0) continue;
    const auto jp = jump_joints(*os[i - 1]);
    const double ovp = max_overshoot(*os[i - 1], jp), risep = mean_rise(*os[i - 1], jp);
    const int scp = max_dq_sign_changes(*os[i - 1], jp);
    damp_mono = damp_mono && ov <= ovp + 1e-9 && sc <= scp;
    damp_strict = damp_strict || ov < ovp - 1e-9 || sc < scp;
    slower = slower && (rise > risep || (std::isinf(rise) && !std::isinf(risep)));
  }
  const bool damping = damp_mono && damp_strict;
  c.verdict = damping && slower ? Verdict::supported : (damping || slower ? Verdict::partly : Verdict::not_supported);
  // the settling-time remark of the paper, checked separately
  const double s_first = max_settling(*os.front(), jump_joints(*os.front()));
  const double s_last = max_settling(*os.back(), jump_joints(*os.back()));
  c.evidence.push_back(std::string("settling time from the smallest to the largest λ: ") + secs(s_first) + " → " +
                       secs(s_last) + (s_last > s_first ? " (it grows: the paper's \"reduces\" does not hold here)"
                                                        : " (it does not grow)"));
  return c;
}

Claim claim_pd_oscillates(const std::vector<PaperOutcome>& out, const ClaimThresholds& th) {
  Claim c;
  c.number = 3;
  c.statement = "After the discontinuity at 2.7 s the torque-limited PD oscillates considerably while PSMC (λ = 0.1) recovers smoothly.";
  c.figure = "fig6_positions.png, fig7_velocities.png";
  c.rule = "on the joints with the jump, PD oscillates when it overshoots by more than " +
           num(th.overdamped_overshoot_pct) + " % of the jump; PSMC is smooth when it does not; supported if PD "
           "oscillates and PSMC λ = 0.1 is smooth, partly if only a larger λ is smooth";
  const PaperOutcome* pd = find_outcome(out, "sine_pd");
  const PaperOutcome* p1 = find_outcome(out, "sine_psmc_lambda0.1");
  const PaperOutcome* p5 = find_outcome(out, "sine_psmc_lambda0.5");
  if (!pd || !p1) return c;
  auto describe = [](const PaperOutcome& o) {
    const auto js = jump_joints(o);
    double dq = 0.0;
    for (int j : js) dq = std::max(dq, o.result.metrics.joints[j].peak_dq_after_event.value_or(0.0));
    return o.run.label + ": largest overshoot " + num(max_overshoot(o, js)) + " % of the jump, up to " +
           std::to_string(max_error_crossings(o, js)) + " error zero crossing(s), peak |q̇| " + num(dq) + " rad/s";
  };
  const auto js = jump_joints(*pd);
  const bool pd_osc = max_overshoot(*pd, js) > th.overdamped_overshoot_pct;
  const bool smooth1 = max_overshoot(*p1, jump_joints(*p1)) <= th.overdamped_overshoot_pct;
  const bool smooth5 = p5 && max_overshoot(*p5, jump_joints(*p5)) <= th.overdamped_overshoot_pct;
  c.evidence.push_back(describe(*pd) + (pd_osc ? " → overshoots" : " → no significant overshoot"));
  c.evidence.push_back(describe(*p1) + (smooth1 ? " → smooth" : " → overshoots"));
  if (p5) c.evidence.push_back(describe(*p5) + (smooth5 ? " → smooth" : " → overshoots"));
  if (pd_osc && smooth1) c.verdict = Verdict::supported;
  else if (pd_osc && smooth5) c.verdict = Verdict::partly;
  else c.verdict = Verdict::not_supported;
  return c;
}

Claim claim_similar_tracking(const std::vector<PaperOutcome>& out, const ClaimThresholds& th) {
  Claim c;
  c.number = 4;
  c.statement = "On the smooth part of the sine (before 2.7 s) PSMC tracks about as well as PD.";
  c.figure = "fig6_positions.png";
  c.rule = "RMS of q_d − q before 2.7 s on the sine joints (3, 4), PSMC λ = 0.1 against PD: supported if every "
           "ratio is within [1/" + num(th.similar_ratio) + ", " + num(th.similar_ratio) + "], partly if within [1/" +
           num(th.similar_ratio * th.similar_ratio) + ", " + num(th.similar_ratio * th.similar_ratio) + "]";
  const PaperOutcome* pd = find_outcome(out, "sine_pd");
  const PaperOutcome* p1 = find_outcome(out, "sine_psmc_lambda0.1");
  const PaperOutcome* p5 = find_outcome(out, "sine_psmc_lambda0.5");
  if (!pd || !p1 || pd->extras.empty() || p1->extras.empty()) return c;
  const auto js = jump_joints(*pd);
  auto rms = [](const PaperOutcome& o, int j) { return o.extras[j].rms_error_before_event; };
  bool within = true, roughly = true;
  for (int j : js) {
    const double r = rms(*p1, j) / rms(*pd, j);
    within = within && r <= th.similar_ratio && r >= 1.0 / th.similar_ratio;
    const double r2 = th.similar_ratio * th.similar_ratio;
    roughly = roughly && r <= r2 && r >= 1.0 / r2;
    std::string line = "joint " + std::to_string(j + 1) + ": PD " + num(rms(*pd, j) * 1e3) + " mrad, PSMC λ=0.1 " +
                       num(rms(*p1, j) * 1e3) + " mrad (ratio " + num(r) + ")";
    if (p5 && !p5->extras.empty()) line += ", PSMC λ=0.5 " + num(rms(*p5, j) * 1e3) + " mrad (ratio " + num(rms(*p5, j) / rms(*pd, j)) + ")";
    c.evidence.push_back(line);
  }
  // the held joints, for completeness
  for (int j = 0; j < static_cast<int>(pd->extras.size()); ++j) {
    if (std::find(js.begin(), js.end(), j) != js.end()) continue;
    c.evidence.push_back("joint " + std::to_string(j + 1) + " (held at 0, disturbed by the moving forearm): PD " +
                         num(rms(*pd, j) * 1e3) + " mrad, PSMC λ=0.1 " + num(rms(*p1, j) * 1e3) + " mrad");
  }
  c.verdict = within ? Verdict::supported : (roughly ? Verdict::partly : Verdict::not_supported);
  return c;
}

Claim claim_torque_changes(const std::vector<PaperOutcome>& out, const ClaimThresholds& th) {
  Claim c;
  c.number = 5;
  c.statement = "At the discontinuity PSMC changes the motor torques much less than the torque-limited PD.";
  c.figure = "fig8_torques.png";
  c.rule = "peak |dτ_m/dt| on the sine joints (3, 4), PSMC λ = 0.1 against PD: supported if every ratio is ≤ " +
           num(th.much_smaller_ratio) + ", partly if every ratio is < 0.99";
  const PaperOutcome* pd = find_outcome(out, "sine_pd");
  const PaperOutcome* p1 = find_outcome(out, "sine_psmc_lambda0.1");
  const PaperOutcome* p5 = find_outcome(out, "sine_psmc_lambda0.5");
  if (!pd || !p1) return c;
  const auto js = jump_joints(*pd);
  bool much = true, smaller = true;
  for (int j : js) {
    const double a = pd->result.metrics.joints[j].peak_dtau_m, b = p1->result.metrics.joints[j].peak_dtau_m;
    much = much && b <= th.much_smaller_ratio * a;
    smaller = smaller && b < 0.99 * a;
    std::string line = "joint " + std::to_string(j + 1) + ": peak |dτ_m/dt| PD " + num(a) + " N·m/s, PSMC λ=0.1 " + num(b) +
                       " N·m/s (ratio " + num(b / a) + ")";
    if (p5) line += ", PSMC λ=0.5 " + num(p5->result.metrics.joints[j].peak_dtau_m) + " N·m/s";
    c.evidence.push_back(line);
  }
  // the total variation of τ_m after the jump: the oscillation part of "substantial changes"
  if (!pd->extras.empty() && !p1->extras.empty()) {
    for (int j : js) {
      std::string line = "joint " + std::to_string(j + 1) + ": total variation Σ|Δτ_m| over the 1.5 s after the jump PD " +
                         num(pd->extras[j].tau_m_variation_after_event) + " N·m, PSMC λ=0.1 " +
                         num(p1->extras[j].tau_m_variation_after_event) + " N·m";
      if (p5 && !p5->extras.empty()) line += ", PSMC λ=0.5 " + num(p5->extras[j].tau_m_variation_after_event) + " N·m";
      c.evidence.push_back(line);
    }
  }
  // why the peaks coincide: the first PSMC push at the jump against Γ
  const ControllerParams& cp = p1->scenario.controller;
  for (int j : js) {
    const double J = p1->scenario.metrics.jump(j);
    const double K_A = cp.K_D(j) + cp.K_P(j) * cp.T + cp.K_I(j) * cp.T * cp.T;
    const double push = K_A * std::abs(J) / (cp.T + cp.lambda(j));
    c.evidence.push_back("joint " + std::to_string(j + 1) + ": PSMC's first push at the jump K_A·|J|/(T + λ) = " + num(push) +
                         " N·m against Γ = " + num(cp.Gamma(j)) + " N·m" +
                         (push > cp.Gamma(j) ? " → saturated in the first sample, like PD (K_P·|J| = " +
                                                   num(cp.K_P(j) * std::abs(J)) + " N·m)"
                                             : " → not saturated"));
  }
  c.verdict = much ? Verdict::supported : (smaller ? Verdict::partly : Verdict::not_supported);
  return c;
}

}  // namespace

const std::vector<ExperimentRun>& paper_runs() {
  // one run: experiment × controller (kind, λ for PSMC)
  auto run = [](const std::string& exp, const std::string& kind, double lambda) {
    ExperimentRun r;
    r.experiment = exp;
    r.scenario = exp + ".yaml";
    r.name = exp + "_" + kind + (kind == "psmc" ? "_lambda" + lambda_text(lambda) : "");
    r.label = kind == "psmc" ? "PSMC λ=" + lambda_text(lambda) : kind == "pd" ? "PD" : "Tomei";
    r.overrides = {"name=" + r.name, "controller.kind=" + kind};
    if (kind == "psmc") r.overrides.push_back("controller.lambda=" + lambda_text(lambda));
    return r;
  };
  static const std::vector<ExperimentRun> runs = {
      run("step", "pd", 0.0),   run("step", "psmc", 0.1), run("step", "psmc", 0.5),
      run("step", "psmc", 1.0), run("step", "tomei", 0.0), run("sine", "pd", 0.0),
      run("sine", "psmc", 0.1), run("sine", "psmc", 0.5), run("sine", "tomei", 0.0),
  };
  return runs;
}

PaperOutcome paper_outcome(ExperimentOutcome&& o) {
  PaperOutcome p;
  static_cast<ExperimentOutcome&>(p) = std::move(o);
  p.extras = paper_extras(p.result.sim.trace, p.scenario.metrics);
  return p;
}

std::vector<PaperJointExtras> paper_extras(const SampleTrace& tr, const MetricsSpec& spec) {
  std::vector<PaperJointExtras> ex;
  if (spec.event_time < 0.0) return ex;
  const long N = tr.samples();
  const long n_e = std::min(N, static_cast<long>(std::lround(spec.event_time / tr.T)));
  const long n_w = std::min(N, n_e + static_cast<long>(std::lround(spec.window / tr.T)));
  ex.resize(static_cast<std::size_t>(tr.k()));
  for (int j = 0; j < tr.k(); ++j) {
    PaperJointExtras& x = ex[j];
    // RMS tracking error before the event
    double s = 0.0;
    for (long n = 0; n < n_e; ++n) s += std::pow(tr.q_d(n, j) - tr.q(n, j), 2);
    x.rms_error_before_event = n_e > 0 ? std::sqrt(s / static_cast<double>(n_e)) : 0.0;
    // total variation of τ_m over W (the jump into sample n_e included)
    for (long n = std::max(1L, n_e); n < n_w; ++n) x.tau_m_variation_after_event += std::abs(tr.tau_m(n, j) - tr.tau_m(n - 1, j));
    // zero crossings of the error outside the band
    const double J = spec.jump.size() > j ? spec.jump(j) : 0.0;
    if (J == 0.0) continue;
    const double band = spec.settle_band * std::abs(J);
    int last = 0, changes = 0;
    for (long n = n_e; n < n_w; ++n) {
      const double e = tr.q_d(n, j) - tr.q(n, j);
      if (std::abs(e) <= band) continue;
      const int sg = e > 0 ? 1 : -1;
      if (last != 0 && sg != last) ++changes;
      last = sg;
    }
    x.error_crossings = changes;
  }
  return ex;
}

std::string to_string(Verdict v) {
  switch (v) {
    case Verdict::supported: return "supported";
    case Verdict::partly: return "partly supported";
    case Verdict::not_supported: return "not supported";
    case Verdict::not_evaluated: return "not evaluated";
  }
  return "?";
}

const PaperOutcome* find_outcome(const std::vector<PaperOutcome>& outcomes, const std::string& name) {
  for (const PaperOutcome& o : outcomes)
    if (o.run.name == name) return &o;
  return nullptr;
}

std::vector<Claim> assess_claims(const std::vector<PaperOutcome>& outcomes, const ClaimThresholds& th) {
  return {claim_step_overdamped(outcomes, th), claim_lambda_trend(outcomes), claim_pd_oscillates(outcomes, th),
          claim_similar_tracking(outcomes, th), claim_torque_changes(outcomes, th)};
}

}  // namespace psmc
