// The MuJoCo plant (docs/mujoco.md): with contacts off, our plant and MuJoCo's, driven by
// the same controller on the paper scenarios, agree to ≤ 1e-6 rad over the whole run (RK4 at
// the same step in both); the external torque hook acts identically on both; `plant: mujoco`
// runs through load_scenario + run_scenario; `psmc export-mjcf` writes a model MuJoCo loads.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <vector>

#include "psmc/errors.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "psmc/sim/mujoco/mujoco_plant.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/loop_guard.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";

// max |a − b| over every sample and joint of the link positions of two runs.
double max_dq(const SimResult& a, const SimResult& b) {
  EXPECT_EQ(a.trace.q.rows(), b.trace.q.rows());
  return (a.trace.q - b.trace.q).cwiseAbs().maxCoeff();
}

// RK4 options with two sub-steps per sample (compact4's automatic choice at 1 ms).
IntegratorOptions two_substeps() {
  IntegratorOptions o;
  o.substeps = 2;
  return o;
}

bool all_finite(const SimResult& r) { return r.trace.q.allFinite() && r.trace.tau_m.allFinite() && r.x_final.allFinite(); }

// Runs a scenario file on both plants (sets applied to both) and returns max |Δq| [rad].
double agreement(const std::string& file, const std::vector<std::string>& sets, const std::string& label) {
  std::vector<std::string> mj_sets = sets;
  mj_sets.push_back("plant=mujoco");
  const Scenario own = io::load_scenario(kScenarios + "/" + file, sets);
  const Scenario mj = io::load_scenario(kScenarios + "/" + file, mj_sets);
  EXPECT_EQ(own.sim.plant.kind, PlantKind::own);
  EXPECT_EQ(mj.sim.plant.kind, PlantKind::mujoco);
  const ScenarioResult a = run_scenario(own);
  const ScenarioResult b = run_scenario(mj);
  EXPECT_TRUE(all_finite(a.sim)) << label;
  EXPECT_TRUE(all_finite(b.sim)) << label;
  EXPECT_EQ(b.sim.faults, 0u) << label;
  EXPECT_TRUE(std::isfinite(b.metrics.joints.at(0).rms_error_rad)) << label;
  const double d = max_dq(a.sim, b.sim);
  // the figure for docs/mujoco.md
  std::cout << "[ agreement ] " << label << ": max |dq| = " << d << " rad over " << a.sim.trace.samples()
            << " samples\n";
  return d;
}

TEST(MujocoPlant, AgreesWithOurPlantOnThePaperScenarios) {
  for (const char* file : {"step.yaml", "sine.yaml"})
    for (const char* kind : {"psmc", "pd", "tomei"}) {
      const std::string label = std::string(file) + " " + kind;
      EXPECT_LE(agreement(file, {std::string("controller.kind=") + kind}, label), tol::plant_agreement) << label;
    }
}

TEST(MujocoPlant, AgreementDetectsAModelMismatch) {
  // the same comparison with MuJoCo's rotor inertia 1e-3 relative off must fail the bound
  Scenario own = io::load_scenario(kScenarios + "/step.yaml");
  Scenario mj = own;
  mj.sim.plant.kind = PlantKind::mujoco;
  mj.model.B *= 1.001;
  EXPECT_GT(max_dq(run_scenario(own).sim, run_scenario(mj).sim), 10 * tol::plant_agreement);
}

TEST(MujocoPlant, AgreementNeedsTheSameStep) {
  // MuJoCo at one step per sample against ours at two: a different integration, visibly so
  Scenario own = io::load_scenario(kScenarios + "/step.yaml");
  Scenario mj = own;
  own.sim.plant.integrator.substeps = 1;
  mj.sim.plant.integrator.substeps = 1;
  mj.sim.plant.kind = PlantKind::mujoco;
  const double same = max_dq(run_scenario(own).sim, run_scenario(mj).sim);
  EXPECT_LE(same, tol::plant_agreement);
  own.sim.plant.integrator.substeps = 4;
  const double different = max_dq(run_scenario(own).sim, run_scenario(mj).sim);
  std::cout << "[ agreement ] step psmc, 1 vs 1 substeps: " << same << ", 4 vs 1: " << different << " rad\n";
  EXPECT_GT(different, 100 * same);
}

// τ_ext of a one-sided stiff stop on joint 2 at 0.3 rad (force continuous at contact) and a 5 N m push on joint 3 during
// [1.0001, 1.2001) s (edges between the RK4 stage times); counts its calls.
struct Interaction {
  long calls = 0;
  void operator()(double t, const VecRef& x, Eigen::Ref<Eigen::VectorXd> tau) {
    ++calls;
    tau.setZero();
    const double pen = x[1] - 0.3;
    if (pen > 0) tau[1] = -2000.0 * pen * (1.0 + 0.5 * x[8 + 1]);  // Hunt–Crossley: continuous at contact
    if (t >= 1.0001 && t < 1.2001) tau[2] = 5.0;
  }
};

TEST(MujocoPlant, ExternalTorqueActsTheSameOnBothPlants) {
  Scenario own = io::load_scenario(kScenarios + "/step.yaml");
  Scenario mj = own;
  mj.sim.plant.kind = PlantKind::mujoco;
  auto hook_own = std::make_shared<Interaction>();
  auto hook_mj = std::make_shared<Interaction>();
  const ScenarioResult a = run_scenario(own, [hook_own](double t, const VecRef& x, Eigen::Ref<Eigen::VectorXd> tau) {
    (*hook_own)(t, x, tau);
  });
  const ScenarioResult b = run_scenario(mj, [hook_mj](double t, const VecRef& x, Eigen::Ref<Eigen::VectorXd> tau) {
    (*hook_mj)(t, x, tau);
  });
  // 4 stages per RK4 step, 2 steps per sample, 3000 samples
  EXPECT_EQ(hook_mj->calls, 4L * 2 * 3000);
  EXPECT_EQ(hook_own->calls, hook_mj->calls);
  // the stop really blocks joint 2 (its reference is 0.5 rad) on both
  const long last = a.sim.trace.samples() - 1;
  EXPECT_LT(a.sim.trace.q(last, 1), 0.36);
  EXPECT_LT(b.sim.trace.q(last, 1), 0.36);
  const ScenarioResult free_run = run_scenario(own);
  EXPECT_GT(free_run.sim.trace.q(last, 1), 0.45);
  const double d = max_dq(a.sim, b.sim);
  std::cout << "[ agreement ] step psmc with a stop and a push: max |dq| = " << d << " rad\n";
  EXPECT_LE(d, tol::plant_agreement);
}

TEST(MujocoPlant, HookErrorsAreRethrownAfterTheStep) {
  const Model model = io::load_default_robot();
  MujocoPlant plant(model, two_substeps());
  plant.set_external_torque([](double, const VecRef&, Eigen::Ref<Eigen::VectorXd>) { throw Error("hook failed"); });
  Eigen::VectorXd x = equilibrium_state(model, Eigen::VectorXd::Zero(4));
  EXPECT_THROW(plant.advance(0.0, 1e-3, Eigen::VectorXd::Zero(4), x), Error);
  // the plant stays usable
  plant.set_external_torque({});
  plant.advance(0.0, 1e-3, Eigen::VectorXd::Zero(4), x);
  EXPECT_TRUE(x.allFinite());
}

TEST(MujocoPlant, AdvanceDoesNotAllocate) {
  const Model model = io::load_default_robot();
  MujocoPlant plant(model, two_substeps());
  plant.set_external_torque([](double t, const VecRef& x, Eigen::Ref<Eigen::VectorXd> tau) {
    tau = -0.1 * x.segment(8, 4);
    tau[0] += t;
  });
  Eigen::VectorXd x = equilibrium_state(model, Eigen::VectorXd::Constant(4, 0.2));
  const Eigen::VectorXd tau_m = Eigen::VectorXd::Constant(4, 1.0);
  Eigen::internal::set_is_malloc_allowed(false);
  for (int n = 0; n < 10; ++n) plant.advance(n * 1e-3, 1e-3, tau_m, x);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(x.allFinite());
  EXPECT_NEAR(plant.handle().model->opt.timestep, 5e-4, psmc::tol::mujoco_timestep);
}

TEST(MujocoPlant, ABlownUpStateIsNaNNotASilentReset) {
  // MuJoCo resets mjData on a bad qvel/qacc and zeroes a bad ctrl; the plant reports NaN instead
  // (compact4 without its motor limits, so that the huge τ_m reaches MuJoCo unclamped)
  Model model = io::load_default_robot();
  model.tau_m_max.resize(0), model.dtheta_max.resize(0), model.dtheta_knee.resize(0);
  MujocoPlant plant(model, two_substeps());
  // MuJoCo's warnings would go to stderr and MUJOCO_LOG.TXT in the working directory: count them
  static int warnings = 0;
  warnings = 0;
  void (*saved)(const char*) = mju_user_warning;
  mju_user_warning = [](const char*) { ++warnings; };
  const Eigen::VectorXd rest = equilibrium_state(model, Eigen::VectorXd::Constant(4, 0.2));
  Eigen::VectorXd x = rest;
  plant.advance(0.0, 1e-3, Eigen::VectorXd::Constant(4, 1e14), x);
  EXPECT_TRUE(x.hasNaN());
  x = rest;
  x[12] = 1e12;  // θ̇_1 beyond MuJoCo's 1e10
  plant.advance(0.0, 1e-3, Eigen::VectorXd::Zero(4), x);
  EXPECT_TRUE(x.hasNaN());
  x = rest;
  plant.advance(0.0, 1e-3, Eigen::VectorXd::Zero(4), x);
  EXPECT_TRUE(x.allFinite());
  mju_user_warning = saved;
  EXPECT_EQ(warnings, 2);
}

TEST(MujocoPlant, HookSeesTheRk4StageTimesAndStates) {
  // MuJoCo's RK4 stages are classic RK4's: t, t + h/2, t + h/2, t + h per step, like FlexibleJointPlant
  const Model model = io::load_default_robot();
  MujocoPlant mj(model, two_substeps());
  FlexibleJointPlant own(model);
  std::vector<double> t_mj, t_own;
  t_mj.reserve(16);
  t_own.reserve(16);
  mj.set_external_torque([&t_mj](double t, const VecRef&, Eigen::Ref<Eigen::VectorXd> tau) {
    t_mj.push_back(t);
    tau.setZero();
  });
  own.set_external_torque([&t_own](double t, const VecRef&, Eigen::Ref<Eigen::VectorXd> tau) {
    t_own.push_back(t);
    tau.setZero();
  });
  Eigen::VectorXd x1 = equilibrium_state(model, Eigen::VectorXd::Constant(4, 0.2)), x2 = x1;
  mj.advance(0.5, 1e-3, Eigen::VectorXd::Constant(4, 1.0), x1);
  own.advance(0.5, 1e-3, Eigen::VectorXd::Constant(4, 1.0), x2);
  ASSERT_EQ(t_mj.size(), 8u);
  ASSERT_EQ(t_own.size(), 8u);
  const double expected[8] = {0.5, 0.50025, 0.50025, 0.5005, 0.5005, 0.50075, 0.50075, 0.501};
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(t_mj[i], expected[i], psmc::tol::few_ulps) << i;
    EXPECT_NEAR(t_own[i], expected[i], psmc::tol::few_ulps) << i;
  }
  EXPECT_LE((x1 - x2).cwiseAbs().maxCoeff(), psmc::tol::hook_run_agreement);
}

TEST(MujocoPlant, TheFactoryMakesThePlantOfItsKind) {
  const Model model = io::load_default_robot();
  PlantOptions opt;
  EXPECT_NE(dynamic_cast<FlexibleJointPlant*>(make_plant(model, opt).get()), nullptr);
  opt.kind = PlantKind::mujoco;
  EXPECT_NE(dynamic_cast<MujocoPlant*>(make_plant(model, opt).get()), nullptr);
  opt.integrator.substeps = -1;
  EXPECT_THROW(make_plant(model, opt), InputError);
}

TEST(MujocoPlant, DerivativeAgreesWithOurs) {
  // mj_forward's [q̇; θ̇; q̈; θ̈] against eq. (3)–(5) at states away from rest, with τ_ext
  const Model model = io::load_default_robot();
  MujocoPlant mj(model);
  FlexibleJointPlant own(model);
  const auto push = [](double t, const VecRef& x, Eigen::Ref<Eigen::VectorXd> tau) {
    tau = Eigen::VectorXd::LinSpaced(4, 1.0, 4.0) * (t + x[0]);
  };
  mj.set_external_torque(push);
  own.set_external_torque(push);
  Eigen::VectorXd x(16), tau_m(4), dx_mj(16), dx_own(16);
  for (int trial = 0; trial < 5; ++trial) {
    x = Eigen::VectorXd::LinSpaced(16, -0.4, 0.6 + 0.1 * trial);
    tau_m = Eigen::VectorXd::Constant(4, 0.5 * trial);
    mj.derivative(0.25 * trial, x, tau_m, dx_mj);
    own.derivative(0.25 * trial, x, tau_m, dx_own);
    EXPECT_LE((dx_mj - dx_own).cwiseAbs().maxCoeff(), tol::mujoco_rel * dx_own.cwiseAbs().maxCoeff()) << trial;
  }
}

TEST(MujocoPlant, TheStabilityAnalysisLinearisesTheScenariosPlant) {
  // the same loop on both plants: the same A_d to the plants' agreement, computed through MuJoCo
  Scenario own = io::load_scenario(kScenarios + "/step.yaml");
  Scenario mj = own;
  mj.sim.plant.kind = PlantKind::mujoco;
  StabilityOptions so;
  so.continuous = false;
  const StabilityReport a = analyze_scenario(own, so), b = analyze_scenario(mj, so);
  EXPECT_TRUE(a.sampled.stable);
  EXPECT_TRUE(b.sampled.stable);
  EXPECT_NEAR(a.sampled.spectral_radius, b.sampled.spectral_radius, tol::plant_agreement);
  ASSERT_EQ(a.sampled.jacobian.rows(), b.sampled.jacobian.rows());
  const double same = (a.sampled.jacobian - b.sampled.jacobian).cwiseAbs().maxCoeff();
  // MuJoCo's own integrator option (which our plant ignores) reaches the analysis
  mj.sim.plant.mujoco.integrator = "Euler";
  own.sim.plant.mujoco.integrator = "Euler";
  EXPECT_EQ(analyze_scenario(own, so).sampled.jacobian, a.sampled.jacobian);
  const double euler = (analyze_scenario(mj, so).sampled.jacobian - a.sampled.jacobian).cwiseAbs().maxCoeff();
  std::cout << "[ agreement ] A_d of step psmc, own vs MuJoCo RK4: " << same << ", vs MuJoCo Euler: " << euler << "\n";
  EXPECT_GT(euler, 100 * same);
}

TEST(MujocoPlant, RejectsWhatItDoesNotSupport) {
  const Model model = io::load_default_robot();
  // dopri5 on the MuJoCo plant
  SimOptions opt;
  opt.plant.kind = PlantKind::mujoco;
  opt.plant.integrator.method = Integrator::dopri5;
  EXPECT_THROW(Simulator(model, opt), InputError);
  EXPECT_THROW(make_plant(model, opt.plant), InputError);
  // a continuous-form controller on the MuJoCo plant
  opt.plant.integrator.method = Integrator::rk4;
  opt.duration = 0.01;
  Simulator sim(model, opt);
  ASSERT_NE(dynamic_cast<MujocoPlant*>(&sim.plant()), nullptr);
  ControllerParams p = default_params(model);
  p.form = ControllerParams::Form::continuous;
  auto c = make_controller(model, p);
  const Eigen::VectorXd x0 = equilibrium_state(model, Eigen::VectorXd::Zero(4));
  try {
    sim.run(*c, ReferenceTrajectory::zero(4), x0);
    FAIL() << "continuous form accepted on the MuJoCo plant";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("discrete"), std::string::npos) << e.what();
  }
  // the scenario file says so before running, naming the key
  for (const char* text : {"duration: 1\nplant: bullet\n", "duration: 1\nplant: mujoco\nintegrator: dopri5\n",
                           "duration: 1\nplant: mujoco\ncontroller: {form: continuous, lambda: 0.1}\n"}) {
    try {
      io::parse_scenario(text, "bad.yaml", kScenarios);
      FAIL() << "accepted:\n" << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("plant"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(io::parse_scenario("duration: 1\nplant: own\n", "ok.yaml", kScenarios).sim.plant.kind, PlantKind::own);
}

// Runs `psmc export-mjcf ARGS > file`, loads the file with mj_loadXML; null on failure.
mjModel* export_and_load(const std::string& args, const std::string& file) {
  const std::string cmd = std::string(PSMC_CLI) + " export-mjcf " + args + " > " + file;
  if (std::system(cmd.c_str()) != 0) return nullptr;
  char err[1000] = "";
  mjModel* m = mj_loadXML(file.c_str(), nullptr, err, sizeof(err));
  EXPECT_NE(m, nullptr) << err;
  return m;
}

TEST(MujocoPlant, ExportedMjcfLoadsInMuJoCo) {
  const std::string dir = (std::filesystem::temp_directory_path() / "psmc_test_export_mjcf").string();
  std::filesystem::create_directories(dir);
  const Model model = io::load_default_robot();
  // the default robot, and the same robot from its files
  for (const std::string& args : {std::string(""), "--urdf " + std::string(PSMC_SOURCE_DIR) + "/models/compact4.urdf --actuators " +
                                                      std::string(PSMC_SOURCE_DIR) + "/models/compact4.yaml"}) {
    mjModel* m = export_and_load(args, dir + "/arm.xml");
    ASSERT_NE(m, nullptr) << args;
    EXPECT_EQ(m->nq, 8);
    EXPECT_EQ(m->nu, 4);
    EXPECT_EQ(m->ntendon, 4);
    EXPECT_DOUBLE_EQ(m->opt.timestep, 5e-4);
    EXPECT_EQ(m->opt.integrator, mjINT_RK4);
    EXPECT_GT(m->ngeom, 0);  // visual geoms to look at
    mj_deleteModel(m);
  }
  // a scenario: its actuator overrides and its plant step
  // (a changed robot is not compact4: its gains are given, docs/gain_design.md)
  mjModel* m = export_and_load("--scenario " + kScenarios +
                                   "/step.yaml --set model.B=0.7 --set substeps=4 --set controller.K_P=200 "
                                   "--set controller.K_D=50 --set controller.D_a=20",
                               dir + "/sc.xml");
  ASSERT_NE(m, nullptr);
  const int th1 = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "theta1")];
  EXPECT_DOUBLE_EQ(m->dof_armature[th1], 0.7);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 2.5e-4);
  EXPECT_DOUBLE_EQ(m->tendon_stiffness[0], model.K_t[0]);
  mj_deleteModel(m);
  // bad input: exit status 2
  const int rc = std::system((std::string(PSMC_CLI) + " export-mjcf --scenario /nonexistent.yaml > /dev/null 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
