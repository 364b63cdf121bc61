// plant_model: (docs/scenarios.md): a plant robot apart from the controller's. The same model as
// plant gives the same run bit for bit; a perturbed one changes the run and not the controller;
// bad keys are named.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"

namespace {

using namespace psmc;

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";
const std::string kBase =
    "controller: {kind: psmc, lambda: 0.1}\nreference: {all: {type: step, time: 0.05, size: 0.3}}\nduration: 0.3\n";

Scenario parse(const std::string& extra, const std::vector<std::string>& sets = {}) {
  return io::parse_scenario(kBase + extra, "plant.yaml", kScenarios, sets);
}

void expect_rejected(const std::string& extra, std::initializer_list<const char*> needles,
                     const std::vector<std::string>& sets = {}) {
  try {
    parse(extra, sets);
    FAIL() << "accepted:\n" << extra;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("plant.yaml"), std::string::npos) << msg;
    for (const char* n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "missing '" << n << "' in: " << msg;
  }
}

void expect_same_params(const ControllerParams& a, const ControllerParams& b) {
  EXPECT_EQ(a.K_P, b.K_P);
  EXPECT_EQ(a.K_D, b.K_D);
  EXPECT_EQ(a.K_I, b.K_I);
  EXPECT_EQ(a.D_a, b.D_a);
  EXPECT_EQ(a.lambda, b.lambda);
  EXPECT_EQ(a.Gamma, b.Gamma);
  EXPECT_EQ(a.T, b.T);
}

TEST(PlantModel, EqualToTheModelGivesTheSameRunBitForBit) {
  const Scenario nominal = parse("");
  EXPECT_FALSE(nominal.plant_model.has_value());
  const Scenario same = parse("plant_model: {B: {scale: 1}, link_mass: {scale: 1}, link_inertia: {scale: 1}}\n");
  ASSERT_TRUE(same.plant_model.has_value());
  EXPECT_EQ(same.plant().B, nominal.model.B);
  const ScenarioResult a = run_scenario(nominal), b = run_scenario(same);
  ASSERT_GT(a.sim.log.rows, 100);
  ASSERT_EQ(a.sim.log.rows, b.sim.log.rows);
  EXPECT_TRUE(a.sim.log.values == b.sim.log.values);  // bit-identical, not within a tolerance
}

TEST(PlantModel, PerturbedPlantChangesTheRunNotTheController) {
  // away from q = 0, where gravity needs no spring deflection (g(0) = 0 on compact4)
  const std::string initial = "initial: {q: [0, 0.2, 0.2, 0]}\n";
  const Scenario nominal = parse(initial);
  const Scenario pert = parse(initial +
      "plant_model: {B: {scale: 1.3}, K_t: {scale: [0.9, 0.9, 1.1, 1.1]}, link_mass: {scale: 1.2},\n"
      "              link_inertia: {scale: 1.2}, link_com: {scale: 1.1}}\n");
  ASSERT_TRUE(pert.plant_model.has_value());
  // the controller's model and parameters are the nominal ones
  EXPECT_EQ(pert.model.B, nominal.model.B);
  EXPECT_EQ(pert.model.K_t, nominal.model.K_t);
  EXPECT_EQ(pert.model.links[1].mass, nominal.model.links[1].mass);
  expect_same_params(pert.controller, nominal.controller);
  // the plant's are scaled
  EXPECT_EQ(pert.plant().B, (nominal.model.B * 1.3).eval());
  EXPECT_DOUBLE_EQ(pert.plant().K_t[0], 0.9 * nominal.model.K_t[0]);
  EXPECT_DOUBLE_EQ(pert.plant().K_t[3], 1.1 * nominal.model.K_t[3]);
  for (int i = 0; i < nominal.model.k; ++i) {
    const Link& l = pert.plant().links[static_cast<std::size_t>(i)];
    const Link& l0 = nominal.model.links[static_cast<std::size_t>(i)];
    EXPECT_DOUBLE_EQ(l.mass, 1.2 * l0.mass);
    EXPECT_TRUE(l.inertia.isApprox(1.2 * l0.inertia));
    EXPECT_TRUE(l.com.isApprox(1.1 * l0.com));
  }
  // the run starts at the plant's rest (its K_t and masses hold the links against gravity)
  EXPECT_EQ(pert.x0.head(4), nominal.x0.head(4));
  EXPECT_NE(pert.x0.segment(4, 4), nominal.x0.segment(4, 4));
  const ScenarioResult a = run_scenario(nominal), b = run_scenario(pert);
  ASSERT_EQ(a.sim.log.rows, b.sim.log.rows);
  EXPECT_EQ(b.sim.health().status, RunStatus::ok);
  const long last = a.sim.log.rows / 3;
  const int q2 = SimLog::column(1, 1);
  EXPECT_GT(std::abs(a.sim.log.at(last, q2) - b.sim.log.at(last, q2)), 1e-6);
}

TEST(PlantModel, SetValuesAndSetOverrides) {
  const Scenario sc = parse(
      "plant_model:\n  link_mass: [1, 2, 3, 4]\n  D_m: 0.5\n"
      "  link_com: [[0, 0, 0.1], [0, 0, 0.2], [0, 0, 0.1], [0, 0, 0.05]]\n"
      "  link_inertia: [[0.01, 0, 0, 0.02, 0, 0.03], [0.01, 0.001, 0, 0.01, 0, 0.01],"
      " [0.01, 0, 0, 0.01, 0, 0.01], [0.01, 0, 0, 0.01, 0, 0.01]]\n");
  const Model& p = sc.plant();
  EXPECT_EQ(p.links[2].mass, 3.0);
  EXPECT_EQ(p.D_m, Eigen::VectorXd::Constant(4, 0.5));
  EXPECT_EQ(p.links[1].com, Eigen::Vector3d(0, 0, 0.2));
  EXPECT_EQ(p.links[0].inertia(1, 1), 0.02);
  EXPECT_EQ(p.links[0].inertia(2, 2), 0.03);
  EXPECT_EQ(p.links[1].inertia(0, 1), 0.001);
  EXPECT_EQ(p.links[1].inertia(1, 0), 0.001);
  EXPECT_NE(sc.model.links[2].mass, 3.0);
  // the same through --set (as a study perturbs a plant)
  const Scenario s2 = parse("", {"plant_model.B={scale: 2}"});
  EXPECT_EQ(s2.plant().B, (2.0 * s2.model.B).eval());
}

TEST(PlantModel, BadKeysAreNamed) {
  expect_rejected("plant_model: {urdf: x.urdf}\n", {"plant_model", "urdf"});
  expect_rejected("plant_model: {B: {scale: -1}}\n", {"plant_model.B.scale", ">= 0"});
  expect_rejected("plant_model: {B: {factor: 2}}\n", {"plant_model.B", "factor"});
  expect_rejected("plant_model: {K_t: [1, 2]}\n", {"plant_model.K_t", "expected 4"});
  expect_rejected("plant_model: {link_com: [[0, 0, 0]]}\n", {"plant_model.link_com", "one per link"});
  expect_rejected("plant_model: {link_inertia: [[1], [1], [1], [1]]}\n", {"plant_model.link_inertia[0]", "6"});
  expect_rejected("plant_model: {link_mass: -1}\n", {"plant_model", "plant model is invalid"});
  expect_rejected("plant_model: 3\n", {"plant_model"});
  expect_rejected("", {"--set plant_model.B", "scale"}, {"plant_model.B={scale: abc}"});
}

TEST(PlantModel, RunCommandLogsThePlantsTransmissionTorque) {
  // psmc run streams its log through its own recorder: τ_t = K_t (θ − q) + D_t (θ̇ − q̇) of the plant
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("psmc_test_plant_model_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "pmrun.yaml").string();
  { std::ofstream(file) << kBase << "plant_model: {K_t: {scale: 1.5}}\n"; }
  const std::string cmd = std::string(PSMC_CLI) + " run " + file + " --out " + (dir / "out").string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(dir / "out" / "pmrun.csv");
  std::string header, line;
  std::getline(in, header);
  std::map<std::string, std::size_t> col;
  {
    std::stringstream ss(header);
    std::size_t i = 0;
    for (std::string name; std::getline(ss, name, ',');) col[name] = i++;
  }
  for (int r = 0; r <= 150; ++r) ASSERT_TRUE(std::getline(in, line));
  std::vector<double> v;
  {
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
  }
  fs::remove_all(dir);
  const Model nominal = parse("").model;
  const double defl = v[col.at("theta2")] - v[col.at("q2")], rate = v[col.at("dtheta2")] - v[col.at("dq2")];
  const double tau_t = v[col.at("tau_t2")];
  const double plant = 1.5 * nominal.K_t[1] * defl + nominal.D_t[1] * rate;
  const double nom = nominal.K_t[1] * defl + nominal.D_t[1] * rate;
  ASSERT_GT(std::abs(tau_t), 0.1);
  EXPECT_NEAR(tau_t, plant, 1e-4 * std::abs(plant) + 1e-6);
  EXPECT_GT(std::abs(tau_t - nom), 0.1 * std::abs(tau_t));
}

}  // namespace
