// The compiled kernels (psmc codegen, src/dynamics/compiled/; docs/dynamics.md "Compiled kernels")
// against the generic algorithms (Data::generic_kernels) and against the generator itself: the
// committed files are what the generator writes today, every shipped robot finds its kernels, a
// model of another structure does not, and the results agree on the shipped robots and on
// perturbed copies of them (the values are read at run time, only the structure is compiled in).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "psmc/dynamics/codegen.hpp"
#include "psmc/dynamics/compiled_kernels.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "dynamics_test_util.hpp"
#include "psmc/io/robot_files.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"

namespace {

// the robots of models/ with generated kernels in src/dynamics/compiled/ (symbol = file name)
const char* const kGenerated[] = {"compact4", "sea6", "sea7"};

psmc::Model shipped(const std::string& name) {
  const std::string dir = std::string(PSMC_SOURCE_DIR) + "/models/";
  return psmc::io::load_robot(dir + name + ".urdf", dir + name + ".yaml");
}

using psmc::test::rel_err;  // ‖a − b‖∞ / ‖b‖∞ (b is the reference)

// Every compiled result at `states` random states vs the generic path; returns the worst relative difference.
double compare_with_generic(const psmc::Model& model, int states, std::uint64_t seed) {
  const int k = model.k;
  psmc::Data fast(model), slow(model);
  slow.generic_kernels = true;
  EXPECT_NE(fast.compiled, nullptr) << model.name;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uq(-M_PI, M_PI), u(-3.0, 3.0);
  double worst = 0.0;
  for (int s = 0; s < states; ++s) {
    Eigen::VectorXd q(k), dq(k), tau(k);
    for (int i = 0; i < k; ++i) q[i] = uq(rng), dq[i] = u(rng), tau[i] = 10.0 * u(rng);
    const auto check = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what) {
      const double e = rel_err(a, b);
      EXPECT_LE(e, psmc::tol::compiled_vs_generic) << what << " " << model.name << " state " << s;
      worst = std::max(worst, e);
    };
    check(psmc::forward_dynamics(model, fast, q, dq, tau), psmc::forward_dynamics_crba(model, slow, q, dq, tau), "q''");
    check(psmc::crba(model, fast, q), psmc::crba(model, slow, q), "M");
    check(psmc::gravity(model, fast, q), psmc::gravity(model, slow, q), "g");
    psmc::gravity_jacobian_at_last(model, fast);
    psmc::gravity_jacobian_at_last(model, slow);
    check(fast.dgdq, slow.dgdq, "dg/dq");
    // the *_at_last forms read the angles of the last call: M at q after g at q
    check(psmc::crba_at_last(model, fast), psmc::crba(model, slow, q), "M at last");
  }
  return worst;
}

// The model with every non-zero link value scaled by a factor in [0.7, 1.3] (same structure)
psmc::Model perturbed(psmc::Model model, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> f(0.7, 1.3);
  for (psmc::Link& L : model.links) {
    L.mass *= f(rng);
    for (int c = 0; c < 3; ++c) L.com[c] *= f(rng), L.p0[c] *= f(rng);
    const double a = f(rng);
    L.inertia *= a;  // stays positive definite
  }
  return model;
}

}  // namespace

TEST(CompiledKernels, CommittedFilesAreTheGeneratorsOutput) {
  // a generated file edited by hand, or a generator changed without regenerating, fails here:
  // regenerate with `psmc codegen --urdf models/R.urdf --actuators models/R.yaml --symbol R --out src/dynamics/compiled/R.inc`
  for (const char* name : kGenerated) {
    std::ifstream in(std::string(PSMC_SOURCE_DIR) + "/src/dynamics/compiled/" + name + ".inc");
    ASSERT_TRUE(in) << name;
    std::stringstream text;
    text << in.rdbuf();
    const psmc::GeneratedKernels gen = psmc::generate_kernels(shipped(name), name);
    EXPECT_TRUE(text.str() == gen.source) << "src/dynamics/compiled/" << name << ".inc is not what psmc codegen writes";
    EXPECT_GT(gen.ops.forward_dynamics, 0);
  }
}

TEST(CompiledKernels, ShippedRobotsFindTheirKernelsAndOthersDoNot) {
  ASSERT_EQ(psmc::compiled_kernel_table().size(), std::size(kGenerated));
  for (const char* name : kGenerated) {
    const psmc::Model model = shipped(name);
    const psmc::Data data(model);
    ASSERT_NE(data.compiled, nullptr) << name;
    EXPECT_STREQ(data.compiled->robot, name);
    EXPECT_EQ(data.compiled->k, model.k);
    EXPECT_EQ(static_cast<int>(data.compiled_P.size()), data.compiled->derived);
  }
  // another structure: a centre of mass off the axis where compact4 has none, a tilted axis
  psmc::Model off = shipped("compact4");
  off.links[1].com.x() = 0.01;
  EXPECT_EQ(psmc::Data(off).compiled, nullptr);
  EXPECT_EQ(psmc::find_compiled_kernels(off), nullptr);
  psmc::Model tilted = shipped("compact4");
  tilted.links[2].axis = Eigen::Vector3d(0.0, 0.6, 0.8);
  EXPECT_EQ(psmc::find_compiled_kernels(tilted), nullptr);
  EXPECT_NE(psmc::compiled_kernels_unsupported(tilted).find(tilted.links[2].joint_name), std::string::npos);
  // the generator refuses it, naming the joint
  try {
    psmc::generate_kernels(tilted, "tilted");
    ADD_FAILURE() << "generate_kernels accepted a general axis";
  } catch (const psmc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(tilted.links[2].joint_name), std::string::npos) << e.what();
  }
}

TEST(CompiledKernels, AgreeWithTheGenericAlgorithms) {
  for (const char* name : kGenerated) {
    const double worst = compare_with_generic(shipped(name), 300, 3);
    std::printf("%s: compiled vs generic, max relative difference %.3e\n", name, worst);
  }
}

TEST(CompiledKernels, PerturbedValuesOfTheSameStructureAgreeToo) {
  // the kernels fold the structure only: Monte Carlo draws of a robot keep them, with their own values
  for (const char* name : kGenerated)
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const psmc::Model model = perturbed(shipped(name), seed);
      ASSERT_EQ(psmc::kernel_structure(model), psmc::kernel_structure(shipped(name)));
      compare_with_generic(model, 50, seed);
    }
}

TEST(CompiledKernels, TheGeneratorIsRightOnChainsOfEveryStructure) {
  // the generator's graph evaluated (evaluate_generated) against the generic algorithms on random
  // chains it has no compiled file for: axes ±x/±y/±z (negative ones too), rotated joint frames
  // or R0 = I, joints at their parent's origin, centres of mass on the axis, diagonal inertias
  // and values of exactly ±1 among the others, k = 1..8
  double worst = 0.0;
  int negative = 0;
  for (int k = 1; k <= 8; ++k)
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      psmc::Model model = psmc::test::random_chain_unchecked(k, 500 * seed + static_cast<std::uint64_t>(k));
      std::mt19937_64 rng(seed * 7 + static_cast<std::uint64_t>(k));
      for (psmc::Link& L : model.links) {
        const auto pick = rng() % 6;
        L.axis = Eigen::Vector3d::Unit(static_cast<Eigen::Index>(pick % 3)) * (pick < 3 ? 1.0 : -1.0);
        negative += pick >= 3;
        if (rng() % 2) L.R0.setIdentity();
        if (rng() % 3 == 0) L.p0.setZero();
        if (rng() % 3 == 0) L.com.head<2>().setZero();
        if (rng() % 2) L.inertia = Eigen::Matrix3d(L.inertia.diagonal().asDiagonal());
        if (rng() % 4 == 0) L.mass = 1.0;
        if (rng() % 4 == 0) L.p0.z() = -1.0;
      }
      ASSERT_EQ(psmc::compiled_kernels_unsupported(model), "");
      psmc::Data slow(model);
      slow.generic_kernels = true;
      std::uniform_real_distribution<double> uq(-M_PI, M_PI), u(-3.0, 3.0);
      for (int st = 0; st < 10; ++st) {
        Eigen::VectorXd q(k), dq(k), tau(k);
        for (int i = 0; i < k; ++i) q[i] = uq(rng), dq[i] = u(rng), tau[i] = 10.0 * u(rng);
        const psmc::KernelValues v = psmc::evaluate_generated(model, q, dq, tau);
        const auto check = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what,
                               double tol = psmc::tol::compiled_vs_generic) {
          const double e = rel_err(a, b);
          EXPECT_LE(e, tol) << what << " k = " << k << " seed " << seed;
          worst = std::max(worst, e);
        };
        check(v.ddq, psmc::forward_dynamics_crba(model, slow, q, dq, tau), "q''", psmc::tol::compiled_vs_generic_solve);
        check(v.M, slow.M, "M");
        psmc::gravity_and_jacobian(model, slow, q);
        check(v.g, slow.g, "g");
        check(v.dgdq, slow.dgdq, "dg/dq");
      }
    }
  EXPECT_GT(negative, 20);
  std::printf("generator on random chains: max relative difference %.3e\n", worst);
}

TEST(CompiledKernels, FlexibleJointPlantAndQbarAgreeWithTheGenericPath) {
  // the plant's right-hand side and the q̄ solve (eq. 7–9) on both paths
  const psmc::Model model = shipped("compact4");
  const int k = model.k;
  psmc::Data fast(model), slow(model);
  slow.generic_kernels = true;
  EXPECT_LE(psmc::test::worst_derivative_difference(model, fast, slow, 100, 9), psmc::tol::compiled_vs_generic);
  psmc::QbarData qf(model), qs(model);
  qs.dyn.generic_kernels = true;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int s = 0; s < 100; ++s) {
    Eigen::VectorXd theta(k), dtheta(k);
    for (int i = 0; i < k; ++i) theta[i] = u(rng), dtheta[i] = u(rng);
    psmc::reset_qbar(qf, theta);
    psmc::reset_qbar(qs, theta);
    ASSERT_TRUE(psmc::solve_qbar(model, qf, theta, dtheta));
    ASSERT_TRUE(psmc::solve_qbar(model, qs, theta, dtheta));
    EXPECT_LE(rel_err(qf.qbar, qs.qbar), psmc::tol::compiled_vs_generic) << "state " << s;
    EXPECT_LE(rel_err(qf.dqbar, qs.dqbar), psmc::tol::compiled_vs_generic) << "state " << s;
    const Eigen::MatrixXd L_fast = psmc::factor_mass_at_qbar(model, qf).L().triangularView<Eigen::Lower>();
    const Eigen::MatrixXd L_slow = psmc::factor_mass_at_qbar(model, qs).L().triangularView<Eigen::Lower>();
    EXPECT_LE(rel_err(L_fast, L_slow), psmc::tol::compiled_vs_generic) << "state " << s;
  }
}

TEST(CompiledKernels, NonFiniteInputsStayNonFinite) {
  // folding x·0 away must not hide a NaN state from the plant's divergence check
  const psmc::Model model = shipped("compact4");
  const int k = model.k;
  psmc::Data data(model);
  ASSERT_NE(data.compiled, nullptr);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(k);
  for (int i = 0; i < k; ++i)
    for (int which = 0; which < 3; ++which) {
      Eigen::VectorXd q = zero, dq = zero, tau = zero;
      (which == 0 ? q : which == 1 ? dq : tau)[i] = std::nan("");
      EXPECT_FALSE(psmc::forward_dynamics(model, data, q, dq, tau).allFinite()) << "joint " << i << " input " << which;
      if (which == 0) {
        EXPECT_FALSE(psmc::gravity(model, data, q).allFinite()) << "joint " << i;
      }
    }
}
