// Dormand–Prince 5(4) over one sample interval (docs/simulator.md), on Boost.Odeint.
#include "psmc/sim/integrators.hpp"

#include <boost/numeric/odeint.hpp>
#include <vector>

namespace psmc::detail {

void Dopri5::interval(const Rhs& f, double t0, double T, Eigen::VectorXd& y) {
  using State = std::vector<double>;
  using Stepper = boost::numeric::odeint::runge_kutta_dopri5<State>;
  using Controlled = boost::numeric::odeint::controlled_runge_kutta<Stepper>;
  Controlled stepper(boost::numeric::odeint::default_error_checker<double, Stepper::algebra_type,
                                                                   Stepper::operations_type>(abs_tol, rel_tol));
  State s(y.data(), y.data() + y.size());
  auto sys = [&f](const State& x, State& dx, double t) {
    const Eigen::Map<const Eigen::VectorXd> xm(x.data(), static_cast<Eigen::Index>(x.size()));
    Eigen::Map<Eigen::VectorXd> dxm(dx.data(), static_cast<Eigen::Index>(dx.size()));
    f(t, xm, dxm);
  };
  const double t1 = t0 + T;
  double t = t0;
  int guard = 0;
  while (t < t1) {
    // shorten the last step to land on t1
    const bool last = t + dt >= t1;
    double h = last ? t1 - t : dt;
    if (stepper.try_step(sys, s, t, h) == boost::numeric::odeint::success) {
      ++steps;
      if (last) t = t1;          // exactly the interval end
      else dt = h;               // suggested next step
    } else {
      ++rejected;
      dt = h;                    // reduced step, retry
      if (++guard > 100000) break;
    }
  }
  y = Eigen::Map<const Eigen::VectorXd>(s.data(), y.size());
}

}  // namespace psmc::detail
