#pragma once
// The two integrators of the simulator, generic in the right-hand side
// f(t, y, dy) (y, dy: Eigen vectors of the same size). Both advance over one sample interval
// [t0, t0 + T] exactly, so the zero-order hold on τ_m switches only at interval ends.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>

#include "psmc/fwd.hpp"

namespace psmc::detail {

using ConstVec = psmc::VecRef;
using MutVec = psmc::VecMut;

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
/// Boost.Odeint is used in src/sim/integrators.cpp only, so this header does not need Boost.
struct Dopri5 {
  /// The right-hand side f(t, y, dy).
  using Rhs = std::function<void(double t, const ConstVec& y, MutVec dy)>;
  double abs_tol = 1e-11, rel_tol = 1e-11;
  double dt = 1e-4;    ///< current step size [s]
  long steps = 0;      ///< accepted steps
  long rejected = 0;   ///< rejected steps
  void interval(const Rhs& f, double t0, double T, Eigen::VectorXd& y);
};

}  // namespace psmc::detail
