// Robot files (docs/model.md): the built-in robot loads; every malformed URDF or actuator
// file is rejected with a message naming the file, the element or key, and what was expected.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/robot_files.hpp"
#include "test_files.hpp"
#include "tolerances.hpp"

using namespace psmc;
using testing::AllOf;
using testing::HasSubstr;

namespace {

const std::string kUrdf = psmc::test::read_file(io::default_urdf());
const std::string kYaml = psmc::test::read_file(io::default_actuators());

// Replaces the first occurrence of `from` (which must exist) in `text`.
std::string edit(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// The error message of loading (urdf, yaml), or "" if it loads.
std::string load_error(const std::string& urdf, const std::string& yaml) {
  try {
    Model m = io::parse_urdf_chain(urdf, "arm.urdf");
    io::parse_actuators(m, yaml, "arm.yaml");
    require_valid_model(m, 256);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ModelFiles, Compact4LoadsWithSpecValues) {
  const Model m = io::load_default_robot();
  ASSERT_EQ(m.k, 4);
  EXPECT_EQ(m.K_t, Eigen::Vector4d(188, 188, 103, 103));
  EXPECT_EQ(m.D_t, Eigen::Vector4d(2, 2, 1, 1));
  EXPECT_EQ(m.B, Eigen::Vector4d(0.6, 0.6, 0.1, 0.1));
  EXPECT_EQ(m.D_m, Eigen::Vector4d(1, 1, 0.5, 0.5));
  EXPECT_EQ(m.Gamma, Eigen::Vector4d(30, 30, 15, 15));
  EXPECT_EQ(m.links[0].axis, Eigen::Vector3d::UnitY());
  EXPECT_EQ(m.links[1].axis, Eigen::Vector3d::UnitX());
  EXPECT_EQ(m.links[2].axis, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(m.links[3].axis, Eigen::Vector3d::UnitY());
  EXPECT_EQ(m.links[3].p0, Eigen::Vector3d(0, 0, -0.30));
  EXPECT_DOUBLE_EQ(m.links[2].mass, 2.5);
  EXPECT_EQ(m.links[3].com, Eigen::Vector3d(0, 0, -0.16));
  // docs/method.md §7: link inertia about the upper-arm axis at q = 0 is about 0.0055 kg m²
  Data d(m);
  crba(m, d, Eigen::VectorXd::Zero(4));
  EXPECT_NEAR(d.M(2, 2), 0.0055, psmc::tol::closed_form);
  // the uniqueness condition holds with margin (max ‖∂g/∂q‖ ≈ 9.7 vs λ_min(K_t) = 103)
  const UniquenessReport u = check_uniqueness(m);
  EXPECT_GT(u.margin(), 80.0);
  EXPECT_LT(u.max_dgdq_norm, 20.0);
}

TEST(ModelFiles, DefaultRobotIsCachedButReadAgainWhenItsFilesChange) {
  // a copy of models/ under PSMC_MODELS_DIR, edited between loads
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("psmc_models_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) { std::ofstream(dir / name) << text; };
  write("compact4.urdf", kUrdf);
  write("compact4.yaml", kYaml);
  const char* before = std::getenv("PSMC_MODELS_DIR");
  const std::string saved = before ? before : "";
  setenv("PSMC_MODELS_DIR", dir.c_str(), 1);
  const Model a = io::load_default_robot();
  const Model b = io::load_default_robot();
  EXPECT_EQ(a.K_t, b.K_t);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.source.find(dir.string()), 0u) << a.source;
  // a changed actuator file is read again, not served from the cache
  write("compact4.yaml", edit(kYaml, "K_t: 188, D_t: 2.0", "K_t: 250, D_t: 2.0"));
  EXPECT_EQ(io::load_default_robot().K_t, Eigen::Vector4d(250, 188, 103, 103));
  // and an invalid one is an error again
  write("compact4.yaml", edit(kYaml, "K_t: 188, D_t: 2.0", "K_t: -1, D_t: 2.0"));
  EXPECT_THROW(io::load_default_robot(), Error);
  write("compact4.yaml", kYaml);
  EXPECT_EQ(io::load_default_robot().K_t, a.K_t);
  if (before) setenv("PSMC_MODELS_DIR", saved.c_str(), 1);
  else unsetenv("PSMC_MODELS_DIR");
  std::filesystem::remove_all(dir);
  EXPECT_NE(io::load_default_robot().source, a.source);
}

TEST(ModelFiles, FixedJointsAreLumpedIntoTheParent) {
  // a hand attached to the forearm by a fixed joint adds its mass to link 4
  const std::string hand =
      "  <joint name=\"wrist\" type=\"fixed\"><parent link=\"forearm\"/><child link=\"hand\"/>"
      "<origin xyz=\"0 0 -0.32\"/></joint>\n"
      "  <link name=\"hand\"><inertial><origin xyz=\"0 0 -0.05\"/><mass value=\"0.4\"/>"
      "<inertia ixx=\"0.0004\" ixy=\"0\" ixz=\"0\" iyy=\"0.0004\" iyz=\"0\" izz=\"0.0002\"/></inertial></link>\n</robot>";
  Model m = io::parse_urdf_chain(edit(kUrdf, "</robot>", hand), "hand.urdf");
  ASSERT_EQ(m.k, 4);
  EXPECT_NEAR(m.links[3].mass, 1.9, psmc::tol::few_ulps);
  // combined centre of mass: (1.5·(−0.16) + 0.4·(−0.37)) / 1.9
  EXPECT_NEAR(m.links[3].com.z(), (1.5 * -0.16 + 0.4 * -0.37) / 1.9, psmc::tol::few_ulps);
  // parallel-axis theorem about the new CoM for Ixx
  const double c = m.links[3].com.z();
  const double Ixx = 0.012 + 1.5 * (c + 0.16) * (c + 0.16) + 0.0004 + 0.4 * (c + 0.37) * (c + 0.37);
  EXPECT_NEAR(m.links[3].inertia(0, 0), Ixx, psmc::tol::few_ulps);
}

TEST(ModelFiles, RejectsBranchingTree) {
  const std::string branch =
      "  <joint name=\"extra\" type=\"revolute\"><parent link=\"upper_arm\"/><child link=\"camera\"/>"
      "<axis xyz=\"1 0 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n"
      "  <link name=\"camera\"><inertial><mass value=\"0.1\"/>"
      "<inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.001\"/></inertial></link>\n</robot>";
  EXPECT_THAT(load_error(edit(kUrdf, "</robot>", branch), kYaml),
              AllOf(HasSubstr("arm.urdf"), HasSubstr("link 'upper_arm'"), HasSubstr("single serial chain")));
}

TEST(ModelFiles, RejectsBadUrdfContent) {
  EXPECT_THAT(load_error(edit(kUrdf, "<mass value=\"2.5\"/>", "<mass value=\"-2.5\"/>"), kYaml),
              AllOf(HasSubstr("arm.urdf"), HasSubstr("link 'upper_arm'"), HasSubstr("mass")));
  // not positive semi-definite
  EXPECT_THAT(load_error(edit(kUrdf, "ixx=\"0.020\"", "ixx=\"-0.020\""), kYaml),
              AllOf(HasSubstr("link 'upper_arm'"), HasSubstr("<inertia>"), HasSubstr("positive semi-definite")));
  // an unreadable entry (urdfdom would read the whole inertia as 0, a valid value now): named
  EXPECT_THAT(load_error(edit(kUrdf, "ixx=\"0.020\"", "ixx=\"nan\""), kYaml),
              AllOf(HasSubstr("link 'upper_arm'"), HasSubstr("<inertia> ixx"), HasSubstr("finite number"),
                    HasSubstr("'nan'")));
  EXPECT_THAT(load_error(edit(kUrdf, "<mass value=\"2.5\"/>", "<mass value=\"2.5kg\"/>"), kYaml),
              AllOf(HasSubstr("link 'upper_arm'"), HasSubstr("<mass> value"), HasSubstr("'2.5kg'")));
  // positive definite but violates I1 + I2 >= I3 (0.001 + 0.001 < 0.02)
  EXPECT_THAT(load_error(edit(kUrdf, "ixx=\"0.020\" ixy=\"0\" ixz=\"0\" iyy=\"0.020\" iyz=\"0\" izz=\"0.004\"",
                              "ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.02\""),
                         kYaml),
              AllOf(HasSubstr("link 'upper_arm'"), HasSubstr("triangle inequality")));
  EXPECT_THAT(load_error(edit(kUrdf, "type=\"revolute\"", "type=\"prismatic\""), kYaml),
              AllOf(HasSubstr("joint 'shoulder_flexion'"), HasSubstr("unsupported joint type")));
  EXPECT_THAT(load_error(edit(kUrdf, "<axis xyz=\"1 0 0\"/>", "<axis xyz=\"0 0 0\"/>"), kYaml),
              AllOf(HasSubstr("joint 'shoulder_abduction'"), HasSubstr("axis")));
  EXPECT_THAT(load_error("<robot name=\"x\"><link name=\"a\"/>", kYaml), AllOf(HasSubstr("arm.urdf"), HasSubstr("not a valid URDF")));
  EXPECT_THAT(load_error("<robot name=\"x\"><link name=\"a\"/></robot>", kYaml), HasSubstr("no revolute joint"));
}

TEST(ModelFiles, RejectsBadActuatorFiles) {
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "  - {joint: elbow_flexion,", "  - {joint: wrist_pitch,")),
              AllOf(HasSubstr("arm.yaml"), HasSubstr("actuators[3].joint"), HasSubstr("extra actuator")));
  // missing entry: drop the elbow line
  const std::string no_elbow = std::regex_replace(kYaml, std::regex("  - \\{joint: elbow_flexion.*\\n"), "");
  EXPECT_THAT(load_error(kUrdf, no_elbow), AllOf(HasSubstr("arm.yaml"), HasSubstr("missing actuator entry for joint 'elbow_flexion'")));
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "joint: elbow_flexion,", "joint: shoulder_flexion,")),
              HasSubstr("second actuator entry"));
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "K_t: 103, D_t: 1.0, B: 0.10, D_m: 0.5, torque_limit: 15, motor",
                                     "K_t: 103, D_t: 1.0, B: 0.10, D_m: 0.5, torque_limit: 15, gear: 100, motor")),
              AllOf(HasSubstr("actuators[2]"), HasSubstr("unknown key 'gear'")));
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "K_t: 188, D_t: 2.0", "K_t: stiff, D_t: 2.0")),
              AllOf(HasSubstr("actuators[0].K_t"), HasSubstr("expected a number"), HasSubstr("line")));
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "B: 0.60", "B: -0.60")), AllOf(HasSubstr("actuators[0].B"), HasSubstr("positive")));
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "D_m: 1.0", "D_m: -1")), AllOf(HasSubstr("actuators[0].D_m"), HasSubstr(">= 0")));
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "range: [-3.14159265358979, 3.14159265358979]", "range: [1, -1]")),
              AllOf(HasSubstr("actuators[0].range"), HasSubstr("lower < upper")));
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "actuators:", "actuator:")), HasSubstr("unknown key 'actuator'"));
  EXPECT_THAT(load_error(kUrdf, "actuators: [\n"), AllOf(HasSubstr("arm.yaml"), HasSubstr("YAML syntax error")));
  EXPECT_THAT(load_error(kUrdf, edit(kYaml, "torque_limit: 30,", "")), HasSubstr("missing required key 'torque_limit'"));
}

TEST(ModelFiles, RejectsViolatedUniquenessConditionAndSaysByHowMuch) {
  // soft shoulder: λ_min(K_t) = 5 < max ‖∂g/∂q‖₂ ≈ 9.7 N m/rad
  const std::string soft = edit(kYaml, "{joint: shoulder_flexion,   K_t: 188", "{joint: shoulder_flexion,   K_t: 5");
  const std::string msg = load_error(kUrdf, soft);
  EXPECT_THAT(msg, AllOf(HasSubstr("not guaranteed unique"), HasSubstr("lambda_min(K_t) = 5"), HasSubstr("short by")));
  // the reported shortfall equals max‖∂g/∂q‖ − 5 as computed independently here
  Model m = io::parse_urdf_chain(kUrdf, "arm.urdf");
  io::parse_actuators(m, soft, "arm.yaml");
  const UniquenessReport r = check_uniqueness(m, 256);
  EXPECT_FALSE(r.ok());
  EXPECT_GT(r.max_dgdq_norm, 9.0);
  EXPECT_NEAR(-r.margin(), r.max_dgdq_norm - 5.0, psmc::tol::closed_form);
}

TEST(ModelFiles, CliDynamicsPrintsJsonAndRejectsBadInput) {
  const std::string cli = PSMC_CLI;
  const std::string out = "/tmp/psmc_test_dynamics.json";
  ASSERT_EQ(std::system((cli + " dynamics --q 0.1,0.2,0.3,0.4 --theta 0.1,0.2,0.3,0.4 > " + out).c_str()), 0);
  const std::string json = psmc::test::read_file(out);
  for (const char* key : {"\"M\"", "\"c\"", "\"g\"", "\"dgdq\"", "\"qbar\"", "\"qbar_iterations\"", "\"qbar_residual\""})
    EXPECT_THAT(json, HasSubstr(key));
  // wrong count → exit status 2 and a message naming the option
  const int rc = std::system((cli + " dynamics --q 0.1,0.2 2> " + out).c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  EXPECT_THAT(psmc::test::read_file(out), AllOf(HasSubstr("--q"), HasSubstr("expected 4 values (one per joint), got 2")));
  // a list that is not per joint says only the count
  const int rc3 = std::system((cli + " lq --q-weights 1,2 2> " + out).c_str());
  EXPECT_EQ(WEXITSTATUS(rc3), 2);
  EXPECT_THAT(psmc::test::read_file(out), HasSubstr("--q-weights: expected 3 values, got 2"));
  const int rc2 = std::system((cli + " dynamics --q 0,0,0,0 --urdf /nonexistent.urdf --actuators x.yaml 2> " + out).c_str());
  EXPECT_EQ(WEXITSTATUS(rc2), 2);
  EXPECT_THAT(psmc::test::read_file(out), AllOf(HasSubstr("/nonexistent.urdf"), HasSubstr("cannot open")));
  std::remove(out.c_str());
}

// ---- merged bodies: mass and inertia are checked on the body a moving joint carries ------------

namespace {

// compact4 with the forearm's <inertial> replaced by `inertial` and `extra` links after it.
std::string forearm_as(const std::string& inertial, const std::string& extra = "") {
  const std::string from = "<inertial>\n      <origin xyz=\"0 0 -0.16\" rpy=\"0 0 0\"/>\n      <mass value=\"1.5\"/>\n"
                           "      <inertia ixx=\"0.012\" ixy=\"0\" ixz=\"0\" iyy=\"0.012\" iyz=\"0\" izz=\"0.0015\"/>\n"
                           "    </inertial>";
  return edit(edit(kUrdf, from, inertial), "</robot>", extra + "</robot>");
}

// A link `name` fixed to `parent` at `xyz` with the given <inertial> ("" for none).
std::string fixed_link(const std::string& parent, const std::string& name, const std::string& xyz,
                       const std::string& inertial) {
  return "  <joint name=\"" + name + "_fixed\" type=\"fixed\"><parent link=\"" + parent + "\"/><child link=\"" + name +
         "\"/><origin xyz=\"" + xyz + "\"/></joint>\n  <link name=\"" + name + "\">" + inertial + "</link>\n";
}

const std::string kZeroInertial =
    "<inertial><mass value=\"0\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial>";

std::string point_mass(const std::string& mass, const std::string& xyz) {
  return "<inertial><origin xyz=\"" + xyz + "\"/><mass value=\"" + mass +
         "\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial>";
}

Model load_ok(const std::string& urdf) {
  Model m = io::parse_urdf_chain(urdf, "arm.urdf");
  io::parse_actuators(m, kYaml, "arm.yaml");
  require_valid_model(m, 256);
  return m;
}

}  // namespace

TEST(ModelFiles, MasslessToolFrameIsAccepted) {
  // a ROS tool0: fixed, zero mass, zero inertia; and a fixed link with no <inertial> at all
  const Model ref = io::load_default_robot();
  const Model m = load_ok(edit(kUrdf, "</robot>",
                               fixed_link("forearm", "flange", "0 0 -0.32", "") +
                                   fixed_link("flange", "tool0", "0 0 -0.01", kZeroInertial) + "</robot>"));
  ASSERT_EQ(m.k, 4);
  EXPECT_EQ(m.links[3].mass, ref.links[3].mass);
  EXPECT_EQ(m.links[3].com, ref.links[3].com);
  EXPECT_EQ(m.links[3].inertia, ref.links[3].inertia);
}

TEST(ModelFiles, PointMassOnAFixedLinkIsMergedByTheParallelAxisTheorem) {
  const Model m = load_ok(edit(kUrdf, "</robot>", fixed_link("forearm", "tip", "0 0 -0.32", point_mass("0.5", "0 0 0")) + "</robot>"));
  // combined CoM and Ixx about it, by hand: 1.5 kg at z = −0.16 (Ixx 0.012), 0.5 kg at z = −0.32
  const double c = (1.5 * -0.16 + 0.5 * -0.32) / 2.0;
  EXPECT_NEAR(m.links[3].mass, 2.0, psmc::tol::few_ulps);
  EXPECT_NEAR(m.links[3].com.z(), c, psmc::tol::few_ulps);
  EXPECT_NEAR(m.links[3].inertia(0, 0), 0.012 + 1.5 * (c + 0.16) * (c + 0.16) + 0.5 * (c + 0.32) * (c + 0.32), psmc::tol::few_ulps);
  EXPECT_NEAR(m.links[3].inertia(2, 2), 0.0015, psmc::tol::few_ulps);  // both on the z axis: no parallel-axis term
}

TEST(ModelFiles, PointMassOnAMovingLinkOffItsAxisIsAccepted) {
  // the forearm as a 1.5 kg point at 0.16 m from the elbow axis (y): M_44 = m d², independent of q
  const Model m = load_ok(forearm_as(point_mass("1.5", "0 0 -0.16")));
  EXPECT_TRUE(m.links[3].inertia.isZero(0.0));
  Data d(m);
  for (const double q4 : {0.0, 1.0, -2.5}) {
    crba(m, d, Eigen::Vector4d(0.3, -0.2, 0.7, q4));
    EXPECT_NEAR(d.M(3, 3), 1.5 * 0.16 * 0.16, psmc::tol::few_ulps);
  }
}

TEST(ModelFiles, MasslessMovingLinkCarryingAFixedMassIsAccepted) {
  // the joint moves a massless link, but a link fixed to it has mass and inertia: valid
  const std::string hand = "<inertial><origin xyz=\"0 0 -0.05\"/><mass value=\"0.4\"/>"
                           "<inertia ixx=\"0.0004\" ixy=\"0\" ixz=\"0\" iyy=\"0.0004\" iyz=\"0\" izz=\"0.0002\"/></inertial>";
  const Model m = load_ok(forearm_as(kZeroInertial, fixed_link("forearm", "hand", "0 0 -0.32", hand)));
  EXPECT_NEAR(m.links[3].mass, 0.4, psmc::tol::few_ulps);
  EXPECT_NEAR(m.links[3].com.z(), -0.37, psmc::tol::few_ulps);
  // and so is a link with no <inertial> at all followed by the same hand
  EXPECT_NEAR(load_ok(forearm_as("", fixed_link("forearm", "hand", "0 0 -0.32", hand))).links[3].mass, 0.4, psmc::tol::few_ulps);
}

TEST(ModelFiles, MovingJointWithoutMassOrInertiaIsRejectedNamingTheJoint) {
  // massless forearm, nothing fixed to it, or only massless frames: M(q) would have a zero row
  for (const std::string& urdf : {forearm_as(kZeroInertial), forearm_as(""),
                                  forearm_as(kZeroInertial, fixed_link("forearm", "tool0", "0 0 -0.32", kZeroInertial))}) {
    EXPECT_THAT(load_error(urdf, kYaml),
                AllOf(HasSubstr("arm.urdf"), HasSubstr("joint 'elbow_flexion'"), HasSubstr("link 'forearm'"),
                      HasSubstr("no mass and no inertia"), HasSubstr("singular")));
  }
  // the same on a middle link: the upper arm without mass or inertia
  const std::string ua = "<inertial>\n      <origin xyz=\"0 0 -0.12\" rpy=\"0 0 0\"/>\n      <mass value=\"2.5\"/>\n"
                         "      <inertia ixx=\"0.020\" ixy=\"0\" ixz=\"0\" iyy=\"0.020\" iyz=\"0\" izz=\"0.004\"/>\n    </inertial>";
  EXPECT_THAT(load_error(edit(kUrdf, ua, kZeroInertial), kYaml),
              AllOf(HasSubstr("joint 'upper_arm_rotation'"), HasSubstr("singular")));
}

TEST(ModelFiles, PointMassOnTheLastJointsAxisIsRejectedAsSingularM) {
  // the forearm as a point mass on the elbow axis (y, through the joint origin): every per-body
  // check passes, but the elbow has no inertia about its axis at any pose
  EXPECT_THAT(load_error(forearm_as(point_mass("1.5", "0 0.1 0")), kYaml),
              AllOf(HasSubstr("arm.urdf"), HasSubstr("mass matrix M(q) is singular"), HasSubstr("joint 4 ('elbow_flexion')"),
                    HasSubstr("point mass on the axis")));
  // a massless tool frame after it does not change that
  EXPECT_THAT(load_error(forearm_as(point_mass("1.5", "0 0.1 0"), fixed_link("forearm", "tool0", "0 0 -0.32", kZeroInertial)), kYaml),
              HasSubstr("M(q) is singular"));
  // the same point mass off the axis is fine
  EXPECT_EQ(load_error(forearm_as(point_mass("1.5", "0 0.1 -0.05")), kYaml), "");
}

TEST(ModelFiles, EachLinkMustStillBePhysicallySane) {
  // a fixed link's own inertial is checked even though the merged body would be valid
  EXPECT_THAT(load_error(edit(kUrdf, "</robot>", fixed_link("forearm", "tip", "0 0 -0.32", point_mass("-0.1", "0 0 0")) + "</robot>"), kYaml),
              AllOf(HasSubstr("link 'tip'"), HasSubstr("<mass>"), HasSubstr(">= 0")));
  const std::string bad_I = "<inertial><mass value=\"0.2\"/><inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" "
                            "iyz=\"0\" izz=\"0.01\"/></inertial>";
  EXPECT_THAT(load_error(edit(kUrdf, "</robot>", fixed_link("forearm", "tip", "0 0 -0.32", bad_I) + "</robot>"), kYaml),
              AllOf(HasSubstr("link 'tip'"), HasSubstr("triangle inequality")));
  const std::string neg_I = "<inertial><mass value=\"0\"/><inertia ixx=\"-0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" "
                            "iyz=\"0\" izz=\"0.001\"/></inertial>";
  EXPECT_THAT(load_error(edit(kUrdf, "</robot>", fixed_link("forearm", "tool0", "0 0 -0.32", neg_I) + "</robot>"), kYaml),
              AllOf(HasSubstr("link 'tool0'"), HasSubstr("positive semi-definite")));
  // require_valid_model on a model built in code: a massless, inertia-free body is named
  Model m = io::load_default_robot();
  m.links[2].mass = 0.0;
  m.links[2].inertia.setZero();
  try {
    require_valid_model(m, 64);
    FAIL() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr("body 'upper_arm'"), HasSubstr("no mass and no inertia")));
  }
}

TEST(ModelFiles, CheckModelReportsEveryProblemAndRequireValidModelThrowsTheFirst) {
  // a valid model: no problem, and the reports are those of the separate checks
  const Model good = io::load_default_robot();
  const ModelReport ok = check_model(good, 256);
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(ok.uniqueness.max_dgdq_norm, check_uniqueness(good, 256).max_dgdq_norm);
  EXPECT_EQ(ok.uniqueness.samples, 256);
  EXPECT_EQ(ok.mass.ratio_min, check_mass_matrix(good, 256).ratio_min);
  const FastestMode fm = find_fastest_mode(good);
  EXPECT_EQ(ok.fastest.frequency, fm.frequency);
  EXPECT_EQ(ok.fastest.rate, fm.rate);
  EXPECT_EQ(ok.fastest.joint, fm.joint);
  EXPECT_NO_THROW(require_valid_model(good, 256));
  // three problems: every one is reported, in require_valid_model's order, and the dynamic
  // checks are not run on invalid values
  Model bad = good;
  bad.links[2].mass = 0.0;
  bad.links[2].inertia.setZero();
  bad.B[1] = 0.0;
  bad.q_min[3] = bad.q_max[3];
  const ModelReport r = check_model(bad, 256);
  ASSERT_EQ(r.problems.size(), 3u);
  EXPECT_THAT(r.problems[0], HasSubstr("no mass and no inertia"));
  EXPECT_THAT(r.problems[1], HasSubstr("joint 2 ('shoulder_abduction'): B must be > 0"));
  EXPECT_THAT(r.problems[2], HasSubstr("range must be finite with lower < upper"));
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.mass.samples, 0);
  EXPECT_EQ(r.uniqueness.samples, 0);
  EXPECT_EQ(r.fastest.samples, 0);
  try {
    require_valid_model(bad, 256);
    FAIL() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()), r.problems[0]);
  }
  // the uniqueness condition fails alone: its report is there with the message
  Model soft = good;
  soft.K_t.setConstant(5.0);
  const ModelReport u = check_model(soft, 256);
  ASSERT_EQ(u.problems.size(), 1u);
  EXPECT_THAT(u.problems[0], HasSubstr("not guaranteed unique"));
  EXPECT_FALSE(u.uniqueness.ok());
  EXPECT_TRUE(u.mass.ok());
  EXPECT_GT(u.fastest.samples, 0);
}
