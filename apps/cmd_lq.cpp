// psmc lq: the LQ design of the torque loop (docs/method.md §5, eq. 29–30) as JSON.
#include <cmath>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "psmc/control/lq_design.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/json.hpp"

namespace psmc::cli {

void add_lq_command(CLI::App& app) {
  struct Opts {
    RobotOptions robot;
    double mu = 1.0, r = 1.0;
    std::string q_weights;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("lq", "design the feedback-linearising LQ torque loop and print gains as JSON");
  o->robot.add_to(*sub);
  sub->add_option("--mu", o->mu, "prescribed degree of stability mu [1/s] (default 1)");
  sub->add_option("--q-weights", o->q_weights, "Q = diag(a I, b I, c I) as a,b,c (default 1000,100,10)");
  sub->add_option("--r", o->r, "R = r I (default 1)");
  sub->callback([o]() {
    const Model model = o->robot.load();
    LqWeights w;
    w.mu = o->mu;
    w.r = o->r;
    if (!o->q_weights.empty()) {
      const Eigen::VectorXd q = parse_vector(o->q_weights, 3, "--q-weights", false);
      w.q_phi = q[0];
      w.q_dphi = q[1];
      w.q_tauI = q[2];
    }
    if (!std::isfinite(w.mu)) throw InputError("", "--mu", "expected a finite number");
    if (!std::isfinite(w.r)) throw InputError("", "--r", "expected a finite number");
    LqDesign d;
    try {
      d = design_lq(model.K_t, model.D_t, model.B, w);
    } catch (const LqDesignError& e) {
      // name the option the user typed, not the library function (docs/errors.md, section 6)
      const std::string option = e.weight == LqWeight::mu  ? "--mu"
                                 : e.weight == LqWeight::r ? "--r"
                                 : e.weight == LqWeight::q ? "--q-weights"
                                                           : "--mu/--q-weights/--r";
      throw DesignError(option + ": " + e.text);
    }
    io::JsonWriter j(std::cout);
    j.begin_object();
    j.field("K_phi", d.K_phi).field("K_dphi", d.K_dphi).field("K_tauI", d.K_tauI);
    j.key("eigenvalues").begin_array();
    for (Eigen::Index i = 0; i < d.eigenvalues.size(); ++i) {
      j.value(Eigen::VectorXd(Eigen::Vector2d(d.eigenvalues[i].real(), d.eigenvalues[i].imag())));
    }
    j.end_array();
    j.field("residual", d.residual).field("scaled_residual", d.scaled_residual).field("newton_steps", d.newton_steps);
    j.field("mu", d.mu).field("max_off_diagonal", d.max_off_diagonal);
    j.end_object();
  });
}

}  // namespace psmc::cli
