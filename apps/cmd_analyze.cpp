// psmc analyze SCENARIO.yaml [--urdf F --actuators F] [--set key=value ...] [--table] [--step H] [--all-modes]
// [--clamp [--clamp-stiffness K] [--clamp-damping Z]]: small-signal stability of the scenario's
// sampled loop (controller at T + zero-order hold) and of the same gains in continuous time,
// linearised about the initial state (docs/stability.md); --clamp adds the sampled loop with the
// links held, for each torque loop. JSON on stdout by default; --table prints a summary instead.
#include <algorithm>
#include <cstdio>
#include <functional>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "psmc/io/json.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/loop_guard.hpp"

namespace psmc::cli {

namespace {

constexpr std::size_t kLeastDamped = 3;  // modes listed under least_damped

void write_mode(io::JsonWriter& w, const Mode& m, bool sampled) {
  w.begin_object();
  if (sampled) {
    w.field("z_re", m.z.real()).field("z_im", m.z.imag()).field("abs_z", m.magnitude);
  }
  w.field("s_re", m.s.real()).field("s_im", m.s.imag());
  w.field("natural_frequency_rad_s", m.natural_frequency).field("damping_ratio", m.damping_ratio);
  w.field("dominant_state", m.dominant_state);
  w.end_object();
}

void write_loop(io::JsonWriter& w, const LoopLinearisation& l, bool sampled, std::size_t max_modes) {
  w.field("stable", l.stable).field("reset_residual", l.reset_residual);
  w.field("equilibrium_residual", l.equilibrium_residual);
  w.field("states", static_cast<int>(l.state_names.size()));
  w.key("decoupled").begin_array();
  for (const DecoupledState& d : l.decoupled)
    w.begin_object().field("state", d.name).field("eigenvalue", d.eigenvalue).end_object();
  w.end_array();
  w.key("modes").begin_array();
  for (std::size_t i = 0; i < l.modes.size() && i < max_modes; ++i) write_mode(w, l.modes[i], sampled);
  w.end_array();
  w.key("least_damped").begin_array();
  for (const Mode& m : least_damped(l.modes, kLeastDamped)) write_mode(w, m, sampled);
  w.end_array();
}

// The clamped mode: the sampled loop with the links held, per torque loop (Tomei has none).
struct ClampedResult {
  std::string torque_loop;
  SampledLoopReport report;
};

void write_clamped(io::JsonWriter& w, const JointClamp& c, int substeps, const std::vector<ClampedResult>& rs,
                   std::size_t max_modes) {
  w.key("clamped").begin_object();
  w.field("stiffness", c.stiffness).field("damping_ratio", c.damping_ratio).field("substeps", substeps);
  w.key("torque_loops").begin_array();
  for (const ClampedResult& r : rs) {
    w.begin_object().field("torque_loop", r.torque_loop).field("spectral_radius", r.report.spectral_radius);
    write_loop(w, r.report, true, max_modes);
    w.end_object();
  }
  w.end_array();
  w.end_object();
}

void print_json(const Scenario& sc, const StabilityReport& r, std::size_t max_modes,
                const std::function<void(io::JsonWriter&)>& extra) {
  io::JsonWriter w(std::cout);
  w.begin_object();
  w.field("scenario", sc.name).field("controller", r.controller).field("k", r.k);
  w.field("T", r.sampled.T).field("q_d", r.q_d).field("dq_d", r.dq_d);
  w.field("spectral_radius", r.sampled.spectral_radius);
  write_loop(w, r.sampled, true, max_modes);
  w.key("continuous").begin_object();
  w.field("available", r.continuous.available);
  if (r.continuous.available) {
    w.field("max_real_part", r.continuous.max_real_part);
    write_loop(w, r.continuous, false, max_modes);
  } else {
    w.field("reason", r.continuous.unavailable_reason);
  }
  w.end_object();
  w.key("notes").begin_array();
  for (const std::string& n : r.notes) w.value(n);
  w.end_array();
  if (extra) extra(w);
  w.end_object();
  std::cout << "\n";
}

void print_modes(const std::vector<Mode>& modes, bool sampled, std::size_t max_modes) {
  if (sampled)
    std::printf("  %-24s %9s %24s %11s %8s  %s\n", "z", "|z|", "s = ln(z)/T [1/s]", "w_n rad/s", "zeta", "dominant");
  else
    std::printf("  %-24s %9s %24s %11s %8s  %s\n", "", "", "s [1/s]", "w_n rad/s", "zeta", "dominant");
  for (std::size_t i = 0; i < modes.size() && i < max_modes; ++i) {
    const Mode& m = modes[i];
    char z[48] = "", s[48];
    if (sampled) std::snprintf(z, sizeof z, "%.6f%+.6fi", m.z.real(), m.z.imag());
    std::snprintf(s, sizeof s, "%.4g%+.4gi", m.s.real(), m.s.imag());
    std::printf("  %-24s %9s %24s %11.4g %8.4f  %s\n", z, sampled ? std::to_string(m.magnitude).c_str() : "", s,
                m.natural_frequency, m.damping_ratio, m.dominant_state.c_str());
  }
}

void print_table(const Scenario& sc, const StabilityReport& r, std::size_t max_modes) {
  std::printf("%s: %s, %d joints, T = %g ms, linearised about the initial state (fixed-point residual %.2g, %.2g at reset)\n",
              sc.name.c_str(), r.controller.c_str(), r.k, r.sampled.T * 1e3, r.sampled.equilibrium_residual,
              r.sampled.reset_residual);
  std::printf("sampled loop: spectral radius %.6f -> %s (%zu modes, %zu decoupled states)\n", r.sampled.spectral_radius,
              r.sampled.stable ? "stable" : "UNSTABLE", r.sampled.modes.size(), r.sampled.decoupled.size());
  print_modes(r.sampled.modes, true, max_modes);
  if (r.continuous.available) {
    std::printf("continuous-time loop: max Re s %.6g 1/s -> %s (%zu modes, %zu decoupled states)\n",
                r.continuous.max_real_part, r.continuous.stable ? "stable" : "UNSTABLE", r.continuous.modes.size(),
                r.continuous.decoupled.size());
    print_modes(r.continuous.modes, false, max_modes);
  } else {
    std::printf("continuous-time loop: not available (%s)\n", r.continuous.unavailable_reason.c_str());
  }
  for (const std::string& n : r.notes) std::printf("note: %s\n", n.c_str());
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  struct Opts {
    std::string scenario;
    RobotOptions robot;
    std::vector<std::string> sets;
    bool table = false;
    double step = 1e-6;
    std::size_t modes = 8;
    bool no_equilibrate = false;
    bool clamp = false;
    JointClamp joint_clamp;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "analyze", "linearise the sampled and the continuous-time closed loop of a scenario: spectral radius, modes");
  sub->add_option("scenario", o->scenario, "scenario file (see docs/scenarios.md)")->required();
  o->robot.add_to(*sub, "replaces the scenario's robot (its actuator overrides, gains and per-joint values still apply)");
  sub->add_option("--set", o->sets, "override a scenario key before validation: dotted.key=YAML value (repeatable)");
  sub->add_flag("--table", o->table, "print a table instead of JSON");
  sub->add_option("--step", o->step, "relative finite-difference step (default 1e-6)")->check(CLI::PositiveNumber);
  sub->add_flag("--no-equilibrate", o->no_equilibrate,
                "keep the controller state at its reset value instead of solving it for the fixed point");
  sub->add_option("--modes", o->modes, "number of modes listed, slowest first (default 8)");
  sub->add_flag("--clamp", o->clamp,
                "also linearise the sampled loop with every link joint held by a spring at the initial pose, "
                "for each torque loop (fl_lq, passive)");
  sub->add_option("--clamp-stiffness", o->joint_clamp.stiffness, "clamp stiffness K_c [N m/rad] (default 1e5; implies --clamp)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--clamp-damping", o->joint_clamp.damping_ratio,
                  "damping ratio of each joint's clamp mode (default 0.2; implies --clamp)")
      ->check(CLI::PositiveNumber);
  sub->callback([o, sub]() {
    io::ScenarioReadOptions read;
    read.urdf = o->robot.urdf;
    read.actuators = o->robot.actuators;
    const Scenario sc = io::load_scenario(o->scenario, o->sets, read);
    StabilityOptions opt;
    opt.step = o->step;
    opt.equilibrate = !o->no_equilibrate;
    const StabilityReport rep = analyze_scenario(sc, opt);
    // the clamped mode, per torque loop (the scenario's kind and gains)
    const bool clamp = o->clamp || sub->count("--clamp-stiffness") || sub->count("--clamp-damping");
    std::vector<ClampedResult> clamped;
    int substeps = 0;
    if (clamp) {
      using TL = ControllerParams::TorqueLoop;
      const bool cascade = sc.controller.kind != ControllerParams::Kind::tomei;
      for (auto [tl, name] : {std::pair{TL::fl_lq, "fl_lq"}, {TL::passive, "passive"}}) {
        if (!cascade && tl == TL::passive) continue;
        clamped.push_back({cascade ? name : "none (tomei)", analyze_scenario_clamped(sc, o->joint_clamp, tl, opt)});
      }
      substeps = clamped_substeps(sc.model, sc.x0.head(sc.model.k), sc.controller.T, o->joint_clamp,
                                  resolve_integrator(sc.model, sc.controller.T, sc.sim.plant.integrator).substeps);
    }
    if (o->table) {
      print_table(sc, rep, o->modes);
      for (const ClampedResult& c : clamped) {
        std::printf("clamped (K_c = %g N m/rad, zeta_c = %g, %d RK4 sub-steps), torque loop %s: spectral radius %.6f -> %s\n",
                    o->joint_clamp.stiffness, o->joint_clamp.damping_ratio, substeps, c.torque_loop.c_str(),
                    c.report.spectral_radius, c.report.stable ? "stable" : "UNSTABLE");
        print_modes(c.report.modes, true, std::min<std::size_t>(o->modes, 3));
      }
    } else {
      print_json(sc, rep, o->modes, [&](io::JsonWriter& w) {
        if (clamp) write_clamped(w, o->joint_clamp, substeps, clamped, o->modes);
      });
    }
  });
}

}  // namespace psmc::cli
