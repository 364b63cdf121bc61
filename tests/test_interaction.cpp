// Physical interaction (docs/interaction.md): the point Jacobian against finite differences,
// the contact models (zero outside the window and when not penetrating, no adhesion, clamp
// anchor), no allocation in the hook, every interaction scenario end to end with finite
// safety metrics on our plant and on MuJoCo's, metrics.json, and the rejections of the
// `interaction:` key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/interaction_metrics.hpp"
#include "psmc/sim/interaction.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";

Interaction wall_item(const Model& m) {
  Interaction w;
  w.name = "wall";
  w.kind = InteractionKind::wall;
  w.point = {"forearm", find_body(m, "forearm"), Eigen::Vector3d(0, 0, -0.32)};
  w.shape = WallShape::plane;
  w.position = Eigen::Vector3d(-0.35, 0, 0);
  w.normal = Eigen::Vector3d::UnitX();
  w.stiffness = 2e4;
  w.damping = 100;
  w.window = {0.5, 2.0};
  return w;
}

// Plant state [q; θ; q̇; θ̇] with θ = q.
Eigen::VectorXd state(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  const auto k = q.size();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4 * k);
  x << q, q, dq, dq;
  return x;
}

TEST(Interaction, PointJacobianMatchesFiniteDifferencesAndTauIsJTransposeF) {
  const Model m = io::load_default_robot();
  Data d(m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(m.k);
    for (int i = 0; i < m.k; ++i) q[i] = u(rng);
    for (int b = 0; b < m.k; ++b) {
      const BodyPoint pt{m.links[b].body_name, b, Eigen::Vector3d(u(rng) * 0.1, u(rng) * 0.1, u(rng) * 0.2)};
      forward_kinematics(m, d, q);
      Eigen::MatrixXd J(3, m.k);
      point_jacobian(m, d, pt, J);
      const Eigen::Vector3d p = point_position(d, pt);
      // central differences of the point position
      Eigen::MatrixXd J_fd(3, m.k);
      for (int i = 0; i < m.k; ++i) {
        Eigen::VectorXd qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        forward_kinematics(m, d, qp);
        const Eigen::Vector3d pp = point_position(d, pt);
        forward_kinematics(m, d, qm);
        J_fd.col(i) = (pp - point_position(d, pt)) / (2 * h);
      }
      EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), psmc::tol::point_jacobian_fd) << "body " << b << " trial " << trial;
      // columns past the body are zero: a joint further out does not move the point
      for (int i = b + 1; i < m.k; ++i) EXPECT_EQ(J.col(i).norm(), 0.0);
      // τ = Jᵀ F without forming J, and v = J q̇
      forward_kinematics(m, d, q);
      const Eigen::Vector3d F(u(rng) * 10, u(rng) * 10, u(rng) * 10);
      Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.k);
      add_point_force(d, pt, p, F, tau);
      EXPECT_LT((tau - J.transpose() * F).cwiseAbs().maxCoeff(), psmc::tol::point_jacobian_identity);
      Eigen::VectorXd dq(m.k);
      for (int i = 0; i < m.k; ++i) dq[i] = u(rng);
      EXPECT_LT((point_velocity(d, pt, p, dq) - J * dq).cwiseAbs().maxCoeff(), psmc::tol::point_jacobian_identity);
    }
  }
}

TEST(Interaction, WallForceIsZeroOutsideTheWindowAndWhenNotPenetrating) {
  const Model m = io::load_default_robot();
  InteractionSpec spec;
  spec.items.push_back(wall_item(m));
  InteractionModel im(m, spec, 1e-3, 0);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.k);
  // hanging straight down: the tip is at x = 0, on the free side
  Eigen::VectorXd q = zero;
  EXPECT_EQ(im.force(0, 1.0, q, zero).norm(), 0.0);
  // swung forward to 0.8 rad: the tip is at x ≈ −0.445, 95 mm inside the wall
  q[0] = 0.8;
  const Eigen::Vector3d p = im.position(0, q);
  ASSERT_LT(p.x(), -0.35);
  const Eigen::Vector3d F = im.force(0, 1.0, q, zero);
  EXPECT_NEAR(F.x(), 2e4 * (-0.35 - p.x()), psmc::tol::contact_force);
  EXPECT_EQ(F.y(), 0.0);
  EXPECT_EQ(F.z(), 0.0);
  // the same penetration outside [0.5, 2.0): no force (before, at the end, after)
  for (double t : {0.0, 0.499, 2.0, 3.0}) EXPECT_EQ(im.force(0, t, q, zero).norm(), 0.0) << t;
  // leaving the wall fast: the damper would pull, but the contact never adheres
  Eigen::VectorXd dq = zero;
  dq[0] = -50.0;
  EXPECT_EQ(im.force(0, 1.0, q, dq).norm(), 0.0);
  // the torque of evaluate() is Jᵀ F, and zero outside the window
  Eigen::VectorXd tau(m.k);
  im.evaluate(1.0, state(q, zero), tau);
  Data d(m);
  forward_kinematics(m, d, q);
  Eigen::MatrixXd J(3, m.k);
  point_jacobian(m, d, spec.items[0].point, J);
  EXPECT_LT((tau - J.transpose() * F).cwiseAbs().maxCoeff(), psmc::tol::contact_force);
  im.evaluate(2.5, state(q, zero), tau);
  EXPECT_EQ(tau.norm(), 0.0);
  // a spherical obstacle: the force points out of the ball
  Interaction s = wall_item(m);
  s.shape = WallShape::sphere;
  s.radius = 0.1;
  s.position = p + Eigen::Vector3d(0.05, 0, 0);
  InteractionSpec ss;
  ss.items.push_back(s);
  InteractionModel is(m, ss, 1e-3, 0);
  const Eigen::Vector3d Fs = is.force(0, 1.0, q, zero);
  EXPECT_NEAR(Fs.x(), -2e4 * 0.05, psmc::tol::contact_force);
  EXPECT_NEAR(Fs.tail<2>().norm(), 0.0, psmc::tol::contact_off_axis);
}

TEST(Interaction, PushAndClampFollowTheirWindowsAndTheClampHoldsItsAnchor) {
  const Model m = io::load_default_robot();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.k);
  InteractionSpec spec;
  Interaction push;
  push.kind = InteractionKind::push;
  push.point = {"forearm", find_body(m, "forearm"), Eigen::Vector3d(0, 0, -0.16)};
  push.force = Eigen::Vector3d(0, 60, 0);
  push.profile = PushProfile::half_sine;
  push.window = {1.0, 1.2};
  spec.items.push_back(push);
  Interaction clamp;
  clamp.kind = InteractionKind::clamp;
  clamp.point = push.point;
  clamp.stiffness = 1e4;
  clamp.damping = 10;
  clamp.window = {0.5, 0.8};
  spec.items.push_back(clamp);
  InteractionModel im(m, spec, 1e-3, 1001);
  EXPECT_EQ(im.force(0, 0.99, zero, zero).norm(), 0.0);
  EXPECT_NEAR(im.force(0, 1.1, zero, zero).y(), 60.0, psmc::tol::contact_force);  // the crest of the half sine
  EXPECT_NEAR(im.force(0, 1.05, zero, zero).y(), 60.0 * std::sin(M_PI / 4), psmc::tol::contact_force);
  EXPECT_EQ(im.force(0, 1.2, zero, zero).norm(), 0.0);
  // the clamp latches where the point is at its first evaluation in the window
  Eigen::VectorXd tau(m.k);
  im.evaluate(0.4, state(zero, zero), tau);
  EXPECT_FALSE(im.anchor(1).has_value());
  Eigen::VectorXd q0 = zero;
  q0[0] = 0.2;
  im.evaluate(0.5, state(q0, zero), tau);
  ASSERT_TRUE(im.anchor(1).has_value());
  EXPECT_LT((*im.anchor(1) - im.position(1, q0)).norm(), psmc::tol::few_ulps);
  EXPECT_EQ(tau.norm(), 0.0);  // at the anchor, at rest: no force
  // displaced: a restoring spring force; after the window: released
  Eigen::VectorXd q1 = q0;
  q1[0] = 0.25;
  const Eigen::Vector3d F = im.force(1, 0.6, q1, zero);
  EXPECT_LT((F + 1e4 * (im.position(1, q1) - im.position(1, q0))).norm(), psmc::tol::contact_force);
  EXPECT_EQ(im.force(1, 0.8, q1, zero).norm(), 0.0);
  // the transmission energy is recorded at sample times only
  Eigen::VectorXd x = state(q0, zero);
  x[m.k] += 0.1;  // φ_1 = 0.1 rad
  im.evaluate(0.7, x, tau);
  im.evaluate(0.7005, state(q0, zero), tau);
  EXPECT_NEAR(im.energy_record()[700], 0.5 * m.K_t[0] * 0.01, psmc::tol::metrics_exact);
}

TEST(Interaction, TheHookDoesNotAllocate) {
  const Model m = io::load_default_robot();
  const Scenario sc = io::load_scenario(kScenarios + "/wall.yaml");
  auto im = std::make_shared<InteractionModel>(m, sc.interaction, 1e-3, 100);
  const ExternalTorque hook = make_external_torque(im);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.k);
  q[0] = 0.8;
  const Eigen::VectorXd x = state(q, Eigen::VectorXd::Ones(m.k));
  Eigen::VectorXd tau(m.k);
  Eigen::internal::set_is_malloc_allowed(false);
  hook(1.0, x, tau);
  hook(0.05, x, tau);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(tau.norm(), 0.0);
}

// Every interaction scenario with every controller of the report: finite metrics, a release,
// and the measured contact force zero outside the contact window (and, for the wall, zero
// whenever the tip is not inside the wall).
class InteractionScenario : public ::testing::TestWithParam<std::tuple<std::string, std::string, std::string>> {};

TEST_P(InteractionScenario, RunsEndToEndWithFiniteMetrics) {
  const auto& [file, kind, plant] = GetParam();
  std::vector<std::string> sets = {"controller.kind=" + kind};
  if (kind == "pd_noi") sets = {"controller.kind=pd", "controller.K_I=0"};
  if (plant == "mujoco") sets.push_back("plant=mujoco");
  Scenario sc;
  try {
    sc = io::load_scenario(kScenarios + "/" + file + ".yaml", sets);
  } catch (const InputError& e) {
    if (plant == "mujoco" && std::string(e.what()).find("plant") != std::string::npos) GTEST_SKIP() << e.what();
    throw;
  }
  ASSERT_FALSE(sc.interaction.empty());
  const ScenarioResult r = run_scenario(sc);
  ASSERT_TRUE(r.interaction.has_value());
  const InteractionMetrics& im = *r.interaction;
  EXPECT_TRUE(im.finite());
  ASSERT_TRUE(im.release_time_s.has_value()) << file << " " << kind;
  ASSERT_EQ(im.items.size(), 1u);
  const InteractionItemMetrics& it = im.items[0];
  EXPECT_GT(it.peak_force_N, 0.0);
  EXPECT_GT(it.impulse_Ns, 0.0);
  ASSERT_TRUE(it.contact_start_s && it.contact_end_s);
  const TimeWindow& w = sc.interaction.items[0].window;
  const double T = r.sim.trace.T;
  ASSERT_EQ(static_cast<long>(it.force_N.size()), r.sim.trace.samples());
  InteractionModel geo(sc.model, sc.interaction, T, 0);
  const Interaction& spec = sc.interaction.items[0];
  for (long n = 0; n < r.sim.trace.samples(); ++n) {
    const double t = static_cast<double>(n) * T;
    const double f = it.force_N[static_cast<std::size_t>(n)];
    ASSERT_TRUE(std::isfinite(f));
    if (!w.contains(t) || t < *it.contact_start_s || t >= *it.contact_end_s) {
      ASSERT_EQ(f, 0.0) << t;
    }
    if (spec.kind == InteractionKind::wall) {
      const Eigen::VectorXd q = r.sim.trace.q.row(n).transpose();
      if (spec.normal.dot(spec.position - geo.position(0, q)) <= 0.0) {
        ASSERT_EQ(f, 0.0) << t;
      }
    }
  }
  EXPECT_EQ(static_cast<long>(im.joints.size()), sc.model.k);
  ASSERT_TRUE(im.transmission_energy_at_release_J.has_value());
  EXPECT_GE(*im.transmission_energy_at_release_J, 0.0);
  // metrics.json carries the interaction object
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("psmc_interaction_" + file + kind + plant);
  std::filesystem::create_directories(dir);
  io::write_metrics_json((dir / "metrics.json").string(), {&r});
  std::ifstream in(dir / "metrics.json");
  std::stringstream ss;
  ss << in.rdbuf();
  for (const char* key : {"\"interaction\"", "\"peak_force_N\"", "\"impulse_Ns\"", "\"peak_dq_after_release\"",
                          "\"peak_tau_m_after_release\"", "\"settling_time_after_release_s\"",
                          "\"overshoot_after_release_rad\"", "\"transmission_energy_at_release_J\""})
    EXPECT_NE(ss.str().find(key), std::string::npos) << key;
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    OwnPlant, InteractionScenario,
    ::testing::Combine(::testing::Values("wall", "push", "clamp"), ::testing::Values("pd_noi", "pd", "psmc", "tomei"),
                       ::testing::Values("own")),
    [](const auto& pi) { return std::get<0>(pi.param) + "_" + std::get<1>(pi.param); });

INSTANTIATE_TEST_SUITE_P(
    MujocoPlant, InteractionScenario,
    ::testing::Combine(::testing::Values("wall", "push", "clamp"), ::testing::Values("psmc", "tomei"),
                       ::testing::Values("mujoco")),
    [](const auto& pi) { return std::get<0>(pi.param) + "_" + std::get<1>(pi.param); });

// Expects parse_scenario(text) to throw an InputError naming the file and containing every needle.
void expect_rejected(const std::string& interaction, std::initializer_list<const char*> needles) {
  const std::string text = "duration: 3\ninteraction:\n" + interaction;
  try {
    io::parse_scenario(text, "bad.yaml", kScenarios);
    FAIL() << "accepted:\n" << text;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.yaml"), std::string::npos) << msg;
    for (const char* n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "missing '" << n << "' in: " << msg;
  }
}

TEST(Interaction, MalformedInteractionsAreRejectedWithTheKey) {
  const std::string wall = "  - {type: wall, body: forearm, position: [0, 0, 0], normal: [1, 0, 0], stiffness: 1000";
  // unknown body: named, with the bodies that exist
  expect_rejected("  - {type: wall, body: hand, position: [0, 0, 0], normal: [1, 0, 0], stiffness: 1000}\n",
                  {"interaction[0].body", "unknown body 'hand'", "forearm"});
  expect_rejected("  - {type: push, body: base, force: [1, 0, 0], window: [0.5, 1]}\n", {"body", "unknown body 'base'"});
  // malformed obstacles
  expect_rejected(wall + ", shape: cube}\n", {"interaction[0].shape", "plane or sphere"});
  expect_rejected("  - {type: wall, body: forearm, position: [0, 0, 0], normal: [0, 0, 0], stiffness: 1000}\n",
                  {"interaction[0].normal", "non-zero"});
  expect_rejected("  - {type: wall, body: forearm, position: [0, 0], normal: [1, 0, 0], stiffness: 1000}\n",
                  {"interaction[0].position", "expected 3 values, got 2"});
  expect_rejected("  - {type: wall, shape: sphere, body: forearm, position: [0, 0, 0], stiffness: 1000}\n",
                  {"interaction[0]", "radius"});
  expect_rejected("  - {type: wall, shape: sphere, body: forearm, position: [0, 0, 0], radius: -1, stiffness: 1000}\n",
                  {"interaction[0].radius", "> 0"});
  expect_rejected(wall + ", radius: 0.1}\n", {"interaction[0].radius", "plane has no radius"});
  expect_rejected("  - {type: wall, body: forearm, position: [0, 0, 0], normal: [1, 0, 0]}\n", {"stiffness"});
  expect_rejected(wall + ", foo: 1}\n", {"foo", "unknown key"});
  expect_rejected("  - {type: magnet, body: forearm}\n", {"interaction[0].type", "wall, push or clamp"});
  // stiffness and damping
  expect_rejected("  - {type: wall, body: forearm, position: [0, 0, 0], normal: [1, 0, 0], stiffness: -5}\n",
                  {"interaction[0].stiffness", "> 0"});
  expect_rejected("  - {type: clamp, body: forearm, stiffness: 1000, damping: -1, window: [0.5, 1]}\n",
                  {"interaction[0].damping", ">= 0"});
  // windows: in the past, ending before they start, after the run, missing
  expect_rejected("  - {type: push, body: forearm, force: [1, 0, 0], window: [-0.5, 1]}\n",
                  {"interaction[0].window", "in the past"});
  expect_rejected("  - {type: push, body: forearm, force: [1, 0, 0], window: [1.0, 0.5]}\n",
                  {"interaction[0].window", "ends before it starts"});
  expect_rejected("  - {type: push, body: forearm, force: [1, 0, 0], window: [3.5, 4]}\n",
                  {"interaction[0].window", "after the end of the run"});
  expect_rejected("  - {type: push, body: forearm, force: [1, 0, 0]}\n", {"interaction[0]", "needs window"});
  expect_rejected("  - {type: clamp, body: forearm, stiffness: 1000, window: [0.5, .inf]}\n",
                  {"interaction[0].window", "finite end"});
  expect_rejected("  - {type: push, body: forearm, force: [1, 0, 0], window: [0.5, 1], profile: square}\n",
                  {"interaction[0].profile", "constant or half_sine"});
  expect_rejected("  {type: push}\n", {"interaction", "items"});
  // the second item is named by its index
  expect_rejected("  - {type: push, body: forearm, force: [1, 0, 0], window: [0.5, 1]}\n"
                  "  - {type: push, body: elbow, force: [1, 0, 0], window: [0.5, 1]}\n",
                  {"interaction[1].body"});
}

TEST(Interaction, ValidInteractionKeysParse) {
  const Scenario sc = io::parse_scenario(
      "duration: 3\ninteraction:\n  settle_band: 0.02\n  items:\n"
      "    - {type: wall, name: table, body: forearm, point: [0, 0, -0.3], shape: sphere, position: [0.1, 0, -0.5],\n"
      "       radius: 0.05, stiffness: 5000, damping: 20, window: {start: 0.5}}\n"
      "    - {type: push, body: upper_arm, force: [0, 0, 10], window: [1, 1.5]}\n",
      "ok.yaml", kScenarios);
  ASSERT_EQ(sc.interaction.items.size(), 2u);
  EXPECT_EQ(sc.interaction.settle_band, 0.02);
  const Interaction& w = sc.interaction.items[0];
  EXPECT_EQ(w.name, "table");
  EXPECT_EQ(w.point.link, 3);
  EXPECT_EQ(w.shape, WallShape::sphere);
  EXPECT_EQ(w.window.start, 0.5);
  EXPECT_TRUE(std::isinf(w.window.end));
  EXPECT_EQ(sc.interaction.items[1].name, "push 2");
  EXPECT_EQ(sc.interaction.items[1].point.link, 2);
  EXPECT_EQ(sc.interaction.items[1].profile, PushProfile::constant);
}

}  // namespace
