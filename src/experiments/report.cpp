// The file side of `psmc paper`: paths, the plotting tool, report.md and the summary table.
#include "psmc/experiments/report.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>

#include "psmc/errors.hpp"
#include "psmc/io/paths.hpp"
#include "psmc/io/text_format.hpp"
#include "psmc/experiments/interaction_report.hpp"
#include "psmc/experiments/sim_output.hpp"

namespace psmc::io {

namespace {

// "200, 200, 100, 100"
std::string list(const Eigen::VectorXd& v) {
  std::string s;
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v(i));
  return s;
}

std::vector<const PaperOutcome*> of_experiment(const std::vector<PaperOutcome>& out, const std::string& exp) {
  std::vector<const PaperOutcome*> r;
  for (const PaperOutcome& o : out)
    if (o.run.experiment == exp) r.push_back(&o);
  return r;
}

void setup_section(std::ostream& md, const PaperOutcome& ref) {
  const Model& m = ref.scenario.model;
  const ControllerParams& c = ref.scenario.controller;
  const SimOptions& s = ref.scenario.sim;
  md << "## 1. Setup\n\n";
  md << "**Robot: `" << m.name << "`** (" << m.k << " joints; `models/compact4.urdf` + `models/compact4.yaml`, docs/method.md §7). "
     << "The paper simulates IIT's compliant arm but publishes only the transmission stiffness K_t. "
     << "Every other robot value below is a reconstruction of an arm of that class and is *not* the paper's.\n\n";
  md << "| joint | name | K_t N·m/rad (paper) | D_t N·m·s/rad | B kg·m² | D_m N·m·s/rad | Γ N·m | link mass kg |\n";
  md << "|---|---|---|---|---|---|---|---|\n";
  for (int j = 0; j < m.k; ++j)
    md << "| " << j + 1 << " | " << m.links[j].joint_name << " | " << num(m.K_t(j)) << " | " << num(m.D_t(j)) << " | "
       << num(m.B(j)) << " | " << num(m.D_m(j)) << " | " << num(m.Gamma(j)) << " | " << num(m.links[j].mass) << " |\n";
  md << "\nB₃ = B₄ = 0.1 kg·m² rather than a heavier 0.3: with 0.3 the paper's scheme is unstable when sampled at "
        "1 kHz (the feedback-linearisation term B M⁻¹(q̄) of eq. 31 amplifies the model error M(q̄) ≠ M(q) by about 55 "
        "about the upper-arm axis). `scenarios/stability_B0.3_T1ms.yaml` and `stability_B0.3_T0.5ms.yaml` show it. "
        "The torque limits Γ are reconstructed as well; the paper does not state them.\n\n";
  md << "**Controllers** (the paper's values unless marked): K_P = diag(" << list(c.K_P) << "), K_D = diag(" << list(c.K_D)
     << "), K_I = diag(" << list(c.K_I) << "), active damping D_a = diag(" << list(c.D_a) << "), LQ weights Q = diag("
     << num(c.lq.q_phi) << " I, " << num(c.lq.q_dphi) << " I, " << num(c.lq.q_tauI) << " I), R = " << num(c.lq.r)
     << " I, μ = " << num(c.lq.mu) << " (see the interpretation below), sample time T = " << num(c.T * 1e3)
     << " ms (reconstructed; the paper does not give it), Γ from the robot (reconstructed). PSMC runs with Λ = λ I, "
        "λ ∈ {0.1, 0.5, 1} for the step and {0.1, 0.5} for the sine (the paper shows only 0.1 there). PD is the "
        "torque-limited PD on q̄ of Albu-Schäffer et al. 2012 with the same gains and Γ. Tomei (1991) is a third, "
        "non-paper baseline.\n\n";
  md << "**Simulation:** " << (s.plant.integrator.method == Integrator::rk4 ? "fixed-step RK4 with " + std::to_string(resolve_integrator(m, c.T, s.plant.integrator).substeps) + " sub-steps per sample" : std::string("Dormand–Prince 5(4)"))
     << ", zero-order hold on τ_m, ideal sensors, start at rest at q = θ = 0 (arm hanging). Step: every joint 0 → 0.5 rad at "
        "t = 0.1 s, 3 s. Sine: joints 1–2 hold 0, joints 3–4 track 0.5 sin(π t) rad with +0.6 rad added at t = 2.7 s, 5 s.\n\n";
}

void interpretation_section(std::ostream& md, const PaperOutcome& ref) {
  const ControllerParams& c = ref.scenario.controller;
  md << "## 2. Interpretation choices (docs/method.md §2–§6, §9)\n\n"
     << "- **LQ weights.** The paper's text \"Q = diag(10³K_I, 10²D_I, 10 I_4)\" is garbled; we read it as Q = diag(10³ I, "
        "10² I, 10 I) on (φ, φ̇, τ̃_I), with R = I and μ = 1.\n"
     << "- **Discrete PSMC.** The paper gives only the continuous form (eq. 18–19). The controller runs the backward-Euler "
        "discretisation of Kikuuwe et al. 2010, solved exactly with the identity of eq. 17 (docs/method.md §3), with a₋₁ = a₋₂ = 0; "
        "sgn(0) is set-valued.\n"
     << "- **Equivalent link position q̄.** Newton–Raphson on g(q̄) = K_t(θ − q̄) (eq. 7), warm-started from the previous "
        "sample (cold start from θ), stopped when the step is below " << num(c.qbar.tolerance) << " rad (‖·‖∞) or after r_max = "
     << c.qbar.r_max << " iterations; q̄̇ from eq. 9. The position loops (PSMC and PD) use q̄ only, and eq. 31 uses q̄ in place of q.\n"
     << "- **Torque loop.** τ̃_I = ∫(τ_r − τ_t) by backward Euler including the current sample; τ_m of eq. 31 uses it.\n"
     << "- **Tomei** applies K_P(θ_d − θ) − K_D θ̇ + g(q_d) directly as motor torque, with no torque loop and no torque "
        "limit, so its torques can exceed Γ.\n"
     << "- **Sampling.** Events act from sample round(t_e/T); q̇_d of a step or jump is 0; τ_m is held over each period.\n"
     << "- **Metrics** (docs/method.md §9) are computed on every controller sample. Progress towards a jump is measured against the "
        "moving reference, so the sine's jump is handled like the step. W is the 1.5 s after the event. The report adds three "
        "measures of its own: the RMS error before the event, the number of zero crossings of e = q_d − q in W (ignoring "
        "|e| ≤ 2 % of the jump), and the total variation Σ|Δτ_m| of the motor torque in W.\n\n";
}

void metrics_table(std::ostream& md, const std::vector<const PaperOutcome*>& runs, bool with_rms_before) {
  md << "| run | joint | overshoot % | rise s | settling s | RMS error mrad |";
  if (with_rms_before) md << " RMS before 2.7 s mrad |";
  md << " peak τ_m N·m | peak dτ_m N·m/s | peak q̇ in W rad/s | q̇ sign changes in W | error crossings in W | Σ|Δτ_m| in W N·m |\n";
  md << "|---|---|---|---|---|---|" << (with_rms_before ? "---|" : "") << "---|---|---|---|---|---|\n";
  for (const PaperOutcome* o : runs) {
    const auto& js = o->result.metrics.joints;
    for (std::size_t j = 0; j < js.size(); ++j) {
      const JointMetrics& m = js[j];
      const PaperJointExtras ex = j < o->extras.size() ? o->extras[j] : PaperJointExtras{};
      md << "| " << (j == 0 ? "`" + o->run.name + "`" : "") << " | " << j + 1 << " | " << opt(m.overshoot_pct) << " | "
         << opt(m.rise_time_s) << " | " << opt(m.settling_time_s) << " | " << num(m.rms_error_rad * 1e3) << " |";
      if (with_rms_before) md << " " << num(ex.rms_error_before_event * 1e3) << " |";
      md << " " << num(m.peak_tau_m) << " | " << num(m.peak_dtau_m) << " | " << opt(m.peak_dq_after_event) << " | "
         << opt(m.dq_sign_changes_after_event) << " | " << opt(ex.error_crossings) << " | "
         << num(ex.tau_m_variation_after_event) << " |\n";
    }
  }
  md << "\n";
}

void figure(std::ostream& md, const ReportContext& ctx, const std::string& file, const std::string& caption) {
  if (ctx.figures_drawn) md << "![" << caption << "](" << file << ".png)\n\n*" << caption << "* (`" << file << ".svg` too)\n\n";
  else md << "*(" << file << ".png not drawn: " << ctx.figures_note << ")*\n\n";
}

void claims_section(std::ostream& md, const std::vector<Claim>& claims) {
  md << "## 4. The paper's claims (§4.2) against our numbers\n\n"
     << "Each verdict below is computed from the metrics by `psmc::assess_claims` (src/experiments/paper.cpp); the rule is "
        "stated with it, so the text stays true when the numbers change.\n\n";
  md << "| # | claim | verdict |\n|---|---|---|\n";
  for (const Claim& c : claims) md << "| " << c.number << " | " << c.statement << " | **" << to_string(c.verdict) << "** |\n";
  md << "\n";
  for (const Claim& c : claims) {
    md << "### Claim " << c.number << ": " << to_string(c.verdict) << "\n\n"
       << "> " << c.statement << "\n\n"
       << "Rule: " << c.rule << ". Figure: " << c.figure << ".\n\n";
    for (const std::string& e : c.evidence) md << "- " << e << "\n";
    md << "\n";
  }
}

// docs/method.md §3 property (v): when PSMC beats the saturated PD, with the numbers of this run.
void discussion_section(std::ostream& md, const std::vector<PaperOutcome>& out) {
  md << "## 5. Why: PSMC against the saturated PD (docs/method.md §3, property (v))\n\n"
     << "Below saturation the discrete PSMC is exactly a PID acting on the proxy, and the proxy follows q_d through the "
        "first-order lag 1/(1 + λs). PSMC therefore behaves like the same PD fed a low-pass-filtered reference, until the "
        "torque limit is reached. At a jump J in q_d its first sample asks for about K_A·J/(T + λ) ≈ K_D·J/λ; beyond Γ it "
        "saturates and slides on σ − ȧ − λä = 0, so the error is asked to decay with time constant λ. The torque-limited "
        "PD with the same gains also saturates at once (K_P·J > Γ here). Its torque only falls below Γ once K_P e + K_D ė "
        "does, and it vanishes along K_P e + K_D ė = 0, a decay with time constant K_D/K_P. So the comparison turns on λ "
        "against K_D/K_P:\n\n"
     << "- λ < K_D/K_P: PSMC asks for a *faster* approach than the PD's own and keeps pushing at Γ longer. On a "
        "compliant joint this means more speed at arrival and more overshoot than PD, not less.\n"
     << "- λ > K_D/K_P: PSMC asks for a slower approach. The response is over-damped and slower, and for a large enough λ "
        "the first push K_D·J/λ stays below Γ, so PSMC never saturates and is simply a PD on a filtered reference.\n"
     << "- Γ decides how much of the jump each controller spends in saturation. A smaller Γ lengthens both saturated phases.\n"
     << "- K_I: with an integral term a saturated PID keeps integrating (wind-up) and overshoots when it leaves saturation. "
        "PSMC's integrator lives on the proxy side and stops growing while the proxy slides, so there is no wind-up. This "
        "is where PSMC's advantage is largest. The paper's experiments use K_I = 0 and so never exercise it.\n"
     << "- On a smooth reference (σ includes q̇_d) the proxy stays on q_d, so below saturation PSMC and PD send the same "
        "torque, whatever λ. Claim 4 holds for that reason. The two differ only where a limit is reached or the "
        "reference jumps (q̇_d of a jump is 0, so the proxy lags the jump).\n\n";
  const PaperOutcome* pd = find_outcome(out, "step_pd");
  if (!pd) return;
  const ControllerParams& c = pd->scenario.controller;
  const Eigen::VectorXd& J = pd->scenario.metrics.jump;
  md << "In numbers, for the step (J = 0.5 rad), with the overshoot measured against PD's:\n\n"
     << "| joint | K_D/K_P s | Γ N·m | K_P·J N·m | PD overshoot % |";
  std::vector<const PaperOutcome*> ps;
  for (const char* n : {"step_psmc_lambda0.1", "step_psmc_lambda0.5", "step_psmc_lambda1"})
    if (const PaperOutcome* o = find_outcome(out, n)) ps.push_back(o);
  for (const PaperOutcome* o : ps) md << " " << o->run.label << ": push N·m, λ vs K_D/K_P, overshoot % |";
  md << "\n|---|---|---|---|---|";
  for (std::size_t i = 0; i < ps.size(); ++i) md << "---|";
  md << "\n";
  int faster = 0, faster_more_os = 0, slower = 0, slower_less_os = 0;
  for (int j = 0; j < static_cast<int>(J.size()); ++j) {
    const double tc = c.K_D(j) / c.K_P(j);
    const double os_pd = pd->result.metrics.joints[j].overshoot_pct.value_or(0.0);
    md << "| " << j + 1 << " | " << num(tc) << " | " << num(c.Gamma(j)) << " | " << num(c.K_P(j) * std::abs(J(j))) << " | "
       << num(os_pd) << " |";
    for (const PaperOutcome* o : ps) {
      const ControllerParams& cp = o->scenario.controller;
      const double K_A = cp.K_D(j) + cp.K_P(j) * cp.T + cp.K_I(j) * cp.T * cp.T;
      const double push = K_A * std::abs(J(j)) / (cp.T + cp.lambda(j));
      const double os = o->result.metrics.joints[j].overshoot_pct.value_or(0.0);
      const bool fast = cp.lambda(j) < tc;
      (fast ? faster : slower) += 1;
      if (fast && os > os_pd) ++faster_more_os;
      if (!fast && os < os_pd) ++slower_less_os;
      md << " " << num(push) << (push > cp.Gamma(j) ? " (saturated)" : " (below Γ)") << ", " << (fast ? "λ < " : "λ ≥ ")
         << num(tc) << ", " << num(os) << " |";
    }
    md << "\n";
  }
  md << "\nOf the " << faster << " (joint, λ) pairs with λ < K_D/K_P, " << faster_more_os
     << " overshoot more than PD. Of the " << slower << " pairs with λ ≥ K_D/K_P, " << slower_less_os
     << " overshoot less than PD. The ordering predicted by property (v) "
     << (faster_more_os == faster && slower_less_os == slower ? "holds on every joint" : "holds only in part") << ".\n\n";
  // the paper's "considerable oscillations" of PD against ours
  if (const PaperOutcome* spd = find_outcome(out, "sine_pd")) {
    double os = 0.0;
    int cross = 0;
    for (std::size_t j = 0; j < spd->result.metrics.joints.size(); ++j) {
      os = std::max(os, spd->result.metrics.joints[j].overshoot_pct.value_or(0.0));
      if (j < spd->extras.size()) cross = std::max(cross, spd->extras[j].error_crossings.value_or(0));
    }
    md << "The paper says its PD \"shows considerable oscillations\" after the 2.7 s jump. Our saturated PD overshoots by at "
          "most " << num(os) << " % of the jump and its error changes sign " << cross << " time(s) in the 1.5 s after it. "
          "The paper gives too little detail (robot values, Γ, T, how the PD saturates) to tell where the difference "
          "comes from.\n\n";
  }
  if (const PaperOutcome* p1 = find_outcome(out, "step_psmc_lambda0.1")) {
    int more = 0;
    for (int j = 0; j < static_cast<int>(J.size()); ++j)
      more += p1->result.metrics.joints[j].overshoot_pct.value_or(0.0) > pd->result.metrics.joints[j].overshoot_pct.value_or(0.0);
    md << "With the paper's λ = 0.1 and these gains, PSMC overshoots the step more than PD on " << more << " of " << J.size()
       << " joints. " << (more > 0 ? "The smoothness the paper reports appears here only with λ > K_D/K_P, and that also makes the response slower."
                                   : "PSMC is the smoother of the two even at λ = 0.1.")
       << "\n\n";
  }
}

}  // namespace

std::string scenarios_dir() { return data_dir("PSMC_SCENARIOS_DIR", "scenarios", "step.yaml"); }
std::string tools_dir() { return data_dir("PSMC_TOOLS_DIR", "tools", "plot_paper.py"); }

std::optional<std::string> find_plot_python() {
  for (const char* cand : {"/usr/bin/python3", "python3"}) {
    const std::string cmd = std::string(cand) + " -c 'import matplotlib' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return std::string(cand);
  }
  return std::nullopt;
}

int run_plot_tool(const std::string& python, const std::string& dir, const std::string& script,
                  const std::vector<std::string>& more_args) {
  std::string cmd = shell_quote(python) + " " + shell_quote(tools_dir() + "/" + script) + " " + shell_quote(dir);
  for (const std::string& a : more_args) cmd += " " + shell_quote(a);
  // system() returns a wait status: the tool's exit code, or 128 + signal as a shell reports it
  const int st = std::system(cmd.c_str());
  if (st == -1) return -1;
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  return WIFSIGNALED(st) ? 128 + WTERMSIG(st) : -1;
}

const std::vector<std::string>& paper_figure_names() {
  static const std::vector<std::string> names = {"fig5_step", "fig6_positions", "fig7_velocities", "fig8_torques"};
  return names;
}

void write_paper_report(const std::string& path, const std::vector<PaperOutcome>& outcomes,
                        const std::vector<Claim>& claims, const ReportContext& ctx) {
  std::ostringstream md;
  md << "# Reproduction of Kashiri et al. 2014, §4.2 (Fig. 5–8)\n\n"
     << "Generated by `psmc paper` (`make paper`). The numbers, the tables and the verdicts below all come from this run; "
        "`docs/paper.md` explains how to read them. Files: one CSV log per run (`NAME.csv`), `metrics.json` (docs/method.md §9), "
        "the figures (`fig5_step`, `fig6_positions`, `fig7_velocities`, `fig8_torques`, PNG and SVG), and this report.\n\n";
  if (outcomes.empty()) throw InputError(path, "", "no runs to report");
  setup_section(md, outcomes.front());
  interpretation_section(md, outcomes.front());

  md << "## 3. Results\n\n";
  if (!ctx.figures_drawn) md << "**No figures:** " << ctx.figures_note << "\n\n";
  md << "Line styles follow the paper's captions: reference red, PD solid with □, PSMC λ = 0.1 solid with *, λ = 0.5 "
        "dash-dot with △, λ = 1 dashed with ○; Tomei (not in the paper) dotted with ×. Colours are ours.\n\n";
  md << "### Step response (Fig. 5)\n\n";
  figure(md, ctx, "fig5_step", "Fig. 5: link positions for a 0.5 rad step at 0.1 s on every joint");
  metrics_table(md, of_experiment(outcomes, "step"), false);
  md << "### Sine tracking with a discontinuity at 2.7 s (Fig. 6–8)\n\n";
  figure(md, ctx, "fig6_positions", "Fig. 6: link positions and the reference");
  figure(md, ctx, "fig7_velocities", "Fig. 7: link velocities");
  figure(md, ctx, "fig8_torques", "Fig. 8: motor torques");
  md << "Joints 1–2 have no jump (J = 0): their jump-based metrics are undefined (—). Settling is \"—\" on the sine "
        "joints whenever the steady tracking error of the sine after the jump stays above 2 % of the jump "
        "(12 mrad) somewhere before the end of the run.\n\n";
  metrics_table(md, of_experiment(outcomes, "sine"), true);

  claims_section(md, claims);
  discussion_section(md, outcomes);

  if (ctx.interaction)
    write_interaction_section(md, *ctx.interaction, ctx.interaction_dir, ctx.interaction_figures_drawn,
                              ctx.interaction_figures_note);
  md << ctx.videos_md;

  md << "## " << (ctx.interaction ? "7" : "6") << ". Compute\n\n| run | controller | samples | simulation wall time ms |\n|---|---|---|---|\n";
  double sim_total = 0.0;
  for (const PaperOutcome& o : outcomes) {
    sim_total += o.result.sim.wall_time_s;
    md << "| `" << o.run.name << "` | " << o.result.sim.controller << " | " << o.result.sim.trace.samples() << " | "
       << num(o.result.sim.wall_time_s * 1e3) << " |\n";
  }
  md << "\nSimulation total " << num(sim_total * 1e3) << " ms; the whole `psmc paper` (files and figures included) "
     << fmt("%.2f", ctx.total_wall_s) << " s.\n";

  // under a temporary name, renamed when complete (docs/hardening.md, "Safe outputs")
  write_text_atomically(path, md.str());
}

std::string paper_summary(const std::vector<PaperOutcome>& outcomes, const std::vector<Claim>& claims) {
  std::string s = fmt("%-22s %9s %8s %9s %9s %9s %10s %7s\n", "run", "overshoot", "rise", "settling", "rms",
                      "peak_tau", "peak_dtau", "wall");
  s += fmt("%-22s %9s %8s %9s %9s %9s %10s %7s\n", "", "max %", "mean s", "max s", "mean mrad", "max Nm", "max Nm/s",
           "ms");
  for (const PaperOutcome& o : outcomes) {
    const auto& js = o.result.metrics.joints;
    double os = 0.0, rise = 0.0, settle = 0.0, rms = 0.0, tau = 0.0, dtau = 0.0;
    int n_rise = 0;
    bool rise_missing = false, settle_missing = false, any_jump = false;
    for (std::size_t j = 0; j < js.size(); ++j) {
      const bool jump = o.scenario.metrics.jump.size() > static_cast<Eigen::Index>(j) && o.scenario.metrics.jump(static_cast<Eigen::Index>(j)) != 0.0;
      rms += js[j].rms_error_rad / static_cast<double>(js.size());
      tau = std::max(tau, js[j].peak_tau_m);
      dtau = std::max(dtau, js[j].peak_dtau_m);
      if (!jump) continue;
      any_jump = true;
      os = std::max(os, js[j].overshoot_pct.value_or(0.0));
      if (js[j].rise_time_s) rise += *js[j].rise_time_s, ++n_rise;
      else rise_missing = true;
      if (js[j].settling_time_s) settle = std::max(settle, *js[j].settling_time_s);
      else settle_missing = true;
    }
    const std::string rise_s = !any_jump || rise_missing || n_rise == 0 ? "-" : fmt("%.3f", rise / n_rise);
    const std::string settle_s = !any_jump || settle_missing ? "-" : fmt("%.3f", settle);
    s += fmt("%-22s %9.2f %8s %9s %9.2f %9.1f %10.0f %7.1f\n", o.run.name.c_str(), os,
             rise_s.c_str(), settle_s.c_str(), rms * 1e3, tau, dtau, o.result.sim.wall_time_s * 1e3);
  }
  s += "\nclaims of the paper's §4.2 (details in report.md):\n";
  for (const Claim& c : claims) s += fmt("  %d. %-17s %s\n", c.number, to_string(c.verdict).c_str(), c.statement.c_str());
  return s;
}

}  // namespace psmc::io
