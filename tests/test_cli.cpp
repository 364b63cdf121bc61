// The command line end to end (the built `psmc`, like test_exit_codes.cpp): --version, mistyped
// subcommands and options, option names in LQ messages, --set values named in messages, and
// --urdf/--actuators on run and analyze (docs/errors.md, section 1; README).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "psmc/control/lq_design.hpp"
#include "psmc/io/suggest.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"
#include "test_files.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kSource = PSMC_SOURCE_DIR;
const std::string kScenarios = kSource + "/scenarios";

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("psmc_cli_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// Runs `psmc ARGS`; returns the exit status (−1 if it did not exit normally), stdout and stderr.
int cli(const std::string& args, std::string& out, std::string& err) {
  const std::string tag = std::to_string(::getpid());
  const fs::path outf = fs::temp_directory_path() / ("psmc_cli_out_" + tag);
  const fs::path errf = fs::temp_directory_path() / ("psmc_cli_err_" + tag);
  const std::string cmd = std::string(PSMC_CLI) + " " + args + " > '" + outf.string() + "' 2> '" + errf.string() + "'";
  const int rc = std::system(cmd.c_str());
  out = psmc::test::read_file(outf);
  err = psmc::test::read_file(errf);
  fs::remove(outf);
  fs::remove(errf);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

int cli(const std::string& args, std::string& err) {
  std::string out;
  return cli(args, out, err);
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// ---- the edit distance behind "did you mean" ------------------------------------------------

TEST(Suggest, EditDistanceCountsInsertionsDeletionsSubstitutionsAndTranspositions) {
  using psmc::io::edit_distance;
  EXPECT_EQ(edit_distance("run", "run"), 0u);
  EXPECT_EQ(edit_distance("rn", "run"), 1u);         // insertion
  EXPECT_EQ(edit_distance("runn", "run"), 1u);       // deletion
  EXPECT_EQ(edit_distance("ran", "run"), 1u);        // substitution
  EXPECT_EQ(edit_distance("urn", "run"), 1u);        // adjacent transposition (Levenshtein: 2)
  EXPECT_EQ(edit_distance("--allow-unstabel", "--allow-unstable"), 1u);
  EXPECT_EQ(edit_distance("", "lq"), 2u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
}

TEST(Suggest, ClosestNameWithinMaxOfTwoAndAThirdOfTheLength) {
  using psmc::io::closest_name;
  const std::vector<std::string> subs = {"dynamics", "lq", "run", "paper", "analyze", "export-mjcf", "tune"};
  EXPECT_EQ(closest_name("rn", subs), "run");
  EXPECT_EQ(closest_name("anlyze", subs), "analyze");
  EXPECT_EQ(closest_name("export-mjfc", subs), "export-mjcf");
  EXPECT_EQ(closest_name("papr", subs), "paper");
  EXPECT_EQ(closest_name("frobnicate", subs), std::nullopt);
  // the threshold: 2 for short words, |word| / 3 for long ones
  EXPECT_EQ(closest_name("abcd", {"abxy"}), "abxy");          // distance 2 <= 2
  EXPECT_EQ(closest_name("abcd", {"axyz"}), std::nullopt);    // 3 > 2
  EXPECT_EQ(closest_name("abcdefghijkl", {"abcdefghwxyz"}), "abcdefghwxyz");  // 4 <= 12 / 3
  EXPECT_EQ(closest_name("abcdefghijkl", {"abcdefgvwxyz"}), std::nullopt);    // 5 > 12 / 3
  EXPECT_EQ(closest_name("rn", {"lq", "run"}), "run");                        // the closest, not the first
}

// ---- LQ design errors name their weight, for the option names ---------------------------------

TEST(LqDesignError, NamesTheWeightAndKeepsTheTextWithoutTheFunctionName) {
  using psmc::LqDesignError;
  using psmc::LqWeight;
  const Eigen::VectorXd K_t = Eigen::VectorXd::Constant(1, 100.0), D_t = Eigen::VectorXd::Constant(1, 1.0),
                        B = Eigen::VectorXd::Constant(1, 0.1);
  // the weight design_lq's failure is about, from its type, and the message after "design_lq: "
  const auto failure = [&](const std::function<void()>& design) -> std::pair<LqWeight, std::string> {
    try {
      design();
    } catch (const LqDesignError& e) {
      EXPECT_EQ(std::string(e.what()), "design_lq: " + e.text);
      return {e.weight, e.text};
    }
    ADD_FAILURE() << "no LqDesignError";
    return {LqWeight::none, ""};
  };
  psmc::LqWeights w;
  w.mu = -1;
  EXPECT_EQ(failure([&] { psmc::design_lq(K_t, D_t, B, w); }),
            std::pair(LqWeight::mu, std::string("mu = -1 must be >= 0 (degree of stability)")));
  w = {};
  w.r = 0;
  EXPECT_EQ(failure([&] { psmc::design_lq(K_t, D_t, B, w); }).first, LqWeight::r);
  EXPECT_EQ(failure([&] { psmc::design_lq(K_t, D_t, B, w); }).second.rfind("R is not positive definite", 0), 0u);
  w = {};
  w.q_phi = -1;
  EXPECT_EQ(failure([&] { psmc::design_lq(K_t, D_t, B, w); }).first, LqWeight::q);
  EXPECT_EQ(failure([&] { psmc::design_lq(K_t, D_t, B, w); }).second.rfind("Q is not positive semidefinite", 0), 0u);
  // not about a weight: the actuators
  EXPECT_EQ(failure([&] { psmc::design_lq(K_t, D_t, Eigen::VectorXd::Zero(1)); }).first, LqWeight::none);
  // an asymmetric Q or R of the general design
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(3, 3), R = Eigen::MatrixXd::Identity(1, 1);
  Q(0, 1) = 1.0;
  EXPECT_EQ(failure([&] { psmc::design_lq(K_t, D_t, B, Q, R, 1.0); }).first, LqWeight::q);
}

// ---- --set values named in messages (library) -------------------------------------------------

TEST(SetOrigin, AValueFromASetIsNamedByItNotByItsLine) {
  const std::string yaml = "name: s\nduration: 1\ncontroller:\n  T: 0.001\n";
  try {
    psmc::io::parse_scenario(yaml, "s.yaml", "", {"controller.T=abc"});
    FAIL() << "expected InputError";
  } catch (const psmc::InputError& e) {
    EXPECT_STREQ(e.what(), "s.yaml: --set controller.T=abc: controller.T: expected a number, got 'abc'");
  }
  // a list element set by index, then a nested key of a mapping given whole
  try {
    psmc::io::parse_scenario(yaml, "s.yaml", "", {"reference=[0, 0, 0, 0]", "reference.2=x"});
    FAIL() << "expected InputError";
  } catch (const psmc::InputError& e) {
    EXPECT_TRUE(has(e.what(), "s.yaml: --set reference.2=x: reference[2]: expected")) << e.what();
  }
  try {
    psmc::io::parse_scenario(yaml, "s.yaml", "", {"reference={all: {type: ramp, start: 1, end: 0.5, slope: 1}}"});
    FAIL() << "expected InputError";
  } catch (const psmc::InputError& e) {
    EXPECT_STREQ(e.what(),
                 "s.yaml: --set reference={all: {type: ramp, start: 1, end: 0.5, slope: 1}}: reference.all.end: must be >= start");
  }
  // a value of the file keeps its line and column, also when another key was set
  try {
    psmc::io::parse_scenario("name: s\nduration: x\n", "s.yaml", "", {"controller.T=0.001"});
    FAIL() << "expected InputError";
  } catch (const psmc::InputError& e) {
    EXPECT_STREQ(e.what(), "s.yaml: duration: expected a number, got 'x' (line 2, column 11)");
  }
}

// ---- the CLI ---------------------------------------------------------------------------------

TEST(Cli, VersionPrintsTheProjectVersion) {
  std::string out, err;
  EXPECT_EQ(cli("--version", out, err), 0) << err;
  EXPECT_EQ(out, std::string("psmc ") + PSMC_VERSION + "\n");
  EXPECT_TRUE(has(psmc::test::read_file(fs::path(kSource) / "CMakeLists.txt"), std::string("VERSION ") + PSMC_VERSION));
}

TEST(Cli, MistypedSubcommandGetsTheClosestNameAndExitsTwo) {
  std::string err;
  EXPECT_EQ(cli("rn " + kScenarios + "/step.yaml", err), 2);
  EXPECT_TRUE(has(err, "psmc: error: unknown subcommand 'rn', did you mean 'run'?")) << err;
  EXPECT_FALSE(has(err, "A subcommand is required")) << err;
  EXPECT_EQ(cli("anlyze " + kScenarios + "/step.yaml", err), 2);
  EXPECT_TRUE(has(err, "unknown subcommand 'anlyze', did you mean 'analyze'?")) << err;
  // nothing close: the valid names
  EXPECT_EQ(cli("frobnicate", err), 2);
  EXPECT_TRUE(has(err, "unknown subcommand 'frobnicate'; expected one of: dynamics, codegen, lq, run, paper, analyze, export-mjcf, tune, plot, sweep, render"))
      << err;
  EXPECT_EQ(cli("", err), 2);
  EXPECT_TRUE(has(err, "a subcommand is required: one of dynamics, codegen, lq, run")) << err;
}

TEST(Cli, MistypedOptionGetsTheClosestOptionOfTheSubcommandAndNothingRuns) {
  const fs::path d = fresh_dir("opt");
  std::string err;
  EXPECT_EQ(cli("run " + kScenarios + "/step.yaml --allow-unstabel --out '" + d.string() + "'", err), 2);
  EXPECT_TRUE(has(err, "psmc: error: unknown option '--allow-unstabel', did you mean '--allow-unstable'?")) << err;
  EXPECT_FALSE(has(err, "not expected")) << err;
  EXPECT_FALSE(fs::exists(d));  // refused before the run
  EXPECT_EQ(cli("lq --mu=2 --q-weigths 1,2,3", err), 2);
  EXPECT_TRUE(has(err, "unknown option '--q-weigths', did you mean '--q-weights'?")) << err;
  // the options of the subcommand in use, not of another one
  EXPECT_EQ(cli("paper --allow-unstabel", err), 2);
  EXPECT_TRUE(has(err, "did you mean '--allow-unstable'?")) << err;
  EXPECT_EQ(cli("paper --urdf a.urdf --actuators a.yaml", err), 2);
  EXPECT_TRUE(has(err, "unknown option '--urdf'; the options of 'psmc paper' are: --help, -h, --out, --force")) << err;
  EXPECT_EQ(cli("--verison", err), 2);
  EXPECT_TRUE(has(err, "unknown option '--verison', did you mean '--version'?")) << err;
  // a second positional is not a name: CLI11's own message
  EXPECT_EQ(cli("run " + kScenarios + "/step.yaml extra.yaml --out '" + d.string() + "'", err), 2);
  EXPECT_TRUE(has(err, "extra.yaml")) << err;
  fs::remove_all(d);
}

TEST(Cli, LqErrorsNameTheOptionNotTheFunction) {
  std::string err;
  EXPECT_EQ(cli("lq --mu -1", err), 2);
  EXPECT_TRUE(has(err, "psmc: error: --mu: mu = -1 must be >= 0 (degree of stability)")) << err;
  EXPECT_EQ(cli("lq --r 0", err), 2);
  EXPECT_TRUE(has(err, "psmc: error: --r: R is not positive definite")) << err;
  EXPECT_EQ(cli("lq --q-weights 0,0,0", err), 2);
  EXPECT_TRUE(has(err, "psmc: error: --q-weights: (Q^{1/2}, A_bar + mu I) is not detectable")) << err;
  EXPECT_EQ(cli("lq --mu 1e6", err), 2);
  EXPECT_TRUE(has(err, "psmc: error: --mu/--q-weights/--r: Riccati solution is inaccurate")) << err;
  EXPECT_EQ(cli("lq --mu nan", err), 2);
  EXPECT_TRUE(has(err, "--mu")) << err;
  for (const char* args : {"lq --mu -1", "lq --r 0", "lq --q-weights 0,0,0", "lq --mu 1e6"}) {
    cli(args, err);
    EXPECT_FALSE(has(err, "design_lq")) << args << ": " << err;
  }
  // from a scenario: the key of the weights
  EXPECT_EQ(cli("run " + kScenarios + "/step.yaml --set controller.lq.mu=1e15 --out '" + fresh_dir("lq").string() + "'", err), 2);
  EXPECT_TRUE(has(err, "step.yaml: controller.lq: (A_bar + mu I, F_bar) is not stabilisable")) << err;
  EXPECT_FALSE(has(err, "design_lq")) << err;
  fs::remove_all(fresh_dir("lq"));
}

TEST(Cli, BadSetValueNamesTheSet) {
  const fs::path d = fresh_dir("set");
  std::string err;
  EXPECT_EQ(cli("run " + kScenarios + "/step.yaml --set controller.T=abc --out '" + d.string() + "'", err), 2);
  EXPECT_TRUE(has(err, "step.yaml: --set controller.T=abc: controller.T: expected a number, got 'abc'")) << err;
  EXPECT_FALSE(has(err, "line 1, column")) << err;
  EXPECT_EQ(cli("analyze " + kScenarios + "/step.yaml --set duration=-1", err), 2);
  EXPECT_TRUE(has(err, "--set duration=-1: duration: must be a finite time > 0 [s]")) << err;
  fs::remove_all(d);
}

// Hand-tuned gains for sea6 (stable at this pose: the guard checks them before the run) and
// sea6_step's start pose on the compact4 step scenario: the robot comes from the files, the rest
// from the scenario and the --set values
std::string sea6_on_step() {
  return " --urdf " + kSource + "/models/sea6.urdf --actuators " + kSource + "/models/sea6.yaml" +
         " --set 'controller.K_P=[635, 1080, 268, 4, 1.5, 0.12]' --set 'controller.K_D=[63, 108, 27, 0.4, 0.15, 0.012]'"
         " --set 'controller.D_a=[36, 36, 18, 0.05, 0.05, 0.05]' --set 'initial.q=[0, -1.2, 1.4, -1.77, -1.5708, 0]'"
         " --set 'reference=[0, -1.2, 1.4, -1.77, -1.5708, 0]' --set duration=0.2";
}

TEST(Cli, RunWithUrdfAndActuatorsReplacesTheScenarioRobot) {
  const fs::path d = fresh_dir("urdf");
  std::string out, err;
  ASSERT_EQ(cli("run " + kScenarios + "/step.yaml --out '" + d.string() + "'" + sea6_on_step(), out, err), 0) << err;
  EXPECT_TRUE(has(out, "step: psmc(discrete), 6 joints")) << out;
  std::ifstream csv(d / "step.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(std::count(header.begin(), header.end(), ',') + 1, 1 + 11 * 6) << header;
  EXPECT_TRUE(has(header, ",tau_m6")) << header;
  // the scenario's own robot is replaced too: sea6_step's 6-joint gains do not fit compact4
  EXPECT_EQ(cli("run " + kScenarios + "/sea6_step.yaml --urdf " + kSource + "/models/compact4.urdf --actuators " + kSource +
                    "/models/compact4.yaml --out '" + d.string() + "' --force",
                err),
            2);
  EXPECT_TRUE(has(err, "sea6_step.yaml: reference: expected 4 joint references (one per joint), got 6")) << err;
  fs::remove_all(d);
}

TEST(Cli, AnalyzeWithUrdfAndActuatorsAnalysesThatRobot) {
  std::string out, err;
  ASSERT_EQ(cli("analyze " + kScenarios + "/step.yaml" + sea6_on_step(), out, err), 0) << err;
  EXPECT_TRUE(has(out, "\"k\": 6")) << out.substr(0, 200);
}

TEST(Cli, RobotFileOptionsAreCheckedAndNamed) {
  const fs::path d = fresh_dir("urdfbad");
  std::string err;
  EXPECT_EQ(cli("run " + kScenarios + "/step.yaml --urdf /nonexistent/arm.urdf --actuators " + kSource +
                    "/models/compact4.yaml --out '" + d.string() + "'",
                err),
            2);
  EXPECT_TRUE(has(err, "psmc: error: --urdf: file not found: /nonexistent/arm.urdf")) << err;
  EXPECT_EQ(cli("analyze " + kScenarios + "/step.yaml --urdf " + kSource + "/models/compact4.urdf", err), 2);
  EXPECT_TRUE(has(err, "--urdf/--actuators: give both or neither")) << err;
  EXPECT_FALSE(fs::exists(d));
}

// ---- psmc plot and psmc analyze --clamp ---------------------------------------------------

TEST(Cli, PlotDrawsEveryFigureOfPlainNoisyAndInteractionRuns) {
  // each run folder: its figures, PNG and SVG, non-empty; an interaction run also its force figure
  for (auto [scenario, interaction] : {std::pair{"step.yaml", false}, {"noisy_step.yaml", false}, {"push.yaml", true}}) {
    const fs::path d = fresh_dir(std::string("plot_") + scenario);
    std::string out, err;
    ASSERT_EQ(cli("run " + kScenarios + "/" + scenario + " --set duration=1.5 --out '" + d.string() + "'", err), 0) << err;
    const std::string name = psmc::io::load_scenario(kScenarios + "/" + scenario).name;
    EXPECT_EQ(fs::exists(d / (name + "_force.csv")), interaction) << scenario;
    ASSERT_EQ(cli("plot '" + d.string() + "' --out '" + (d / "fig").string() + "'", out, err), 0) << err;
    std::vector<std::string> figures = {"positions", "qbar", "velocities", "torques"};
    if (interaction) figures.push_back("interaction");
    for (const std::string& f : figures)
      for (const char* ext : {".png", ".svg"}) {
        const fs::path p = d / "fig" / (name + "_" + f + ext);
        EXPECT_TRUE(fs::exists(p) && fs::file_size(p) > 1000) << p;
      }
    fs::remove_all(d);
  }
}

TEST(Cli, PlotOfAFolderWithoutARunIsBadInput) {
  const fs::path d = fresh_dir("plot_empty");
  fs::create_directories(d);
  std::string err;
  EXPECT_EQ(cli("plot '" + d.string() + "'", err), 2);
  EXPECT_TRUE(has(err, "no metrics.json")) << err;
  // a metrics.json whose runs have no log
  std::ofstream(d / "metrics.json") << "{\"schema_version\": 1, \"runs\": {\"gone\": {}}}\n";
  EXPECT_EQ(cli("plot '" + d.string() + "'", err), 2);
  EXPECT_TRUE(has(err, "no run whose log")) << err;
  EXPECT_EQ(cli("plot '" + (d / "missing").string() + "'", err), 2);
  EXPECT_TRUE(has(err, "not a directory")) << err;
  fs::remove_all(d);
}

TEST(Cli, AnalyzeClampReportsBothTorqueLoops) {
  std::string out, err;
  ASSERT_EQ(cli("analyze " + kScenarios + "/clamp.yaml --clamp --clamp-stiffness 1e4", out, err), 0) << err;
  EXPECT_TRUE(has(out, "\"clamped\"")) << out.substr(0, 300);
  EXPECT_TRUE(has(out, "\"torque_loop\": \"fl_lq\"")) << out.substr(0, 300);
  EXPECT_TRUE(has(out, "\"torque_loop\": \"passive\"")) << out.substr(0, 300);
  EXPECT_TRUE(has(out, "\"stiffness\": 10000")) << out.substr(0, 300);
  ASSERT_EQ(cli("analyze " + kScenarios + "/clamp.yaml --table --clamp", out, err), 0) << err;
  EXPECT_TRUE(has(out, "torque loop fl_lq: spectral radius")) << out;
  EXPECT_TRUE(has(out, "torque loop passive: spectral radius")) << out;
  EXPECT_TRUE(has(out, "UNSTABLE")) << out;
  EXPECT_EQ(cli("analyze " + kScenarios + "/clamp.yaml --clamp-stiffness -1", err), 2);
}

TEST(Cli, ExportedSceneHasTheObstaclesAndTheInitialStateAndLoadsInMujoco) {
  std::string wall, bare, err;
  ASSERT_EQ(cli("export-mjcf --scenario " + kScenarios + "/wall.yaml --set 'initial.q=[0.1, 0, 0, 0.3]'", wall, err), 0) << err;
  ASSERT_EQ(cli("export-mjcf", bare, err), 0) << err;
  // the wall as a visual geom, the viewing scene, the keyframe of the scenario's initial state
  EXPECT_TRUE(has(wall, "name=\"obstacle1\" type=\"box\"")) << wall;
  for (const char* part : {"name=\"floor\"", "<light", "name=\"overview\"", "name=\"front\"", "name=\"side\"", "name=\"top\""})
    EXPECT_TRUE(has(wall, part) && has(bare, part)) << part;
  EXPECT_FALSE(has(bare, "obstacle"));
  EXPECT_FALSE(has(bare, "<keyframe>"));
  const psmc::Scenario sc = psmc::io::load_scenario(kScenarios + "/wall.yaml", {"initial.q=[0.1, 0, 0, 0.3]"});
  psmc::sim::MjModelHandle a(wall, "wall.xml"), b(bare, "bare.xml");
  ASSERT_EQ(a.model->nkey, 1);
  const int k = sc.model.k;
  for (int i = 0; i < k; ++i) {
    EXPECT_EQ(a.model->key_qpos[a.index.q_qpos[i]], sc.x0[i]) << i;
    EXPECT_EQ(a.model->key_qpos[a.index.theta_qpos[i]], sc.x0[k + i]) << i;
    EXPECT_EQ(a.model->key_qvel[a.index.q_dof[i]], sc.x0[2 * k + i]) << i;
  }
  EXPECT_EQ(a.index.k, k);
  EXPECT_EQ(b.index.k, k);
  EXPECT_EQ(b.model->nkey, 0);
  EXPECT_EQ(mj_name2id(a.model, mjOBJ_CAMERA, "overview") >= 0, true);
}

TEST(Cli, SweepDrawsItsFigures) {
  // a Monte Carlo study on one grid axis: the metric per point, its CDF over the draws, the ok fraction
  const fs::path d = fresh_dir("sweep_plot");
  fs::create_directories(d);
  std::ofstream(d / "mc.yaml") << "name: mc\nscenario: " << kScenarios << "/step.yaml\nset: {duration: 0.4}\n"
                               << "grid:\n  controller.kind: [psmc, pd]\n"
                               << "monte_carlo:\n  draws: 3\n  seed: 3\n  plant_model:\n    B: {relative: 0.2}\n";
  std::string out, err;
  ASSERT_EQ(cli("sweep '" + (d / "mc.yaml").string() + "' --out '" + (d / "mc").string() + "' --plot rms_error_rad_1", out, err),
            0)
      << err;
  for (const char* f : {"plot_rms_error_rad_1", "plot_rms_error_rad_1_cdf", "plot_ok_fraction"})
    for (const char* ext : {".png", ".svg"}) {
      const fs::path p = d / "mc" / (std::string(f) + ext);
      EXPECT_TRUE(fs::exists(p) && fs::file_size(p) > 1000) << p;
    }
  // the shipped two-axis study: the heatmap; --no-plot draws nothing; an unknown metric is exit 2
  ASSERT_EQ(cli("sweep " + kSource + "/studies/lambda_sweep.yaml --set duration=0.3 --out '" + (d / "lam").string() + "'", out,
                err),
            0)
      << err;
  EXPECT_TRUE(fs::exists(d / "lam" / "plot_overshoot_pct_1.png"));
  ASSERT_EQ(cli("sweep " + kSource + "/studies/lambda_sweep.yaml --set duration=0.3 --no-plot --out '" + (d / "np").string() + "'",
                out, err),
            0)
      << err;
  EXPECT_FALSE(fs::exists(d / "np" / "plot_overshoot_pct_1.png"));
  EXPECT_EQ(cli("sweep " + kSource + "/studies/lambda_sweep.yaml --set duration=0.3 --plot nonsense --out '" +
                    (d / "lam").string() + "'",
                err),
            2);
  EXPECT_TRUE(has(err, "'nonsense' is not a column")) << err;
  // --versus needs a third or later axis: lambda_sweep has two, refused before any run
  EXPECT_EQ(cli("sweep " + kSource + "/studies/lambda_sweep.yaml --versus controller.kind=pd --out '" + (d / "vs").string() + "'",
                err),
            2);
  EXPECT_TRUE(has(err, "--versus") && has(err, "the study has none")) << err;
  EXPECT_FALSE(fs::exists(d / "vs"));
  fs::remove_all(d);
}

}  // namespace

// ---- psmc codegen ---------------------------------------------------------------------------

TEST(Cli, CodegenWritesTheCommittedKernelsAndRejectsBadInput) {
  // the built-in robot's kernels are the committed file (src/dynamics/compiled/compact4.inc)
  std::string out, err;
  ASSERT_EQ(cli("codegen --symbol compact4", out, err), 0) << err;
  EXPECT_EQ(out, psmc::test::read_file(kSource + "/src/dynamics/compiled/compact4.inc"));
  EXPECT_TRUE(has(err, "derived parameters")) << err;
  // --out writes the same text; sea6 from its files
  const fs::path dir = fresh_dir("codegen");
  fs::create_directories(dir);
  const std::string file = (dir / "sea6.inc").string();
  ASSERT_EQ(cli("codegen --urdf " + kSource + "/models/sea6.urdf --actuators " + kSource +
                    "/models/sea6.yaml --symbol sea6 --out " + file, err),
            0)
      << err;
  EXPECT_EQ(psmc::test::read_file(file), psmc::test::read_file(kSource + "/src/dynamics/compiled/sea6.inc"));
  // a symbol that is not a C++ identifier names the option; no file is written
  EXPECT_EQ(cli("codegen --symbol 7arm --out " + (dir / "bad.cpp").string(), err), 2) << err;
  EXPECT_TRUE(has(err, "--symbol")) << err;
  EXPECT_FALSE(fs::exists(dir / "bad.cpp"));
  fs::remove_all(dir);
}
