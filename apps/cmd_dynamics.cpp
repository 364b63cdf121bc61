// psmc dynamics: M, c, g, ∂g/∂q at a state, and q̄ for a motor position.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/json.hpp"

namespace psmc::cli {

void add_dynamics_command(CLI::App& app) {
  struct Opts {
    RobotOptions robot;
    std::string q, dq, theta;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("dynamics", "print M(q), c(q,dq), g(q), dg/dq and (with --theta) qbar as JSON");
  o->robot.add_to(*sub);
  sub->add_option("--q", o->q, "link position q, comma-separated [rad]")->required();
  sub->add_option("--dq", o->dq, "link velocity dq, comma-separated [rad/s] (default 0)");
  sub->add_option("--theta", o->theta, "motor position theta: also solve qbar (eq. 7)");
  sub->callback([o]() {
    const Model model = o->robot.load();
    const int k = model.k;
    const Eigen::VectorXd q = parse_vector(o->q, k, "--q");
    const Eigen::VectorXd dq = o->dq.empty() ? Eigen::VectorXd::Zero(k) : parse_vector(o->dq, k, "--dq");
    Data data(model);
    // c = (c + g) − g
    const Eigen::VectorXd g = gravity(model, data, q);
    const Eigen::VectorXd c = nonlinear_effects(model, data, q, dq) - g;
    gravity_and_jacobian(model, data, q);
    crba(model, data, q);
    io::JsonWriter w(std::cout);
    w.begin_object();
    w.field("M", data.M).field("c", c).field("g", g).field("dgdq", data.dgdq);
    if (!o->theta.empty()) {
      const Eigen::VectorXd theta = parse_vector(o->theta, k, "--theta");
      QbarData qd(model);
      reset_qbar(qd, theta);
      const bool ok = solve_qbar(model, qd, theta, Eigen::VectorXd::Zero(k));
      w.field("qbar", qd.qbar).field("qbar_iterations", qd.iterations).field("qbar_residual", qd.residual_norm);
      w.field("qbar_converged", ok);
    }
    w.end_object();
  });
}

}  // namespace psmc::cli
