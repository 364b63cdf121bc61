// The flexible-joint equations (3)–(5): the residuals of the computed accelerations.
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

namespace {

using psmc::test::rand_vec;
using psmc::test::rel_err;
using psmc::test::test_models;

TEST(Dynamics, FlexibleJointEquationsResiduals) {
  for (const psmc::Model& model : {psmc::io::load_default_robot(), psmc::test::random_chain(5, 31)}) {
    psmc::Data data(model), ref(model);
    const int k = model.k;
    std::mt19937_64 rng(23);
    for (int s = 0; s < 50; ++s) {
      psmc::FlexState x(k);
      x.q = rand_vec(rng, k, M_PI);
      x.theta = x.q + rand_vec(rng, k, 0.1);
      x.dq = rand_vec(rng, k, 2.0);
      x.dtheta = rand_vec(rng, k, 2.0);
      const Eigen::VectorXd tau_m = rand_vec(rng, k, 20.0), tau_ext = rand_vec(rng, k, 3.0);
      psmc::flexible_joint_accelerations(model, data, x.q, x.theta, x.dq, x.dtheta, tau_m, tau_ext);
      // eq. (5) written out here
      const Eigen::VectorXd tau_t = (model.K_t.array() * (x.theta - x.q).array() +
                                     model.D_t.array() * (x.dtheta - x.dq).array()).matrix();
      EXPECT_LE(rel_err(data.tau_t, tau_t, 1.0), psmc::tol::few_ulps);
      // eq. (3): M q̈ + c + g − τ_t − τ_ext = 0
      const Eigen::VectorXd r3 = psmc::rnea(model, ref, x.q, x.dq, data.ddq, true) - tau_t - tau_ext;
      EXPECT_LE(r3.cwiseAbs().maxCoeff(), psmc::tol::link_equation_residual * std::max(1.0, tau_t.cwiseAbs().maxCoeff())) << model.name;
      // eq. (4): B θ̈ + D_m θ̇ + τ_t − τ_m = 0
      const Eigen::VectorXd r4 = (model.B.array() * data.ddtheta.array() + model.D_m.array() * x.dtheta.array() +
                                  tau_t.array() - tau_m.array()).matrix();
      EXPECT_LE(r4.cwiseAbs().maxCoeff(), psmc::tol::motor_equation_residual * std::max(1.0, tau_m.cwiseAbs().maxCoeff())) << model.name;
      // the stacked derivative [q̇; θ̇; q̈; θ̈]
      Eigen::VectorXd xv(4 * k), dx(4 * k);
      xv << x.q, x.theta, x.dq, x.dtheta;
      psmc::flexible_joint_derivative(model, ref, xv, tau_m, tau_ext, dx);
      EXPECT_EQ((dx.segment(0, k) - x.dq).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_EQ((dx.segment(k, k) - x.dtheta).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_LE(rel_err(dx.segment(2 * k, k), data.ddq, 1.0), psmc::tol::flexible_joint_consistency);
      EXPECT_LE(rel_err(dx.segment(3 * k, k), data.ddtheta, 1.0), psmc::tol::flexible_joint_consistency);
    }
  }
}

}  // namespace
