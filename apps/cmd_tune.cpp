// psmc tune [--urdf F --actuators F | SCENARIO] [--T s] [--out FILE.yaml] [--poses N] [-j N]: designs
// K_P, K_D, D_a and λ per joint for a robot at sample period T (docs/gain_design.md), prints the
// gains, the worst spectral radius over the poses, the margins and the damping, and writes them
// as a scenario's `controller:` block with --out.
#include <chrono>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/controller_params.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"

namespace psmc::cli {

void add_tune_command(CLI::App& app) {
  struct Opts {
    RobotOptions robot;
    std::string scenario, out;
    std::vector<std::string> sets;
    double T = 0.0;
    int poses = 64;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "tune", "design K_P, K_D, D_a, lambda per joint so that the sampled loop is stable with margin (docs/gain_design.md)");
  sub->add_option("scenario", o->scenario,
                  "design for a scenario's robot, integrator, T, initial pose and reference poses (instead of --urdf/--actuators)");
  o->robot.add_to(*sub);
  sub->add_option("--set", o->sets, "override a scenario key before validation: dotted.key=YAML value (repeatable)");
  sub->add_option("--T", o->T, "sample period [s] (default: the scenario's, else 0.001)")->check(CLI::PositiveNumber);
  sub->add_option("--out", o->out, "write the gains as a scenario `controller:` block (YAML)");
  sub->add_option("--poses", o->poses, "poses spread over the joint ranges (default 64)")->check(CLI::Range(1, 100000));
  sub->add_option("-j,--threads", o->threads, "threads of the design's searches and checks (default: one per core; "
                                               "the gains do not depend on it)")
      ->check(CLI::Range(1, 1024));
  sub->callback([o]() {
    const auto t0 = std::chrono::steady_clock::now();
    if (!o->scenario.empty() && !o->robot.urdf.empty())
      throw InputError("", "--urdf", "give either a scenario or --urdf/--actuators (the scenario names its robot)");
    if (o->scenario.empty() && !o->sets.empty()) throw InputError("", "--set", "only with a scenario");
    GainDesignOptions opt;
    opt.poses = o->poses;
    opt.threads = o->threads;
    Model model;
    double T = o->T > 0 ? o->T : 1e-3;
    if (!o->scenario.empty()) {
      // the scenario's robot, poses and sampling; its gains are set here so that loading it does
      // not run the design a first time (they are replaced by the designed ones)
      std::vector<std::string> sets = o->sets;
      for (const char* key : {"K_P", "K_D", "D_a", "lambda"}) sets.push_back(std::string("controller.") + key + "=1");
      const Scenario sc = io::load_scenario(o->scenario, sets);
      model = sc.model;
      if (!(o->T > 0)) T = sc.controller.T;
      if (sc.sim.plant.integrator.method == Integrator::rk4) opt.integrator = sc.sim.plant.integrator;
      opt.extra_poses.push_back(sc.x0.head(model.k));
      Reference r(model.k);
      const long N = std::max(1L, std::lround(sc.sim.duration / T));
      for (long j = 0; j <= 16; ++j) {
        sc.reference.at_sample(N * j / 16, T, r);
        if (r.q_d.allFinite()) opt.extra_poses.push_back(r.q_d);
      }
    } else {
      model = o->robot.load();
    }
    const GainDesign d = design_gains(model, T, opt);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s: %d joints, T = %g ms, %zu poses, designed in %.2f s (docs/gain_design.md)\n", model.name.c_str(),
                model.k, T * 1e3, d.poses.size(), seconds);
    std::printf("%-5s %-22s %11s %11s %11s %10s %10s %11s %7s\n", "joint", "name", "K_P", "K_D", "D_a", "lambda",
                "omega", "M_ii", "zeta");
    for (int i = 0; i < model.k; ++i) {
      const JointGainDesign& j = d.joints[static_cast<std::size_t>(i)];
      char m[48];
      std::snprintf(m, sizeof m, "%.3g..%.3g", j.M_min, j.M_max);
      std::printf("%-5d %-22s %11.5g %11.5g %11.5g %10.4g %10.4g %11s %7.3f\n", i + 1,
                  model.links[static_cast<std::size_t>(i)].joint_name.c_str(), j.K_P, j.K_D, j.D_a, j.lambda, j.omega, m,
                  j.damping);
    }
    std::printf("worst spectral radius over the poses: %.6f (all gains x%g: %.6f, x%g: %.6f)\n", d.spectral_radius,
                opt.margin, d.spectral_radius_high, 1.0 / opt.margin, d.spectral_radius_low);
    std::printf("dominant-mode damping: min zeta %.3f (target >= %g)\n", d.min_damping, opt.min_damping);
    for (const std::string& line : d.account) std::printf("  %s\n", line.c_str());
    if (!d.ok)
      throw DesignError("the gain design for " + model.name + " missed its targets (see above); try a smaller --T");
    if (!o->out.empty()) {
      char head[160];
      std::snprintf(head, sizeof head, "worst spectral radius %.6f over %zu poses (x%g: %.6f, x%g: %.6f), min zeta %.3f",
                    d.spectral_radius, d.poses.size(), opt.margin, d.spectral_radius_high, 1.0 / opt.margin,
                    d.spectral_radius_low, d.min_damping);
      io::write_text_atomically(
          o->out, io::controller_params_yaml(d.params, {"psmc tune: gains for " + model.name + " (" + model.source +
                                                            "), docs/gain_design.md",
                                                        head}));
      std::printf("wrote %s\n", o->out.c_str());
    }
  });
}

}  // namespace psmc::cli
