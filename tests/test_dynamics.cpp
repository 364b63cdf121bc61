// The no-allocation guarantee of the dynamics' hot-path functions (RNEA, CRBA, g and ∂g/∂q,
// forward dynamics, the flexible-joint derivative, q̄), by Eigen's guard and the heap-call counter.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dynamics_test_util.hpp"
#include "psmc/dynamics/cholesky.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"
#include "support/allocation_counter.hpp"

namespace {

using psmc::test::rand_vec;
using psmc::test::rel_err;
using psmc::test::test_models;

// ---------------------------------------------------------------------------------------------
// No heap allocation in the hot path.
//
// Two guards. (1) Eigen's EIGEN_RUNTIME_NO_MALLOC switch: the tests link psmc_checked, the library
// compiled with that macro and without NDEBUG, so an Eigen allocation inside
// set_is_malloc_allowed(false) aborts. (2) A count of every heap call of the thread while the
// region is open (tests/support/allocation_counter.hpp), which also catches allocations that do
// not go through Eigen (std::vector, std::string, ...).

TEST(Dynamics, EigenNoMallocGuardIsActive) {
  // the Eigen guard must be able to fail in this binary
#if defined(EIGEN_RUNTIME_NO_MALLOC) && !defined(NDEBUG)
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(1000);
        v.setOnes();
        std::printf("%g\n", v.sum());
      },
      "heap allocation is forbidden");
#else
  GTEST_SKIP() << "Eigen's malloc guard is compiled out (NDEBUG or no EIGEN_RUNTIME_NO_MALLOC)";
#endif
}

TEST(Dynamics, AllocationCounterDetectsAllocations) {
  // the guard itself must be able to fail
  if (!psmc::test::heap_calls_counted()) GTEST_SKIP() << "malloc counting disabled in this build (sanitizer)";
  psmc::test::start_counting_heap_calls();
  Eigen::VectorXd v(1000);
  v.setOnes();
  const long n = psmc::test::stop_counting_heap_calls().allocations;
  EXPECT_GE(n, 1);
  EXPECT_EQ(v.sum(), 1000.0);
  // and allocations made inside the library (Data's constructor, compiled in src/)
  const psmc::Model model = psmc::io::load_default_robot();
  psmc::test::start_counting_heap_calls();
  {
    psmc::Data data(model);
    EXPECT_EQ(data.k, 4);
  }
  EXPECT_GE(psmc::test::stop_counting_heap_calls().allocations, 1);
}

TEST(Dynamics, HotPathDoesNotAllocate) {
  for (const psmc::Model& model : {psmc::io::load_default_robot(), psmc::test::random_chain(6, 53)}) {
    const int k = model.k;
    psmc::Data data(model);
    psmc::QbarData qd(model);
    std::mt19937_64 rng(59);
    const Eigen::VectorXd q = rand_vec(rng, k, 1.0), dq = rand_vec(rng, k, 1.0), ddq = rand_vec(rng, k, 1.0);
    const Eigen::VectorXd tau = rand_vec(rng, k, 5.0), tau_ext = Eigen::VectorXd::Zero(k);
    Eigen::VectorXd x(4 * k), dx(4 * k);
    x << q, q + rand_vec(rng, k, 0.05), dq, dq;
    Eigen::VectorXd theta = q, dtheta = dq;
    psmc::reset_qbar(qd, theta);
    // warm up once with allocation allowed
    psmc::rnea(model, data, q, dq, ddq, true);
    psmc::crba(model, data, q);
    psmc::gravity_and_jacobian(model, data, q);
    psmc::forward_dynamics(model, data, q, dq, tau);
    psmc::flexible_joint_derivative(model, data, x, tau, tau_ext, dx);
    psmc::solve_qbar(model, qd, theta, dtheta);
    double sink = 0.0;
    psmc::test::start_counting_heap_calls();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int n = 0; n < 10; ++n) {
      theta[0] += 1e-3;
      sink += psmc::rnea(model, data, q, dq, ddq, true)[0];
      sink += psmc::rnea(model, data, q, dq, ddq, false)[0];
      sink += psmc::nonlinear_effects(model, data, q, dq)[0];
      sink += psmc::crba(model, data, q)(0, 0);
      sink += psmc::gravity(model, data, q)[0];
      psmc::gravity_and_jacobian(model, data, q);
      sink += data.dgdq(0, 0);
      sink += psmc::forward_dynamics(model, data, q, dq, tau)[0];
      sink += psmc::forward_dynamics_crba(model, data, q, dq, tau)[0];
      sink += psmc::aba(model, data, q, dq, tau)[0];
      psmc::flexible_joint_derivative(model, data, x, tau, tau_ext, dx);
      sink += dx[0];
      psmc::solve_qbar(model, qd, theta, dtheta);
      sink += qd.qbar[0];
      // a cold start as well (more Newton iterations)
      psmc::reset_qbar(qd, theta);
      psmc::solve_qbar(model, qd, theta, dtheta);
      sink += qd.qbar[0];
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(psmc::test::stop_counting_heap_calls().total(), 0) << model.name << ": heap calls in the hot path";
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
