// Scenario files and the closed loop (docs/simulator.md): malformed input rejected before a
// run with the key named, --set overrides, determinism, RK4 vs the dopri5 reference on the
// paper's scenarios, discrete PSMC at T = 0.1 ms vs the continuous form, `psmc run` end to end.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "tolerances.hpp"

namespace {

using namespace psmc;

const std::string kScenarios = std::string(PSMC_SOURCE_DIR) + "/scenarios";

// Expects parse_scenario(text) to throw an InputError whose message contains every needle.
void expect_rejected(const std::string& text, std::initializer_list<const char*> needles,
                     const std::vector<std::string>& sets = {}) {
  try {
    io::parse_scenario(text, "bad.yaml", kScenarios, sets);
    FAIL() << "accepted:\n" << text;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.yaml"), std::string::npos) << msg;
    for (const char* n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "missing '" << n << "' in: " << msg;
  }
}

TEST(SimScenario, MalformedScenariosNameTheKey) {
  expect_rejected("duration: 1\nfoo: 2\n", {"foo", "unknown key"});
  expect_rejected("duration: -1\n", {"duration", "> 0"});
  expect_rejected("reference: [0, 0]\nduration: 1\n", {"reference", "expected 4 joint references"});
  expect_rejected("duration: abc\n", {"duration", "expected a number"});
  expect_rejected("duration: 1\ncontroller: {lambda: [1, 2]}\n", {"controller.lambda", "expected 4"});
  expect_rejected("duration: 1\ncontroller: {kind: pid}\n", {"controller.kind"});
  expect_rejected("duration: 1\nreference: {csv: missing.csv}\n", {"reference.csv", "not found"});
  expect_rejected("duration: 1\nreference: {all: {type: step, time: 0.1}}\n", {"reference.all", "size"});
  expect_rejected("duration: 1\nreference: {all: {type: wave}}\n", {"reference.all.type", "wave"});
  // infinite reference values are refused (they would only surface as a controller fault)
  expect_rejected("duration: 1\nreference: {all: {type: step, time: 0.1, size: .inf}}\n", {"reference.all.size", "finite"});
  expect_rejected("duration: 1\nreference: {all: {type: sine, amplitude: -.inf, frequency: 1}}\n", {"amplitude", "finite"});
  expect_rejected("duration: 1\nreference: {all: {type: piecewise, levels: [[0.5, .inf]]}}\n", {"levels", "finite"});
  expect_rejected("duration: 1\nreference: {all: .inf}\n", {"reference.all", "finite"});
  expect_rejected("duration: 1\nintegrator: euler\n", {"integrator", "rk4 or dopri5"});
  expect_rejected("duration: 1\nsubsteps: 0\n", {"substeps"});
  expect_rejected("duration: 1\nmodel: {B: [1, 2, 3]}\n", {"model.B", "expected 4"});
  expect_rejected("duration: 1\ninitial: {q: [0, 0]}\n", {"initial.q"});
  expect_rejected("duration: 1\nsensors: {motor_velocity_noise: -1}\n", {"sensors.motor_velocity_noise"});
  expect_rejected("duration: 1\nsensors: {delay: true}\ncontroller: {form: continuous}\n", {"sensors"});
  expect_rejected("duration: 1\noutput: {every: 0}\n", {"output.every"});
  expect_rejected("duration: 1\nevent: {time: 5}\n", {"event.time"});
  expect_rejected("{}\n", {"duration", "missing"});
  expect_rejected("duration: 1\n", {"--set"}, {"novalue"});
  expect_rejected("duration: 1\n", {"duration"}, {"duration=-2"});
}

TEST(SimScenario, ANameThatCannotNameTheOutputFilesIsRefusedBeforeTheRun) {
  // 200 bytes are accepted; 201 (or a control character) are refused at parse time
  const std::string base = "duration: 0.01\nname: ";
  EXPECT_NO_THROW(io::parse_scenario(base + std::string(io::kMaxScenarioName, 'n') + "\n", "ok.yaml", kScenarios));
  expect_rejected(base + std::string(io::kMaxScenarioName + 1, 'n') + "\n",
                  {"name", "expected at most 200 bytes (it names the output files), got 201"});
  expect_rejected(base + "\"a\\tb\"\n", {"name", "without control characters"});
}

TEST(SimScenario, EmptyFileAndDirectoryAreNamedAsSuch) {
  const auto dir = std::filesystem::temp_directory_path() / "psmc_test_empty";
  std::filesystem::create_directories(dir);
  const auto empty = dir / "empty.yaml";
  std::ofstream(empty) << "\n  \n";
  for (const auto& [path, needle] : {std::pair{empty.string(), "the file is empty"},
                                     std::pair{dir.string(), "is a directory"}}) {
    try {
      io::load_scenario(path);
      ADD_FAILURE() << "accepted " << path;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file, path);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(SimScenario, AnImpossibleLqDesignNamesTheScenarioFile) {
  // weights that parse but admit no LQ design (μ = 1e15 leaves every mode unstabilisable)
  const std::string path = kScenarios + "/step.yaml";
  const Scenario sc = io::load_scenario(path, {"controller.lq.mu=1e15"});
  try {
    run_scenario(sc);
    ADD_FAILURE() << "designed";
  } catch (const DesignError& e) {
    const std::string msg = e.what();
    // named by the scenario's key of the weights, not by the library function
    EXPECT_EQ(msg.rfind(path + ": controller.lq: ", 0), 0u) << msg;
    EXPECT_EQ(msg.find("design_lq"), std::string::npos) << msg;
    EXPECT_NE(msg.find("not stabilisable"), std::string::npos) << msg;
  }
}

TEST(SimScenario, PaperScenariosParseWithTheirEvents) {
  const Scenario step = io::load_scenario(kScenarios + "/step.yaml");
  EXPECT_EQ(step.name, "step");
  EXPECT_EQ(step.sim.duration, 3.0);
  EXPECT_EQ(step.metrics.event_time, 0.1);
  EXPECT_EQ(step.metrics.jump, Eigen::VectorXd::Constant(4, 0.5));
  const Scenario sine = io::load_scenario(kScenarios + "/sine.yaml");
  EXPECT_EQ(sine.metrics.event_time, 2.7);
  EXPECT_EQ(sine.metrics.jump, (Eigen::VectorXd(4) << 0, 0, 0.6, 0.6).finished());
  // --set overrides reach nested keys and list entries before validation
  const Scenario o = io::load_scenario(kScenarios + "/step.yaml",
                                       {"controller.lambda=0.5", "duration=1", "model.B=[0.6,0.6,0.3,0.3]",
                                        "name=other", "integrator=dopri5",
                                        // a changed robot is not compact4: its gains are given (docs/gain_design.md)
                                        "controller.K_P=[200,200,100,100]", "controller.K_D=[50,50,20,20]",
                                        "controller.D_a=[20,20,10,10]"});
  EXPECT_EQ(o.controller.lambda, Eigen::VectorXd::Constant(4, 0.5));
  EXPECT_EQ(o.sim.duration, 1.0);
  EXPECT_EQ(o.model.B[2], 0.3);
  EXPECT_EQ(o.name, "other");
  EXPECT_EQ(o.sim.plant.integrator.method, Integrator::dopri5);
  const Scenario s2 = io::load_scenario(kScenarios + "/sine.yaml", {"reference.0=0.2"});
  Reference r(4);
  s2.reference.at_sample(0, 1e-3, r);
  EXPECT_EQ(r.q_d[0], 0.2);
  // every shipped scenario parses
  for (const auto& f : std::filesystem::directory_iterator(kScenarios))
    if (f.path().extension() == ".yaml") {
      EXPECT_NO_THROW(io::load_scenario(f.path().string())) << f.path();
    }
}

TEST(SimScenario, RunsAreBitIdentical) {
  const Scenario sc = io::load_scenario(kScenarios + "/noisy_step.yaml", {"duration=0.5"});
  const ScenarioResult a = run_scenario(sc), b = run_scenario(sc);
  ASSERT_EQ(a.sim.log.values.size(), b.sim.log.values.size());
  EXPECT_EQ(std::memcmp(a.sim.log.values.data(), b.sim.log.values.data(), a.sim.log.values.size() * sizeof(double)), 0);
}

// Max |q_a − q_b| over every sample and joint.
double max_q_difference(const ScenarioResult& a, const ScenarioResult& b) {
  return (a.sim.trace.q - b.sim.trace.q).cwiseAbs().maxCoeff();
}

TEST(SimScenario, DefaultRk4MatchesTheDopri5ReferenceOnThePaperScenarios) {
  struct Case {
    const char* file;
    std::vector<std::string> sets;
  };
  const std::vector<Case> cases = {
      {"step.yaml", {}},
      {"step.yaml", {"controller.kind=pd"}},
      {"step.yaml", {"controller.lambda=1"}},
      {"step.yaml", {"controller.kind=tomei"}},
      {"sine.yaml", {}},
      {"sine.yaml", {"controller.kind=pd"}},
      {"sine.yaml", {"controller.kind=tomei"}},
  };
  for (const auto& c : cases) {
    const Scenario rk = io::load_scenario(kScenarios + "/" + c.file, c.sets);
    auto sets = c.sets;
    sets.insert(sets.end(), {"integrator=dopri5", "tolerances.abs=1e-12", "tolerances.rel=1e-12"});
    const Scenario dp = io::load_scenario(kScenarios + "/" + c.file, sets);
    const double d = max_q_difference(run_scenario(rk), run_scenario(dp));
    std::printf("%s %s: max |q_rk4 - q_dopri5| = %.3e rad\n", c.file, c.sets.empty() ? "" : c.sets[0].c_str(), d);
    EXPECT_LT(d, tol::rk4_vs_dopri5) << c.file;
  }
}

TEST(SimScenario, DiscretePsmcAtFastSamplingMatchesTheContinuousForm) {
  const std::vector<std::string> fast = {"controller.T=0.0001", "output.every=10"};
  const ScenarioResult disc = run_scenario(io::load_scenario(kScenarios + "/step.yaml", fast));
  auto cs = fast;
  cs.push_back("controller.form=continuous");
  const ScenarioResult cont = run_scenario(io::load_scenario(kScenarios + "/step.yaml", cs));
  const double d = max_q_difference(disc, cont);
  std::printf("step: discrete PSMC at T = 0.1 ms vs continuous form: max |dq| = %.3e rad\n", d);
  EXPECT_LT(d, tol::discrete_vs_continuous);
  EXPECT_EQ(disc.sim.faults, 0u);
  EXPECT_EQ(cont.sim.faults, 0u);
}

TEST(SimScenario, LogRowsFollowTheOutputRate) {
  const Scenario sc = io::load_scenario(kScenarios + "/step.yaml", {"duration=0.2", "output.every=10"});
  const ScenarioResult r = run_scenario(sc);
  EXPECT_EQ(r.sim.trace.samples(), 201);
  EXPECT_EQ(r.sim.log.rows, 21);
  EXPECT_DOUBLE_EQ(r.sim.log.at(20, 0), 0.2);
  EXPECT_EQ(r.sim.log.at(10, SimLog::column(2, 0)), 0.5);  // q_d3 at t = 0.1 s: the step is on
  EXPECT_EQ(r.sim.log.at(10, SimLog::column(0, 1)), r.sim.trace.q(100, 0));
}

// Two metric results field by field (exact: same samples, same arithmetic).
void expect_same_metrics(const RunMetrics& a, const RunMetrics& b) {
  ASSERT_EQ(a.joints.size(), b.joints.size());
  EXPECT_EQ(a.nr_iterations_max, b.nr_iterations_max);
  for (std::size_t j = 0; j < a.joints.size(); ++j) {
    const JointMetrics &x = a.joints[j], &y = b.joints[j];
    EXPECT_EQ(x.rms_error_rad, y.rms_error_rad);
    EXPECT_EQ(x.peak_tau_m, y.peak_tau_m);
    EXPECT_EQ(x.peak_dtau_m, y.peak_dtau_m);
    EXPECT_EQ(x.overshoot_pct, y.overshoot_pct);
    EXPECT_EQ(x.rise_time_s, y.rise_time_s);
    EXPECT_EQ(x.settling_time_s, y.settling_time_s);
    EXPECT_EQ(x.peak_dq_after_event, y.peak_dq_after_event);
    EXPECT_EQ(x.dq_sign_changes_after_event, y.dq_sign_changes_after_event);
    EXPECT_EQ(x.tau_m_chatter_amplitude, y.tau_m_chatter_amplitude);
  }
}

TEST(SimScenario, StreamedRunKeepsNoTraceAndGivesTheSameResults) {
  // metrics on the fly equal the metrics of the stored trace (every sample 0..N was fed), and a
  // run without trace and with its log streamed to a sink gives the same metrics and rows
  const Scenario sc = io::load_scenario(kScenarios + "/step.yaml", {"duration=2.5", "output.every=7"});
  const ScenarioResult full = run_scenario(sc);
  ASSERT_EQ(full.sim.trace.samples(), 2501);
  expect_same_metrics(full.metrics, compute_metrics(full.sim.trace, sc.metrics));
  for (const JointMetrics& m : full.metrics.joints) ASSERT_TRUE(m.overshoot_pct && m.rise_time_s && m.settling_time_s);
  Scenario lean = sc;
  std::vector<double> rows;
  lean.sim.keep_trace = false;
  lean.sim.keep_log = false;
  LogStreamRecorder stream(lean.model, lean.sim.log_every,
                           [&](const double* row, int cols) { rows.insert(rows.end(), row, row + cols); });
  lean.sim.recorders = {&stream};
  const ScenarioResult streamed = run_scenario(lean);
  EXPECT_EQ(streamed.sim.trace.samples(), 0);
  EXPECT_EQ(streamed.sim.log.rows, 0);
  EXPECT_TRUE(streamed.sim.log.values.empty());
  expect_same_metrics(full.metrics, streamed.metrics);
  EXPECT_EQ(streamed.sim.non_finite_samples, 0);
  ASSERT_EQ(rows.size(), full.sim.log.values.size());
  EXPECT_EQ(std::memcmp(rows.data(), full.sim.log.values.data(), rows.size() * sizeof(double)), 0);
  EXPECT_EQ(full.sim.log.rows, 2500 / 7 + 1);
}

TEST(SimScenario, CliRunWritesTheCsvAndMetrics) {
  const auto dir = std::filesystem::temp_directory_path() / "psmc_test_run";
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(PSMC_CLI) + " run " + kScenarios + "/step.yaml --out " + dir.string() +
                          " --set duration=0.5 --set name=short > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream csv(dir / "short.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.substr(0, 58), "t,qd1,q1,dq1,theta1,dtheta1,qbar1,p1,tau_r1,tau_t1,tau_m1,");
  EXPECT_NE(header.find("tau_m4"), std::string::npos);
  std::ifstream js(dir / "metrics.json");
  const std::string json((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
  for (const char* key : {"\"runs\"", "\"short\"", "overshoot_pct", "rise_time_s", "settling_time_s", "rms_error_rad",
                          "peak_tau_m", "peak_dtau_m", "peak_dq_after_event", "dq_sign_changes_after_event",
                          "tau_m_chatter_amplitude", "nr_iterations_max", "wall_time_s", "\"faults\": 0", "\"fault_names\": []",
                          "\"non_finite_samples\": 0"})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  // the CSV streamed during the run has the bytes io::write_csv gives for the same run in memory
  {
    const Scenario sc = io::load_scenario(kScenarios + "/step.yaml", {"duration=0.5", "name=short"});
    const ScenarioResult r = run_scenario(sc);
    const auto mem = dir / "in_memory.csv";
    io::write_csv(mem.string(), r.sim.log);
    std::ifstream a(dir / "short.csv", std::ios::binary), b(mem, std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
    const std::string sb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
    EXPECT_GT(sa.size(), 1000u);
    EXPECT_EQ(sa, sb);
  }
  // bad input: exit status 2, message on stderr names the key
  const std::string bad = std::string(PSMC_CLI) + " run " + kScenarios + "/step.yaml --set duration=-1 2>/dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
  std::filesystem::remove_all(dir);
}

}  // namespace

// A recorder of our own sees every sample once, in order, with the state the trace keeps.
class CountingRecorder final : public psmc::Recorder {
 public:
  long begins = 0, samples = 0, out_of_order = 0, N = -1;
  double T = 0, max_q_diff = 0, max_t_error = 0;
  const psmc::SampleTrace* trace = nullptr;
  std::vector<double> q1;
  void begin(const psmc::RunLayout& run) override {
    ++begins;
    N = run.last_sample;
    T = run.T;
  }
  void record(const psmc::SampleRecord& s) override {
    if (s.n != samples) ++out_of_order;
    max_t_error = std::max(max_t_error, std::abs(s.t - static_cast<double>(s.n) * T));
    q1.push_back(s.x[0]);
    ++samples;
  }
};

TEST(SimRecorders, ACallersRecorderSeesEverySampleInOrder) {
  using namespace psmc;
  Scenario sc = io::load_scenario(kScenarios + "/step.yaml", {"duration=0.5"});
  CountingRecorder rec;
  sc.sim.recorders = {&rec};
  const ScenarioResult r = run_scenario(sc);
  EXPECT_EQ(rec.begins, 1);
  EXPECT_EQ(rec.N, 500);
  EXPECT_EQ(rec.T, sc.controller.T);
  EXPECT_EQ(rec.samples, 501);
  EXPECT_EQ(rec.out_of_order, 0);
  EXPECT_EQ(rec.max_t_error, 0.0);
  ASSERT_EQ(r.sim.trace.samples(), 501);
  for (long n = 0; n < 501; ++n) ASSERT_EQ(rec.q1[static_cast<std::size_t>(n)], r.sim.trace.q(n, 0)) << n;
  // an exception from a recorder ends the run and reaches the caller
  struct Throwing final : Recorder {
    void record(const SampleRecord& s) override {
      if (s.n == 10) throw Error("recorder full");
    }
  } bad;
  sc.sim.recorders = {&bad};
  EXPECT_THROW(run_scenario(sc), Error);
}
