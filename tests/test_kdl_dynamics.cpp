// Cross-check of our rigid-body dynamics (forward kinematics, RNEA, CRBA, c(q, q̇), g(q))
// against an independent implementation: KDL 1.5.1 (ChainFkSolverPos_recursive, ChainDynParam,
// ChainIdSolver_RNE), on compact4 and on random chains (tests/random_chain.hpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <random>
#include <string>
#include <vector>

#include "kdl_chain.hpp"
#include "random_chain.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"
#include "tolerances.hpp"

namespace {

using psmc::test::from_kdl;
using psmc::test::kdl_chain_from_model;
using psmc::test::to_jnt;
using psmc::test::to_kdl;

/// ‖a − b‖∞ / max(‖b‖∞, floor) (b is the reference).
double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double floor = 1e-300) {
  const double scale = b.cwiseAbs().maxCoeff();
  return (a - b).cwiseAbs().maxCoeff() / std::max(scale, floor);
}

/// Compares our FK, M, c, g and RNEA with KDL at `states` random states of `model`;
/// returns the largest relative error of M, c, g, τ (in max_rel).
void compare_with_kdl(double& max_rel, const psmc::Model& model, int states, std::uint64_t seed) {
  const int k = model.k;
  const unsigned nj = static_cast<unsigned>(k);
  const KDL::Chain chain = kdl_chain_from_model(model);
  ASSERT_EQ(chain.getNrOfJoints(), nj);
  const KDL::Vector grav = to_kdl(model.gravity);
  KDL::ChainDynParam dyn(chain, grav);
  KDL::ChainIdSolver_RNE rne(chain, grav);
  KDL::ChainFkSolverPos_recursive fk(chain);
  const int offset = psmc::test::kdl_chain_has_base_offset(model) ? 1 : 0;

  psmc::Data data(model);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int s = 0; s < states; ++s) {
    const Eigen::VectorXd q = M_PI * Eigen::VectorXd::NullaryExpr(k, [&] { return u(rng); });
    const Eigen::VectorXd dq = 2.0 * Eigen::VectorXd::NullaryExpr(k, [&] { return u(rng); });
    const Eigen::VectorXd ddq = 5.0 * Eigen::VectorXd::NullaryExpr(k, [&] { return u(rng); });
    const KDL::JntArray kq = to_jnt(q), kdq = to_jnt(dq), kddq = to_jnt(ddq);
    SCOPED_TRACE("model " + model.name + ", state " + std::to_string(s));

    // Forward kinematics: KDL segment i's tip is body i's frame translated to joint i+1's origin.
    psmc::forward_kinematics(model, data, q);
    for (int i = 0; i < k; ++i) {
      KDL::Frame F;
      ASSERT_GE(fk.JntToCart(kq, F, i + offset + 1), 0);
      const Eigen::Vector3d p_next = i + 1 < k ? Eigen::Vector3d(model.links[i + 1].p0) : Eigen::Vector3d::Zero();
      const Eigen::Vector3d p_tip = data.p_w[i] + data.R_w[i] * p_next;
      EXPECT_LT((from_kdl(F.M) - data.R_w[i]).cwiseAbs().maxCoeff(), psmc::tol::kdl_frames) << "link " << i;
      EXPECT_LT((from_kdl(F.p) - p_tip).cwiseAbs().maxCoeff(), psmc::tol::kdl_frames) << "link " << i;
    }

    // Inertia matrix.
    KDL::JntSpaceInertiaMatrix H(nj);
    ASSERT_GE(dyn.JntToMass(kq, H), 0);
    const Eigen::MatrixXd M = psmc::crba(model, data, q);
    const double eM = rel_err(M, H.data);
    EXPECT_LE(eM, psmc::tol::kdl_rel) << "M ours\n" << M << "\nKDL\n" << H.data;

    // Gravity.
    KDL::JntArray kg(nj);
    ASSERT_GE(dyn.JntToGravity(kq, kg), 0);
    const Eigen::VectorXd g = psmc::gravity(model, data, q);
    const double eg = rel_err(g, kg.data);
    EXPECT_LE(eg, psmc::tol::kdl_rel) << "g ours " << g.transpose() << " KDL " << kg.data.transpose();

    // Coriolis/centrifugal: KDL's JntToCoriolis returns C(q, q̇) q̇ = c(q, q̇).
    KDL::JntArray kc(nj);
    ASSERT_GE(dyn.JntToCoriolis(kq, kdq, kc), 0);
    const Eigen::VectorXd c = psmc::nonlinear_effects(model, data, q, dq) - psmc::gravity(model, data, q);
    // our c is the difference of two RNEA results of size ‖g‖, so its round-off scales with ‖g‖
    // (c is exactly 0 for one joint): relative to ‖c‖∞ + ‖g‖∞
    const double ec = rel_err(c, kc.data, kc.data.cwiseAbs().maxCoeff() + kg.data.cwiseAbs().maxCoeff());
    EXPECT_LE(ec, psmc::tol::kdl_rel) << "c ours " << c.transpose() << " KDL " << kc.data.transpose();

    // Inverse dynamics with gravity and without external wrenches.
    KDL::JntArray ktau(nj);
    const KDL::Wrenches f_ext(chain.getNrOfSegments(), KDL::Wrench::Zero());
    ASSERT_GE(rne.CartToJnt(kq, kdq, kddq, f_ext, ktau), 0);
    const Eigen::VectorXd tau = psmc::rnea(model, data, q, dq, ddq, true);
    const double etau = rel_err(tau, ktau.data);
    EXPECT_LE(etau, psmc::tol::kdl_rel) << "tau ours " << tau.transpose() << " KDL " << ktau.data.transpose();

    // Inverse dynamics without gravity (our flag against a zero-gravity KDL solver).
    KDL::ChainIdSolver_RNE rne0(chain, KDL::Vector::Zero());
    ASSERT_GE(rne0.CartToJnt(kq, kdq, kddq, f_ext, ktau), 0);
    const Eigen::VectorXd tau0 = psmc::rnea(model, data, q, dq, ddq, false);
    const double etau0 = rel_err(tau0, ktau.data);
    EXPECT_LE(etau0, psmc::tol::kdl_rel);

    max_rel = std::max({max_rel, eM, eg, ec, etau, etau0});
  }
}

TEST(KdlDynamics, Compact4RandomStates) {
  const psmc::Model model = psmc::io::load_default_robot();
  double max_rel = 0.0;
  compare_with_kdl(max_rel, model, 200, 1234);
  std::printf("compact4: max relative error vs KDL %.3e\n", max_rel);
}

TEST(KdlDynamics, RandomChains) {
  // chains of 1 to 8 joints, a few seeds each
  double max_rel = 0.0;
  for (int k = 1; k <= 8; ++k)
    for (std::uint64_t seed = 1; seed <= 3; ++seed)
      compare_with_kdl(max_rel, psmc::test::random_chain(k, 100 * seed + static_cast<std::uint64_t>(k)), 20, seed);
  std::printf("random chains: max relative error vs KDL %.3e\n", max_rel);
}

TEST(KdlDynamics, RandomChainsWithCoordinateAxes) {
  // joints about ±x, ±y, ±z with no frame rotation (the usual URDF joint; axis_rotation writes
  // those out) mixed with general joints in one chain, some at their parent's origin
  double max_rel = 0.0;
  int special = 0, general = 0, zero_offset = 0;
  // from 2 joints: a single joint has no Coriolis term to compare (relative error 0/0)
  for (int k = 2; k <= 7; ++k)
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      psmc::Model model = psmc::test::random_chain(k, 1000 * seed + static_cast<std::uint64_t>(k));
      std::mt19937_64 rng(seed * 7 + static_cast<std::uint64_t>(k));
      for (auto& L : model.links) {
        // joints at their parent's origin (p0 = 0; the recursions skip the shift terms)
        if (rng() % 3 == 0) L.p0.setZero();
        const auto pick = rng() % 8;
        if (pick >= 6) continue;  // a general joint (random axis, R0)
        L.R0.setIdentity();
        L.axis = Eigen::Vector3d::Unit(static_cast<Eigen::Index>(pick % 3)) * (pick < 3 ? 1.0 : -1.0);
      }
      // the new axes change ∂g/∂q: stiffen until the uniqueness bound holds again
      for (bool ok = false; !ok;) try {
          psmc::require_valid_model(model, 64);
          ok = true;
        } catch (const psmc::ModelError&) {
          model.K_t *= 2.0;
        }
      for (const auto& L : model.links) {
        (L.R0 == Eigen::Matrix3d::Identity() && L.axis.cwiseAbs().maxCoeff() == 1.0 ? special : general)++;
        if (L.p0 == Eigen::Vector3d::Zero()) ++zero_offset;
      }
      compare_with_kdl(max_rel, model, 20, seed);
    }
  EXPECT_GT(special, 60);
  EXPECT_GT(general, 10);
  EXPECT_GT(zero_offset, 20);
  std::printf("coordinate-axis chains: %d such joints, %d general, %d with p0 = 0, max relative error vs KDL %.3e\n",
              special, general, zero_offset, max_rel);
}

TEST(KdlDynamics, RandomChainWithBaseOffsetUsesFixedSegment) {
  // the first joint off the base origin needs the leading fixed segment; check it is there
  psmc::Model model = psmc::test::random_chain(3, 77);
  model.links[0].p0 = Eigen::Vector3d(0.1, -0.2, 0.3);
  const KDL::Chain chain = kdl_chain_from_model(model);
  EXPECT_EQ(chain.getNrOfSegments(), 4u);
  EXPECT_EQ(chain.getNrOfJoints(), 3u);
  double max_rel = 0.0;
  compare_with_kdl(max_rel, model, 20, 5);
}

// Forward dynamics on long chains: ours (the articulated-body algorithm from aba_min_joints on,
// docs/dynamics.md) against KDL's ChainFdSolver_RNE (its mass matrix and RNEA, then a solve).
TEST(KdlDynamics, ForwardDynamicsOnLongChains) {
  double worst = 0.0;
  for (int k : {8, 16, 32, 64}) {
    const psmc::Model model = psmc::test::random_chain_unchecked(k, 6000 + static_cast<std::uint64_t>(k));
    const KDL::Chain chain = kdl_chain_from_model(model);
    KDL::ChainFdSolver_RNE fd(chain, to_kdl(model.gravity));
    const KDL::Wrenches f_ext(chain.getNrOfSegments(), KDL::Wrench::Zero());
    psmc::Data data(model);
    std::mt19937_64 rng(43);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int s = 0; s < 5; ++s) {
      const Eigen::VectorXd q = M_PI * Eigen::VectorXd::NullaryExpr(k, [&] { return u(rng); });
      const Eigen::VectorXd dq = 2.0 * Eigen::VectorXd::NullaryExpr(k, [&] { return u(rng); });
      const Eigen::VectorXd tau = 10.0 * Eigen::VectorXd::NullaryExpr(k, [&] { return u(rng); });
      KDL::JntArray kddq(static_cast<unsigned>(k));
      ASSERT_GE(fd.CartToJnt(to_jnt(q), to_jnt(dq), to_jnt(tau), f_ext, kddq), 0);
      const double e = rel_err(psmc::forward_dynamics(model, data, q, dq, tau), kddq.data, 1.0);
      worst = std::max(worst, e);
      EXPECT_LE(e, psmc::tol::kdl_rel) << model.name << " state " << s;
    }
  }
  std::printf("[kdl] forward dynamics k = 8..64: max rel. error %.2e\n", worst);
}

TEST(KdlDynamics, DetectsAModelMismatch) {
  // the comparison must be able to fail: perturb one inertia after building KDL's chain
  const psmc::Model model = psmc::io::load_default_robot();
  psmc::Model other = model;
  other.links[2].mass *= 1.0 + 1e-6;
  const KDL::Chain chain = kdl_chain_from_model(other);
  KDL::ChainDynParam dyn(chain, to_kdl(model.gravity));
  psmc::Data data(model);
  Eigen::VectorXd q(4);
  q << 0.3, -0.7, 1.1, 0.9;
  KDL::JntArray kg(4);
  ASSERT_GE(dyn.JntToGravity(to_jnt(q), kg), 0);
  EXPECT_GT(rel_err(psmc::gravity(model, data, q), kg.data), psmc::tol::kdl_rel);
}

}  // namespace
