#pragma once
// The two integrators of the simulator, generic in the right-hand side
// f(t, y, dy) (y, dy: Eigen vectors of the same size). Both advance over one sample interval
// [t0, t0 + T] exactly, so the zero-order hold on τ_m switches only at interval ends.
#include <Eigen/Core>
#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <vector>

namespace psmc::detail {

using ConstVec = Eigen::Ref<const Eigen::VectorXd>;
using MutVec = Eigen::Ref<Eigen::VectorXd>;

/// Classical fourth-order Runge–Kutta with m equal sub-steps h = T/m; stage times from the
/// sub-step index (t0 + i h, + h/2, + h). Buffers preallocated by resize(); no allocation.
struct Rk4 {
  Eigen::VectorXd k1, k2, k3, k4, ytmp;  ///< [n] stage derivatives and stage state
  void resize(Eigen::Index n) {
    k1.setZero(n), k2.setZero(n), k3.setZero(n), k4.setZero(n), ytmp.setZero(n);
  }
  template <class F>
  void interval(F& f, double t0, double T, int m, Eigen::VectorXd& y) {
    const double h = T / m;
    for (int i = 0; i < m; ++i) {
      const double t = t0 + i * h;
      // y_{i+1} = y_i + h/6 (k1 + 2 k2 + 2 k3 + k4)
      f(t, y, k1);
      ytmp = y + (0.5 * h) * k1;
      f(t + 0.5 * h, ytmp, k2);
      ytmp = y + (0.5 * h) * k2;
      f(t + 0.5 * h, ytmp, k3);
      ytmp = y + h * k3;
      f(t + h, ytmp, k4);
      y += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
};

/// Error-controlled Dormand–Prince 5(4) (Boost.Odeint runge_kutta_dopri5 in a controlled
/// stepper) integrating each interval to its end exactly: the last step is shortened to
/// land on t0 + T and the FSAL derivative is recomputed at every interval start (τ_m jumps
/// there). The step size carries over between intervals. Allocates (the reference method).
struct Dopri5 {
  using State = std::vector<double>;
  using Stepper = boost::numeric::odeint::runge_kutta_dopri5<State>;
  using Controlled = boost::numeric::odeint::controlled_runge_kutta<Stepper>;
  double abs_tol = 1e-11, rel_tol = 1e-11;
  double dt = 1e-4;    ///< current step size [s]
  long steps = 0;      ///< accepted steps
  long rejected = 0;   ///< rejected steps
  template <class F>
  void interval(F& f, double t0, double T, Eigen::VectorXd& y) {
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
};

}  // namespace psmc::detail
