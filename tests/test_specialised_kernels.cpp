// The specialised dynamics kernels (k fixed at compile time for 2–8 joints; sin/cos of
// coordinate-axis joints from 1/32-rad cell centres, docs/hardening.md "instructions per sample")
// against the generic code path (Data::generic_kernels = true: the k = 0 loops and
// std::sin/std::cos) as the oracle, on compact4 and on random chains (tests/random_chain.hpp)
// with coordinate axes mixed in.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/equivalent_position.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"
#include "dynamics_test_util.hpp"
#include "random_chain.hpp"
#include "tolerances.hpp"

namespace {

// ‖a − b‖∞ / max(‖b‖∞, 1e-300) (b is the reference)
double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-300);
}

// A random chain whose joints are mostly about ±x/±y/±z with R0 = I, some at their parent's
// origin (as KdlDynamics.RandomChainsWithCoordinateAxes); not validated: the rigid-body
// algorithms do not need the uniqueness bound of q̄.
psmc::Model coordinate_chain(int k, std::uint64_t seed) {
  psmc::Model model = psmc::test::random_chain_unchecked(k, 1000 * seed + static_cast<std::uint64_t>(k));
  std::mt19937_64 rng(seed * 13 + static_cast<std::uint64_t>(k));
  for (auto& L : model.links) {
    if (rng() % 3 == 0) L.p0.setZero();
    const auto pick = rng() % 8;
    if (pick >= 6) continue;  // a general joint
    L.R0.setIdentity();
    L.axis = Eigen::Vector3d::Unit(static_cast<Eigen::Index>(pick % 3)) * (pick < 3 ? 1.0 : -1.0);
  }
  return model;
}

// Every kernel at `states` random states: the specialised path vs the generic one; returns the
// largest relative difference.
double compare_paths(const psmc::Model& model, int states, std::uint64_t seed, double q_range = M_PI) {
  const int k = model.k;
  psmc::Data fast(model), slow(model);
  slow.generic_kernels = true;
  // the fixed-size kernels themselves (compact4's compiled ones: test_compiled_kernels.cpp)
  fast.compiled = nullptr;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uq(-q_range, q_range), u(-3.0, 3.0);
  double worst = 0.0;
  for (int s = 0; s < states; ++s) {
    Eigen::VectorXd q(k), dq(k), ddq(k), tau(k);
    for (int i = 0; i < k; ++i) q[i] = uq(rng), dq[i] = u(rng), ddq[i] = u(rng), tau[i] = 10.0 * u(rng);
    const auto check = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what) {
      const double e = rel_err(a, b);
      EXPECT_LE(e, psmc::tol::specialised_vs_generic) << what << " k = " << k << " state " << s;
      worst = std::max(worst, e);
    };
    check(psmc::rnea(model, fast, q, dq, ddq), psmc::rnea(model, slow, q, dq, ddq), "rnea");
    check(psmc::rnea(model, fast, q, dq, ddq, false), psmc::rnea(model, slow, q, dq, ddq, false), "rnea (no g)");
    check(psmc::nonlinear_effects(model, fast, q, dq), psmc::nonlinear_effects(model, slow, q, dq), "nle");
    check(psmc::crba(model, fast, q), psmc::crba(model, slow, q), "crba");
    check(psmc::forward_dynamics_crba(model, fast, q, dq, tau), psmc::forward_dynamics_crba(model, slow, q, dq, tau),
          "forward dynamics");
    check(fast.M, slow.M, "M of the forward dynamics");
    psmc::gravity_and_jacobian(model, fast, q);
    psmc::gravity_and_jacobian(model, slow, q);
    check(fast.g, slow.g, "g");
    check(fast.dgdq, slow.dgdq, "dg/dq");
    // the joint rotations themselves
    for (int i = 0; i < k; ++i) {
      const double e = (fast.R[i] - slow.R[i]).cwiseAbs().maxCoeff();
      EXPECT_LE(e, psmc::tol::sincos_cells) << "R " << i << " k = " << k;
    }
  }
  return worst;
}

TEST(SpecialisedKernels, Compact4AgreesWithTheGenericPath) {
  const psmc::Model model = psmc::io::load_default_robot();
  // compact4: every joint about a coordinate axis, R0 = I (the sin/cos cells are used everywhere)
  const psmc::Data data(model);
  for (int i = 0; i < model.k; ++i) EXPECT_GE(data.coord_axis[i], 0) << i;
  const double worst = compare_paths(model, 500, 7);
  std::printf("compact4: specialised vs generic, max relative difference %.3e\n", worst);
  // and beyond ±π: a multi-turn angle is reduced the same way
  compare_paths(model, 100, 8, 200.0);
}

TEST(SpecialisedKernels, RandomChainsAgreeWithTheGenericPath) {
  // k = 2..8 take the fixed-size kernels, 1 and 9..12 the generic loops on both sides (also
  // the dispatch's default); general joints and coordinate joints mixed
  double worst = 0.0;
  int coord = 0, general = 0;
  for (int k = 1; k <= 12; ++k)
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const psmc::Model model = coordinate_chain(k, seed);
      const psmc::Data d(model);
      for (int i = 0; i < k; ++i) (d.coord_axis[i] >= 0 ? coord : general)++;
      worst = std::max(worst, compare_paths(model, 20, seed * 31 + static_cast<std::uint64_t>(k)));
      // the unmodified random chain: general axes only
      const psmc::Model plain = psmc::test::random_chain_unchecked(k, seed + 77);
      worst = std::max(worst, compare_paths(plain, 10, seed * 37 + static_cast<std::uint64_t>(k)));
    }
  EXPECT_GT(coord, 50);
  EXPECT_GT(general, 20);
  std::printf("random chains: specialised vs generic, max relative difference %.3e (%d coordinate, %d general joints)\n",
              worst, coord, general);
}

TEST(SpecialisedKernels, CellSinCosWithinTwoUlpOfTheLibrary) {
  // one ±z joint: cos_q, sin_q after the kinematics are those of the cell path; compared with
  // std::cos, std::sin of the same angle, including angles at and around cell boundaries (j/32 ±
  // 1/64), zero, tiny and large angles, and non-finite ones
  psmc::Model model = psmc::io::load_default_robot();
  psmc::Data data(model);
  std::vector<double> angles = {0.0, -0.0, 1e-300, -1e-20, 1.0 / 64.0, -1.0 / 64.0, 3.0 / 64.0, M_PI, -M_PI,
                                M_PI / 2, 1e3, -1e4 + 0.3, 1e11, 0x1p40, 0x1p40 - 1.0};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-7.0, 7.0), du(-1.0 / 64.0, 1.0 / 64.0);
  for (int n = 0; n < 20000; ++n) angles.push_back(n % 2 ? u(rng) : std::round(u(rng) * 32.0) / 32.0 + du(rng));
  const int j = 2;  // compact4's upper-arm rotation, about +z
  ASSERT_EQ(data.coord_axis[j], 2);
  double worst = 0.0;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.k);
  for (double a : angles) {
    q[j] = a;
    psmc::crba(model, data, q);
    const double ec = std::abs(data.cos_q[j] - std::cos(a)), es = std::abs(data.sin_q[j] - std::sin(a));
    EXPECT_LE(std::max(ec, es), psmc::tol::sincos_cells) << "a = " << a;
    worst = std::max({worst, ec, es});
  }
  std::printf("cell sin/cos vs std: max abs difference %.3e over %zu angles\n", worst, angles.size());
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (double a : {std::numeric_limits<double>::quiet_NaN(), inf, -inf}) {
    q[j] = a;
    psmc::crba(model, data, q);
    EXPECT_TRUE(std::isnan(data.cos_q[j]) && std::isnan(data.sin_q[j])) << a;
  }
}

TEST(SpecialisedKernels, ResultDependsOnTheAngleAloneNotOnTheHistory) {
  // the cell kept in Data is a cache: a Data that saw other angles before gives the same bits as
  // a fresh one (the q̄ solver's bit-for-bit reuse relies on it)
  const psmc::Model model = psmc::io::load_default_robot();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  psmc::Data used(model);
  for (int n = 0; n < 200; ++n) {
    Eigen::VectorXd q(model.k), dq(model.k);
    for (int i = 0; i < model.k; ++i) q[i] = u(rng), dq[i] = u(rng);
    psmc::nonlinear_effects(model, used, q, dq);  // some other angle first
    q.array() += 1e-4 * u(rng);
    psmc::Data fresh(model);
    const Eigen::VectorXd a = psmc::nonlinear_effects(model, used, q, dq);
    const Eigen::VectorXd b = psmc::nonlinear_effects(model, fresh, q, dq);
    ASSERT_TRUE(a == b) << "state " << n;
    ASSERT_TRUE(psmc::crba(model, used, q) == psmc::crba(model, fresh, q)) << "state " << n;
  }
}

TEST(SpecialisedKernels, FlexibleJointDerivativeAgreesWithTheGenericPath) {
  // the plant's right-hand side (what RK4 evaluates four times a sample), both paths; compact4's
  // fixed-size kernels themselves (its compiled ones: test_compiled_kernels.cpp)
  for (const psmc::Model& model : {psmc::io::load_default_robot(), coordinate_chain(6, 5)}) {
    psmc::Data fast(model), slow(model);
    fast.compiled = nullptr;
    slow.generic_kernels = true;
    EXPECT_LE(psmc::test::worst_derivative_difference(model, fast, slow, 100, 5), psmc::tol::specialised_vs_generic)
        << "k = " << model.k;
  }
}

}  // namespace
