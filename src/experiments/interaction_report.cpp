// The interaction runs of `psmc paper`, their files, the figure tool and the report section.
#include "psmc/experiments/interaction_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/text_format.hpp"
#include "psmc/experiments/report.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/loop_guard.hpp"

namespace psmc::io {

namespace {

std::vector<const InteractionOutcome*> of_experiment(const std::vector<InteractionOutcome>& out, const std::string& e) {
  std::vector<const InteractionOutcome*> r;
  for (const InteractionOutcome& o : out)
    if (o.run.experiment == e) r.push_back(&o);
  return r;
}

const InteractionOutcome* find(const std::vector<InteractionOutcome>& out, const std::string& name) {
  for (const InteractionOutcome& o : out)
    if (o.run.name == name) return &o;
  return nullptr;
}

// The first item's measures (every shipped scenario has one).
const InteractionItemMetrics* item(const InteractionOutcome& o) {
  if (!o.result.interaction || o.result.interaction->items.empty()) return nullptr;
  return &o.result.interaction->items.front();
}

std::string faults_text(std::uint32_t f) {
  if (f == 0) return "none";
  std::string s = fmt("0x%x", f);
  if (f & kFaultSensorOutOfRange) s.append(" (speed/range)");
  if (f & kFaultSensorNonFinite) s.append(" (non-finite state)");
  return s;
}

// " (diverged at t = 0.93 s)" for a diverged run, else "".
std::string diverged_note(const InteractionOutcome* o) {
  if (!o || !o->result.sim.health().divergence_time_s) return "";
  return " (diverged at t = " + num(*o->result.sim.health().divergence_time_s) + " s)";
}

void table(std::ostream& md, const std::vector<const InteractionOutcome*>& runs) {
  md << "| run | controller | peak contact force N | impulse N·s | contact s | release s | energy ½φᵀK_tφ at release J "
        "| max abs(q_d − q) at release mrad | max abs(q_d − q) after release mrad | overshoot after release mrad | settling after release s | peak τ_m after release N·m "
        "| peak q̇ after release rad/s | peak point speed after release m/s | faults |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const InteractionOutcome* o : runs) {
    const auto& im = o->result.interaction;
    const InteractionItemMetrics* it = item(*o);
    double e_r = 0.0;
    if (im)
      for (const auto& j : im->joints) e_r = std::max(e_r, std::abs(j.error_at_release_rad));
    md << "| `" << o->run.name << "` | " << o->run.label << " | " << (it ? num(it->peak_force_N) : "—") << " | "
       << (it ? num(it->impulse_Ns) : "—") << " | "
       << (it && it->contact_start_s ? num(*it->contact_start_s) + "–" + opt(it->contact_end_s) : "—") << " | "
       << (im ? opt(im->release_time_s) : "—") << " | " << (im ? opt(im->transmission_energy_at_release_J) : "—")
       << " | " << (im && im->release_time_s ? num(e_r * 1e3) : "—") << " | "
       << (im ? opt(im->peak_error_after_release_rad, 1e3) : "—") << " | "
       << (im ? opt(im->overshoot_after_release_rad, 1e3) : "—") << " | "
       << (im ? (im->release_time_s && !im->settling_time_after_release_s ? std::string("never")
                                                                          : opt(im->settling_time_after_release_s))
              : "—")
       << " | " << (im ? opt(im->peak_tau_m_after_release) : "—") << " | " << (im ? opt(im->peak_dq_after_release) : "—")
       << " | " << (im ? opt(im->peak_point_speed_after_release) : "—") << " | " << faults_text(o->result.sim.faults)
       << diverged_note(o) << " |\n";
  }
  md << "\n";
}



// PSMC against PID after the release of one experiment, in words, from the numbers.
// `suffix` picks the torque loop: "" (eq. 31) or "_passive".
std::string psmc_vs_pid(const std::vector<InteractionOutcome>& out, const std::string& exp, const std::string& suffix) {
  const InteractionOutcome* pid = find(out, exp + "_pid" + suffix);
  const InteractionOutcome* ps = find(out, exp + "_psmc" + suffix);
  const InteractionOutcome* pd = find(out, exp + "_pd" + suffix);
  if (!pid || !ps || !pid->result.interaction || !ps->result.interaction) return "";
  const auto& a = *pid->result.interaction;
  const auto& b = *ps->result.interaction;
  std::string s = "**" + exp + (suffix.empty() ? ", eq. 31" : ", passive torque loop") + ":** ";
  if (pid->result.sim.faults || ps->result.sim.faults) {
    s.append("the cascade's torque loop faulted (PID ").append(faults_text(pid->result.sim.faults));
    s.append(", PSMC ").append(faults_text(ps->result.sim.faults)).append("), so the position loop never got to matter: ");
  }
  const double os_a = a.overshoot_after_release_rad.value_or(0.0), os_b = b.overshoot_after_release_rad.value_or(0.0);
  s.append("overshoot after release PID " + num(os_a * 1e3) + " mrad, PSMC " + num(os_b * 1e3) + " mrad");
  if (pd && pd->result.interaction)
    s.append(" (PD without integral " + num(pd->result.interaction->overshoot_after_release_rad.value_or(0.0) * 1e3) +
             " mrad)");
  s.append("; largest error after release PID " + opt(a.peak_error_after_release_rad, 1e3) + " mrad, PSMC " +
           opt(b.peak_error_after_release_rad, 1e3) + " mrad");
  s.append("; settling after release PID " + (a.settling_time_after_release_s ? num(*a.settling_time_after_release_s) + " s" : std::string("never")) +
           ", PSMC " + (b.settling_time_after_release_s ? num(*b.settling_time_after_release_s) + " s" : std::string("never")));
  const InteractionItemMetrics* ia = item(*pid);
  const InteractionItemMetrics* ib = item(*ps);
  if (ia && ib)
    s.append("; peak contact force PID " + num(ia->peak_force_N) + " N, PSMC " + num(ib->peak_force_N) + " N; impulse PID " +
             num(ia->impulse_Ns) + " N·s, PSMC " + num(ib->impulse_Ns) + " N·s");
  // three criteria, each "better" when PSMC's value is below 0.8 of PID's
  std::vector<std::string> better;
  if (os_b < 0.8 * os_a) better.push_back("overshoot");
  if (b.peak_error_after_release_rad.value_or(0.0) < 0.8 * a.peak_error_after_release_rad.value_or(0.0))
    better.push_back("largest error");
  if (b.settling_time_after_release_s &&
      (!a.settling_time_after_release_s || *b.settling_time_after_release_s < 0.8 * *a.settling_time_after_release_s))
    better.push_back("settling");
  s.append(". Verdict (PSMC better than PID by more than 20 % on overshoot, largest error, settling): ");
  if (pid->result.sim.faults || ps->result.sim.faults) {
    s.append("not decided by the position loop.");
  } else if (better.size() == 3) {
    s.append("PSMC helps on all three.");
  } else if (!better.empty()) {
    std::string which;
    for (const auto& w : better) which.append(which.empty() ? "" : ", ").append(w);
    s.append("PSMC helps in part (" + which + " only).");
  } else {
    s.append("PSMC does not help here.");
  }
  return s;
}

// "2000 N/m, 100 N·s/m" of the first item of a run's scenario.
std::string stiffness_text(const std::vector<InteractionOutcome>& out, const std::string& name) {
  const InteractionOutcome* o = find(out, name);
  if (!o || o->scenario.interaction.items.empty()) return "see the scenario file";
  const Interaction& it = o->scenario.interaction.items.front();
  return num(it.stiffness) + " N/m, " + num(it.damping) + " N·s/m";
}

// Samples clamped by the actuator limits, summed over the joints.
long saturated(const InteractionOutcome& o) {
  long n = 0;
  for (const JointMetrics& j : o.result.metrics.joints) n += j.saturated_samples;
  return n;
}

// "a / b" of two optional numbers (scale applied), "never" for a missing settling time.
std::string pair(const std::optional<double>& a, const std::optional<double>& b, double scale, bool settling) {
  auto one = [&](const std::optional<double>& v) { return v ? num(*v * scale) : std::string(settling ? "never" : "—"); };
  return one(a) + " / " + one(b);
}

// The two torque loops side by side (docs/controllers.md, "Torque loops"), and the held link.
void torque_loop_section(std::ostream& md, const std::vector<InteractionOutcome>& out) {
  md << "\n### The two torque loops\n\n"
        "The cascade controllers run on the paper's torque loop (eq. 31, `fl_lq`) and on the passive torque loop "
        "(`torque_loop: passive`, docs/controllers.md). The actuator limits of docs/model.md apply to both "
        "(compact4: 150 N·m on joints 1–2, 75 N·m on joints 3–4). Each cell is `fl_lq / passive`.\n\n"
        "| experiment | controller | peak contact force N | largest error after release mrad | overshoot after release mrad "
        "| settling after release s | saturated samples | faults |\n|---|---|---|---|---|---|---|---|\n";
  for (const char* e : {"wall", "push", "clamp"})
    for (const char* c : {"pd", "pid", "psmc"}) {
      const InteractionOutcome* a = find(out, std::string(e) + "_" + c);
      const InteractionOutcome* b = find(out, std::string(e) + "_" + c + "_passive");
      if (!a || !b || !a->result.interaction || !b->result.interaction) continue;
      const auto& ia = *a->result.interaction;
      const auto& ib = *b->result.interaction;
      const InteractionItemMetrics* fa = item(*a);
      const InteractionItemMetrics* fb = item(*b);
      md << "| " << e << " | " << a->run.label << " | " << (fa ? num(fa->peak_force_N) : "—") << " / "
         << (fb ? num(fb->peak_force_N) : "—") << " | "
         << pair(ia.peak_error_after_release_rad, ib.peak_error_after_release_rad, 1e3, false) << " | "
         << pair(ia.overshoot_after_release_rad, ib.overshoot_after_release_rad, 1e3, false) << " | "
         << pair(ia.settling_time_after_release_s, ib.settling_time_after_release_s, 1.0, true) << " | "
         << saturated(*a) << " / " << saturated(*b) << " | " << faults_text(a->result.sim.faults) << " / "
         << faults_text(b->result.sim.faults) << " |\n";
    }
  md << "\n";
  // the held link: eq. 31's FL term against B, predicted by the clamped mode
  const InteractionOutcome* c = find(out, "clamp_psmc");
  const InteractionOutcome* cp = find(out, "clamp_psmc_passive");
  if (!c || !cp) return;
  const Model& m = c->scenario.model;
  Data d(m);
  const Eigen::VectorXd q0 = c->scenario.x0.head(m.k);
  const Eigen::MatrixXd& M = crba(m, d, q0);
  std::string joints;
  for (int j = 0; j < m.k; ++j)
    if (M(j, j) < m.B(j)) {
      if (!joints.empty()) joints.append(", ");
      joints.append(fmt("joint %d (M = %.3g < B = %.3g kg·m²)", j + 1, M(j, j), m.B(j)));
    }
  const double rho_fl = analyze_scenario_clamped(c->scenario, JointClamp{}, ControllerParams::TorqueLoop::fl_lq).spectral_radius;
  const double rho_pa = analyze_scenario_clamped(cp->scenario, JointClamp{}, ControllerParams::TorqueLoop::passive).spectral_radius;
  double cmd = 0.0;
  for (const JointMetrics& j : c->result.metrics.joints) cmd = std::max(cmd, j.peak_tau_m_commanded);
  md << "- **The torque loop against a held link.** With the link held, the feedback-linearisation term "
        "B M⁻¹(q̄)(τ_t − g) of eq. 31 is no longer matched by the link's motion, and the motor sees the effective "
        "stiffness (B⁻¹ − M⁻¹)K_t, negative where M_ii < B_i. At the clamp pose that is "
     << (joints.empty() ? std::string("no joint") : joints)
     << ". The clamped mode (`psmc analyze --clamp`, every joint held by 10⁵ N·m/rad) gives spectral radius "
     << num(rho_fl) << " for `fl_lq` and " << num(rho_pa)
     << " for `passive`; the guard refuses `clamp` on eq. 31 (these three runs are run on purpose, to show it). "
        "Measured: PSMC on eq. 31 commanded up to "
     << num(cmd) << " N·m, the motors saturated on " << saturated(*c) << " samples, and the peak contact force was "
     << (item(*c) ? num(item(*c)->peak_force_N) : "—") << " N; on the passive loop " << saturated(*cp)
     << " samples and " << (item(*cp) ? num(item(*cp)->peak_force_N) : "—")
     << " N. This is the torque loop, not the position loop: PSMC's proxy cannot prevent it.\n";
}

// ISO/TS 15066:2016, Table A.2: quasi-static force limits per body region [N]; transient contact
// may reach twice these (the table's note). The body region each scenario stands for.
struct BodyRegion {
  const char* experiment;
  const char* region;
  double quasi_static_N;
  const char* why;
};
constexpr BodyRegion kRegions[] = {
    {"wall", "chest", 140.0, "the forearm's tip runs into a person's torso and stays pressed against it"},
    {"push", "hands and fingers", 140.0, "a person's hand pushes the forearm"},
    {"clamp", "hands and fingers", 140.0, "a person's hand grips and holds the forearm"},
};

void iso_section(std::ostream& md, const std::vector<InteractionOutcome>& out) {
  md << "\n### Contact forces against ISO/TS 15066\n\n"
        "ISO/TS 15066:2016, Table A.2, gives a quasi-static force limit per body region. A transient contact may "
        "reach twice that value. Each scenario stands for one body region, named below. Its contact lasts longer "
        "than a transient (wall 1.9 s, clamp 1.7 s), so the quasi-static limit is the one that applies once the "
        "contact settles; the transient limit applies to the first impact. The push force is the person's own "
        "60 N, so it is listed for completeness.\n\n"
        "| experiment | body region | why | quasi-static limit N | transient limit N |\n|---|---|---|---|---|\n";
  for (const BodyRegion& r : kRegions)
    md << "| " << r.experiment << " | " << r.region << " | " << r.why << " | " << num(r.quasi_static_N) << " | "
       << num(2.0 * r.quasi_static_N) << " |\n";
  md << "\n| run | peak contact force N | verdict |\n|---|---|---|\n";
  for (const BodyRegion& r : kRegions)
    for (const InteractionOutcome* o : of_experiment(out, r.experiment)) {
      const InteractionItemMetrics* it = item(*o);
      if (!it) continue;
      const double f = it->peak_force_N;
      const char* verdict = f <= r.quasi_static_N         ? "within the quasi-static limit"
                            : f <= 2.0 * r.quasi_static_N ? "above the quasi-static limit, within the transient one"
                                                          : "**above both limits**";
      md << "| `" << o->run.name << "` | " << num(f) << " | " << verdict << " |\n";
    }
  md << "\n";
}

}  // namespace

void write_force_csv(const std::string& path, const ScenarioResult& r) {
  static const std::vector<InteractionItemMetrics> none;
  const auto& items = r.interaction ? r.interaction->items : none;  // a reference, not a copy
  write_file_atomically(path, [&](std::FILE* f) {
    std::string line = "t";
    for (std::size_t i = 0; i < items.size(); ++i) line.append(",force").append(std::to_string(i + 1));
    for (std::size_t i = 0; i < items.size(); ++i) line.append(",speed").append(std::to_string(i + 1));
    line.push_back('\n');
    std::fputs(line.c_str(), f);
    const long N = r.sim.trace.samples();
    for (long n = 0; n < N; ++n) {
      line = fmt("%.12g", static_cast<double>(n) * r.sim.trace.T);  // 1 µs resolution beyond 10⁵ s
      for (const auto& it : items) line.append(fmt(",%.9g", it.force_N[static_cast<std::size_t>(n)]));
      for (const auto& it : items) line.append(fmt(",%.9g", it.speed_mps[static_cast<std::size_t>(n)]));
      line.push_back('\n');
      std::fputs(line.c_str(), f);
    }
  });
}

const std::vector<ExperimentRun>& interaction_runs() {
  static const std::vector<ExperimentRun> runs = [] {
    std::vector<ExperimentRun> r;
    for (const char* e : {"wall", "push", "clamp"}) {
      const std::string exp = e;
      auto add = [&](const char* suffix, const char* label, std::vector<std::string> ov, bool passive) {
        std::string name = exp;
        name.append("_").append(suffix);
        if (passive) name.append("_passive");
        ov.insert(ov.begin(), "name=" + name);
        ov.push_back(std::string("controller.torque_loop=") + (passive ? "passive" : "fl_lq"));
        // the clamp on eq. (31) is the documented instability of the held link
        const bool unstable = exp == "clamp" && !passive;
        r.push_back({name, exp, exp + ".yaml", std::string(label) + (passive ? ", passive" : ""), std::move(ov), unstable});
      };
      // the three cascade controllers on both torque loops, then Tomei (no torque loop)
      for (const bool passive : {false, true}) {
        add("pd", "PD", {"controller.kind=pd", "controller.K_I=0"}, passive);
        add("pid", "PID", {"controller.kind=pd"}, passive);
        add("psmc", "PSMC λ=0.1", {"controller.kind=psmc", "controller.lambda=0.1"}, passive);
      }
      add("tomei", "Tomei", {"controller.kind=tomei"}, false);
    }
    return r;
  }();
  return runs;
}

std::vector<InteractionOutcome> run_interaction_experiments(const std::string& dir, const BatchOptions& opt_in) {
  ensure_directory(dir);
  BatchOptions opt = opt_in;
  if (opt.progress.empty()) opt.progress = "interaction ";
  std::vector<InteractionOutcome> out = load_batch(interaction_runs(), opt);
  // each run's contact force beside its log
  run_batch(out, dir, opt, [&dir](const ExperimentOutcome& o) { write_force_csv(dir + "/" + o.run.name + "_force.csv", o.result); });
  return out;
}

void write_interaction_section(std::ostream& md, const std::vector<InteractionOutcome>& out, const std::string& subdir,
                               bool figures_drawn, const std::string& figures_note) {
  md << "## 6. Interaction: a wall, a push, a clamp (docs/interaction.md)\n\n"
     << "The paper argues for PSMC in unintended physical contact but only emulates contact by a jump in the reference. "
        "Here the contact itself is simulated (docs/interaction.md): a force on a point of the forearm, τ_ext = Jᵀ F, "
        "from a penalty wall, a force pulse or a stiff spring-damper clamp. Each scenario runs with PD (K_I = 0), PID "
        "(the same PD with the scenario's K_I, saturated at Γ, no anti-wind-up), PSMC λ = 0.1 with the same K_P, K_I, "
        "K_D and Γ, and Tomei. Files: `" << subdir << "/NAME.csv`, `" << subdir << "/metrics.json` (with an "
        "\"interaction\" object per run).\n\n"
     << "- `wall`: joint 1 ramps 0 → 0.9 rad; the forearm tip meets a wall (" << stiffness_text(out, "wall_pd")
     << ") at about 0.6 rad and is held; at 2.5 s the reference returns to 0.3 rad. Release = the end of the contact.\n"
     << "- `push`: holding shoulder 0.4 rad, elbow 0.8 rad, a 60 N half-sine push of 0.2 s on the middle of the forearm "
        "(sideways). Release = the end of the pulse.\n"
     << "- `clamp`: the middle of the forearm is held (" << stiffness_text(out, "clamp_pd")
     << ") from 0.8 s to 2.5 s while joint 1 is commanded +0.4 rad; then released.\n\n";
  if (figures_drawn)
    md << "![Interaction runs](" << subdir << "/fig_interaction.png)\n\n*Interaction runs: joint 1 position and "
          "reference (push: joint 2), contact force, motor torque of the same joint, clipped at ±80 N·m*\n\n";
  else
    md << "*(" << subdir << "/fig_interaction.png not drawn: " << figures_note << ")*\n\n";
  md << "Release metrics are on the controller samples from the release on; the settling band is "
     << num((out.empty() || !out.front().result.interaction ? 0.01 : out.front().result.interaction->settle_band_rad) * 1e3)
     << " mrad on every joint; overshoot is past the moving target, in the direction of the error at release "
        "(null on joints whose error at release is inside the band). Faults: the controller's latched fault bits "
        "(docs/controllers.md); after a fault it sends only gravity compensation and damping.\n\n";
  for (const char* e : {"wall", "push", "clamp"}) {
    md << "### " << e << "\n\n";
    table(md, of_experiment(out, e));
  }
  md << "### What the numbers say\n\n";
  for (const char* e : {"wall", "push", "clamp"}) {
    for (const char* suffix : {"", "_passive"}) {
      const std::string s = psmc_vs_pid(out, e, suffix);
      if (!s.empty()) md << "- " << s << "\n";
    }
  }
  torque_loop_section(md, out);
  iso_section(md, out);
  md << "\n";
}

}  // namespace psmc::io
