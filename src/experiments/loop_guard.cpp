// The stability of a scenario's loop and the guard before a run (docs/stability.md).
#include "psmc/experiments/loop_guard.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "psmc/errors.hpp"
#include "psmc/io/text_format.hpp"

namespace psmc {

StabilityReport analyze_scenario(const Scenario& sc, const StabilityOptions& opt) {
  // the plant's automatic sub-steps chosen once for every map built below
  SimOptions sim = sc.sim;
  sim.plant.integrator = resolve_integrator(sc.model, sc.controller.T, sim.plant.integrator);
  try {
    return analyze_stability(sc.model, sc.controller, sc.reference, sim, sc.x0, opt);
  } catch (const DesignError& e) {
    // the controller's design failed: name the scenario's key, not the function
    if (sc.file.empty()) throw;
    throw scenario_design_error(sc, e);
  }
}


namespace {

// "%.*g" of a number.
std::string num(double v, int digits = 6) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string vec(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s.append(i ? ", " : "").append(num(v[i], 4));
  return s + "]";
}

// Linearises one operating point (x0, ref held at its t = 0 value) into pt.
void guard_point(const Scenario& sc, const SimOptions& sim, const ReferenceTrajectory& ref, const Eigen::VectorXd& x0,
                 const StabilityOptions& opt, LoopGuardPoint& pt) {
  const int k = sc.model.k;
  std::uint32_t faults = 0;
  const LoopLinearisation* lin = nullptr;
  SampledLoopReport srep;
  ContinuousLoopReport crep;
  if (sc.controller.form == ControllerParams::Form::discrete) {
    srep = linearise_sampled_loop(sc.model, sc.controller, ref, sim, x0, opt, faults);
    pt.spectral_radius = srep.spectral_radius;
    pt.stable = srep.stable;
    lin = &srep;
  } else {
    ContinuousLoopField field(sc.model, sc.controller, ref, sim, x0);
    linearise_continuous_loop(sc.model, field, opt, faults, crep);
    pt.sampled = false;
    pt.spectral_radius = crep.max_real_part;
    pt.stable = crep.stable;
    lin = &crep;
  }
  if (faults != 0) {
    pt.skipped = "the controller faulted (bits " + io::fmt("0x%x", faults) + ") at this operating point";
    pt.stable = true;
    return;
  }
  // the modes are sorted least stable first
  if (!lin->modes.empty()) {
    pt.worst = lin->modes.front();
    pt.joint = joint_of_state(pt.worst.dominant_state, k);
  }
}

}  // namespace

SampledLoopReport analyze_scenario_clamped(const Scenario& sc, const JointClamp& clamp,
                                           ControllerParams::TorqueLoop torque_loop, const StabilityOptions& opt) {
  if (sc.controller.form != ControllerParams::Form::discrete)
    throw InputError(sc.file, "controller.form", "the clamped mode linearises the sampled loop: use form: discrete");
  ControllerParams p = sc.controller;
  p.torque_loop = torque_loop;
  const Eigen::VectorXd q0 = sc.x0.head(sc.model.k);
  try {
    return analyze_clamped_loop(sc.model, p, sc.sim, equilibrium_state(sc.model, q0), clamp, opt);
  } catch (const DesignError& e) {
    if (sc.file.empty()) throw;
    throw scenario_design_error(sc, e);
  }
}

namespace {

bool has_clamp(const Scenario& sc) {
  for (const Interaction& it : sc.interaction.items)
    if (it.kind == InteractionKind::clamp) return true;
  return false;
}

// The clamped operating point of a scenario with a clamp into pt.
void clamped_point(const Scenario& sc, const LoopGuardOptions& opt, LoopGuardPoint& pt) {
  const int k = sc.model.k;
  pt.where = "the links clamped at the initial pose (K_c = " + num(opt.clamp.stiffness) + " N m/rad on every joint)";
  pt.clamped = true;
  pt.q = sc.x0.head(k);
  try {
    const SampledLoopReport r = analyze_scenario_clamped(sc, opt.clamp, sc.controller.torque_loop, opt.stability);
    pt.spectral_radius = r.spectral_radius;
    pt.stable = r.stable;
    if (!r.modes.empty()) {
      pt.worst = r.modes.front();
      pt.joint = joint_of_state(pt.worst.dominant_state, k);
    }
  } catch (const DesignError&) {
    throw;
  } catch (const Error& e) {
    // the controller faulted at the clamped pose
    pt.skipped = e.what();
    pt.stable = true;
  }
}

}  // namespace

LoopGuardReport check_loop_guard(const Scenario& sc, const LoopGuardOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  const int k = sc.model.k;
  LoopGuardReport rep;
  rep.scenario = sc.file.empty() ? sc.name : sc.file;
  rep.T = sc.controller.T;
  // the plant's automatic sub-steps chosen once for every map built below
  SimOptions sim = sc.sim;
  sim.plant.integrator = resolve_integrator(sc.model, sc.controller.T, sim.plant.integrator);
  // the operating points: the initial state, then rest at q_d(t_i); the reference and x of each
  struct Op {
    ReferenceTrajectory ref;
    Eigen::VectorXd x0, q_d, dq_d;
  };
  std::vector<Op> ops;
  std::vector<LoopGuardPoint> pts;
  auto add = [&](const std::string& where, double t, const ReferenceTrajectory& ref, const Eigen::VectorXd& x0) {
    Reference r(k);
    ref.at_sample(0, sc.controller.T, r);
    for (const Op& o : ops)
      if (o.x0 == x0 && o.q_d == r.q_d && o.dq_d == r.dq_d) return;  // linearised already
    ops.push_back({ref, x0, r.q_d, r.dq_d});
    LoopGuardPoint p;
    p.where = where;
    p.t = t;
    p.q = x0.head(k);
    pts.push_back(std::move(p));
  };
  // the initial pose q0 at rest with the reference held there: an equilibrium (a moving reference
  // held, or a moving plant, would not be one and leaves neutral modes at z = 1)
  const Eigen::VectorXd q0 = sc.x0.head(k);
  add("rest at the initial pose", 0.0, ReferenceTrajectory::held(q0), equilibrium_state(sc.model, q0));
  const int m = std::max(1, opt.reference_times);
  const ReferenceTrajectory sampled = sc.reference.sampled(sc.controller.T);
  const long N = std::lround(sc.sim.duration / sc.controller.T);
  for (int i = 0; i <= m; ++i) {
    // the sample nearest to t_i = i · duration / m
    const long n = std::lround(static_cast<double>(N) * i / m);
    Reference r(k);
    sampled.at_sample(n, sc.controller.T, r);
    add("rest at the reference at t = " + num(static_cast<double>(n) * sc.controller.T, 4) + " s",
        static_cast<double>(n) * sc.controller.T, ReferenceTrajectory::held(r.q_d), equilibrium_state(sc.model, r.q_d));
  }
  for (std::size_t i = 0; i < ops.size(); ++i) {
    try {
      guard_point(sc, sim, ops[i].ref, ops[i].x0, opt.stability, pts[i]);
    } catch (const DesignError& e) {
      // the controller's design failed: name the scenario's key, not the function
      if (sc.file.empty()) throw;
      throw scenario_design_error(sc, e);
    }
    if (!pts[i].skipped.empty()) continue;
    if (!pts[i].stable) rep.stable = false;
    if (rep.worst < 0 || pts[i].spectral_radius > pts[static_cast<std::size_t>(rep.worst)].spectral_radius)
      rep.worst = static_cast<int>(i);
  }
  // a scenario that clamps the arm: its loop with the links held
  if (has_clamp(sc) && sc.controller.form == ControllerParams::Form::discrete) {
    LoopGuardPoint p;
    clamped_point(sc, opt, p);
    if (p.skipped.empty()) {
      if (!p.stable) rep.stable = false;
      if (rep.worst < 0 || p.spectral_radius > pts[static_cast<std::size_t>(rep.worst)].spectral_radius)
        rep.worst = static_cast<int>(pts.size());
    }
    pts.push_back(std::move(p));
  }
  rep.points = std::move(pts);
  rep.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rep.cpu_time_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  return rep;
}

LoopGuardReport require_stable_loop(const Scenario& sc, const LoopGuardOptions& opt) {
  LoopGuardReport rep = check_loop_guard(sc, opt);
  if (!rep.stable) throw UnstableLoopError(rep.message());
  return rep;
}

std::string LoopGuardReport::message() const {
  if (stable || worst < 0) return "";
  const LoopGuardPoint& p = points[static_cast<std::size_t>(worst)];
  const Mode& w = p.worst;
  const double hz = w.natural_frequency / (2.0 * M_PI);
  std::string s = scenario + ": ";
  if (p.sampled)
    s += "the sampled closed loop is unstable: spectral radius " + num(p.spectral_radius) + " >= 1 at " + p.where;
  else
    s += "the continuous-time closed loop is unstable: max Re s = " + num(p.spectral_radius) + " 1/s >= 0 at " + p.where;
  s += " (q = " + vec(p.q) + " rad).\n";
  s += "  The growing mode belongs to " +
       (p.joint > 0 ? "joint " + std::to_string(p.joint) : std::string("the controller state")) + " (dominant state " +
       w.dominant_state + "): " + num(w.natural_frequency, 4) + " rad/s (" + num(hz, 4) + " Hz), ";
  if (p.sampled) s += "|z| = " + num(w.magnitude) + ", ";
  s += "damping ratio " + num(w.damping_ratio, 3) + ".\n";
  // where else it is unstable
  std::string bad;
  int n_bad = 0, n_done = 0;
  for (const LoopGuardPoint& q : points) {
    if (!q.skipped.empty()) continue;
    ++n_done;
    if (q.stable) continue;
    ++n_bad;
    if (n_bad <= 4) bad += (bad.empty() ? "" : "; ") + q.where;
  }
  s += "  Unstable at " + std::to_string(n_bad) + " of " + std::to_string(n_done) + " operating points checked (" + bad +
       (n_bad > 4 ? "; ..." : "") + ").\n";
  if (p.clamped)
    s += "  With the links held, the torque loop of eq. (31) can be unstable wherever M_ii < B_i "
         "(docs/controllers.md, \"Torque loops\"): use controller.torque_loop: passive.\n";
  s += "  Fixes: design gains for this robot and T with `psmc tune`; a smaller sample period (controller.T, now " +
       num(T * 1e3, 4) + " ms); lower gains (controller.K_P, K_D, D_a). `psmc analyze` lists every mode "
       "(docs/stability.md). Pass --allow-unstable to run it anyway.";
  return s;
}

}  // namespace psmc
