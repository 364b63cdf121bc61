// Studies (docs/studies.md): the study file, the runs of a grid × Monte Carlo draws, and the
// sweep over oneTBB threads with one atomically written row per run.
#include "psmc/experiments/study.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/errors.hpp"
#include "psmc/experiments/loop_guard.hpp"
#include "psmc/experiments/scenario.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/io/files.hpp"
#include "psmc/io/json.hpp"
#include "psmc/io/yaml_util.hpp"
#include "psmc/sim/lanes.hpp"
#include "psmc/sim/plant.hpp"

namespace psmc {

namespace fs = std::filesystem;

long Study::points() const {
  long n = 1;
  for (const StudyAxis& a : grid) n *= static_cast<long>(a.values.size());
  return n;
}

const std::vector<std::string>& study_keys() {
  static const std::vector<std::string> keys = {"name", "description", "scenario", "set", "grid", "monte_carlo"};
  return keys;
}

const std::vector<std::string>& perturbable_keys() {
  static const std::vector<std::string> keys = {"K_t",  "D_t",   "B",  "D_m", "Gamma", "motor_torque_limit",
                                                "motor_speed_limit", "motor_speed_knee", "link_mass",
                                                "link_com", "link_inertia"};
  return keys;
}

namespace {

// One-line YAML text of a node (the value of a --set assignment).
std::string yaml_text(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

// A dotted key whose first part is a scenario key (the rest the scenario reader checks).
void check_scenario_key(const io::YamlCursor& at, const std::string& key) {
  const std::string top = key.substr(0, key.find('.'));
  const auto& keys = io::scenario_keys();
  if (top.empty() || std::find(keys.begin(), keys.end(), top) == keys.end())
    at.fail("'" + key + "' is not a scenario key; expected a dotted key starting with one of: " + join(keys));
}

// A CSV field: quoted when it holds a separator, a quote or a line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
// null (unset) as an empty cell, like a non-finite value
std::string num(const std::optional<double>& v) { return num(v.value_or(std::nan(""))); }

// Uniform in [0, 1) from 53 bits of a word.
double unit(std::uint64_t x) { return static_cast<double>(x >> 11) * 0x1.0p-53; }

}  // namespace

Study parse_study(const std::string& yaml_text_in, const std::string& name, const std::string& base_dir) {
  const io::YamlCursor root = io::load_yaml_string(yaml_text_in, name);
  root.require_map();
  root.only_keys(study_keys());
  Study st;
  st.file = name;
  st.name = root.has("name") ? root["name"].as_string() : fs::path(name).stem().string();
  if (st.name.empty()) root["name"].fail("expected a non-empty name");
  const io::YamlCursor sc = root.required("scenario");
  const fs::path p(sc.as_string());
  st.scenario = p.is_absolute() || base_dir.empty() ? p.string() : (fs::path(base_dir) / p).lexically_normal().string();
  if (!fs::is_regular_file(st.scenario))
    sc.fail("file not found: " + st.scenario + " (expected a scenario file, relative to the study file)");
  if (root.has("set")) {
    const io::YamlCursor s = root["set"];
    s.require_map();
    for (const auto& kv : s.node) {
      const std::string key = kv.first.as<std::string>();
      check_scenario_key(s[key], key);
      st.sets.push_back(key + "=" + yaml_text(kv.second));
    }
  }
  if (root.has("grid")) {
    const io::YamlCursor g = root["grid"];
    g.require_map();
    for (const auto& kv : g.node) {
      const std::string key = kv.first.as<std::string>();
      const io::YamlCursor a = g[key];
      check_scenario_key(a, key);
      if (!a.node.IsSequence() || a.node.size() == 0) a.fail("expected a non-empty list of values");
      StudyAxis axis{key, {}};
      for (std::size_t i = 0; i < a.node.size(); ++i) axis.values.push_back(yaml_text(a.node[i]));
      for (const StudyAxis& other : st.grid)
        if (other.key == key) a.fail("the axis is given twice");
      st.grid.push_back(std::move(axis));
    }
  }
  if (root.has("monte_carlo")) {
    const io::YamlCursor mc = root["monte_carlo"];
    mc.require_map();
    mc.only_keys({"draws", "seed", "plant_model"});
    st.monte_carlo = true;
    st.draws = mc.required("draws").as_int();
    if (st.draws < 1) mc["draws"].fail("must be an integer >= 1");
    if (mc.has("seed")) {
      const int seed = mc["seed"].as_int();
      if (seed < 0) mc["seed"].fail("must be an integer >= 0");
      st.seed = static_cast<std::uint64_t>(seed);
    }
    const io::YamlCursor pm = mc.required("plant_model");
    pm.require_map();
    pm.only_keys(perturbable_keys());
    for (const auto& kv : pm.node) {
      const std::string key = kv.first.as<std::string>();
      const io::YamlCursor c = pm[key];
      c.require_map();
      c.only_keys({"relative", "distribution"});
      StudyPerturbation pert{key, c.required("relative").as_finite(), Distribution::uniform};
      if (!(pert.relative >= 0)) c["relative"].fail("must be a finite fraction >= 0 (0.2: +-20 %)");
      if (c.has("distribution")) {
        const std::string d = c["distribution"].as_string();
        if (d == "uniform") pert.distribution = Distribution::uniform;
        else if (d == "normal") pert.distribution = Distribution::normal;
        else c["distribution"].fail("expected uniform or normal, got '" + d + "'");
      }
      if (pert.distribution == Distribution::uniform && pert.relative >= 1)
        c["relative"].fail("must be < 1 for a uniform draw (the factor 1 - r must stay > 0)");
      st.perturbations.push_back(pert);
    }
    if (st.perturbations.empty()) pm.fail("expected at least one parameter to perturb");
  }
  return st;
}

Study load_study(const std::string& path, const std::vector<std::string>& extra_sets) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open the study file");
  std::stringstream ss;
  ss << in.rdbuf();
  Study st = parse_study(ss.str(), path, fs::path(path).parent_path().string());
  st.sets.insert(st.sets.end(), extra_sets.begin(), extra_sets.end());
  return st;
}

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t run_seed(std::uint64_t seed, long run) { return splitmix64(seed ^ static_cast<std::uint64_t>(run)); }

namespace {

// A draw's factor as its override writes it (round-trips: %.17g)
std::string factor_text(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", f);
  return buf;
}

}  // namespace

StudyRun study_run(const Study& study, long run, int k) {
  StudyRun r;
  r.run = run;
  r.point = run / study.draws;
  r.draw = static_cast<int>(run % study.draws);
  r.overrides = study.sets;
  // the point's axis values, the last axis fastest
  r.axis_values.resize(study.grid.size());
  long rest = r.point;
  for (std::size_t a = study.grid.size(); a-- > 0;) {
    const auto n = static_cast<long>(study.grid[a].values.size());
    r.axis_values[a] = study.grid[a].values[static_cast<std::size_t>(rest % n)];
    rest /= n;
  }
  for (std::size_t a = 0; a < study.grid.size(); ++a) r.overrides.push_back(study.grid[a].key + "=" + r.axis_values[a]);
  if (!study.monte_carlo) return r;
  // the draws: a SplitMix64 sequence from the run's seed, perturbation by perturbation, joint by joint
  std::uint64_t state = run_seed(study.seed, run);
  auto next = [&state]() { return unit(state = splitmix64(state)); };
  r.factors.resize(static_cast<Eigen::Index>(study.perturbations.size()), k);
  for (std::size_t i = 0; i < study.perturbations.size(); ++i) {
    const StudyPerturbation& p = study.perturbations[i];
    std::string scale;
    for (int j = 0; j < k; ++j) {
      double f;
      if (p.distribution == Distribution::uniform) {
        f = 1.0 + p.relative * (2.0 * next() - 1.0);
      } else {
        // Box–Muller: z = sqrt(−2 ln u1) cos(2π u2), u1 in (0, 1]
        const double u1 = 1.0 - next(), u2 = next();
        f = 1.0 + p.relative * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
      }
      r.factors(static_cast<Eigen::Index>(i), j) = f;
      scale += (j ? ", " : "") + factor_text(f);
    }
    r.overrides.push_back("plant_model." + p.key + "={scale: [" + scale + "]}");
  }
  return r;
}

namespace {

const char* const kJointMetrics[] = {"overshoot_pct",       "rise_time_s",         "settling_time_s",
                                     "rms_error_rad",       "peak_tau_m",          "peak_tau_m_commanded",
                                     "saturated_samples",   "peak_dtau_m",         "peak_dq_after_event",
                                     "dq_sign_changes_after_event", "tau_m_chatter_amplitude"};
constexpr int kJointMetricCount = sizeof kJointMetrics / sizeof kJointMetrics[0];

// The cells of one joint's metrics, in kJointMetrics order (null: empty).
std::vector<std::string> joint_cells(const JointMetrics& m) {
  const double nan = std::nan("");
  return {num(m.overshoot_pct), num(m.rise_time_s), num(m.settling_time_s), num(m.rms_error_rad), num(m.peak_tau_m),
          num(m.peak_tau_m_commanded), num(static_cast<double>(m.saturated_samples)), num(m.peak_dtau_m),
          num(m.peak_dq_after_event),
          num(m.dq_sign_changes_after_event ? static_cast<double>(m.dq_sign_changes_after_event.value_or(0)) : nan),
          num(m.tau_m_chatter_amplitude)};
}

// The resolved study as JSON (study.json's "study", and what the fingerprint hashes).
std::string study_json(const Study& st) {
  std::string s = "{\"name\": " + io::json_string(st.name) + ", \"file\": " + io::json_string(st.file) +
                  ", \"scenario\": " + io::json_string(st.scenario) + ", \"set\": [";
  for (std::size_t i = 0; i < st.sets.size(); ++i) s += (i ? ", " : "") + io::json_string(st.sets[i]);
  s += "], \"grid\": [";
  for (std::size_t a = 0; a < st.grid.size(); ++a) {
    s += std::string(a ? ", " : "") + "{\"key\": " + io::json_string(st.grid[a].key) + ", \"values\": [";
    for (std::size_t i = 0; i < st.grid[a].values.size(); ++i) s += (i ? ", " : "") + io::json_string(st.grid[a].values[i]);
    s += "]}";
  }
  s += "], \"points\": " + std::to_string(st.points()) + ", \"draws\": " + std::to_string(st.draws) +
       ", \"runs\": " + std::to_string(st.runs());
  if (st.monte_carlo) {
    s += ", \"monte_carlo\": {\"seed\": " + std::to_string(st.seed) + ", \"plant_model\": [";
    for (std::size_t i = 0; i < st.perturbations.size(); ++i) {
      const StudyPerturbation& p = st.perturbations[i];
      s += std::string(i ? ", " : "") + "{\"key\": " + io::json_string(p.key) + ", \"relative\": " +
           io::json_number(p.relative) + ", \"distribution\": \"" +
           (p.distribution == Distribution::uniform ? "uniform" : "normal") + "\"}";
    }
    s += "]}";
  }
  return s + "}";
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// FNV-1a 64 of the text, in hex.
std::string fingerprint(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001b3ULL;
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string run_file(const std::string& dir, long run) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "/runs/%05ld.csv", run);
  return dir + buf;
}

// The directory for this study: created, or resumed (same fingerprint), or refused / cleared.
void prepare_study_directory(const std::string& dir, const std::string& key, bool force) {
  io::ensure_directory(dir);
  const std::string key_file = dir + "/study.key";
  const bool empty = fs::is_empty(dir);
  const bool same = fs::exists(key_file) && read_file(key_file) == key + "\n";
  if (!empty && !same) {
    if (!force)
      throw InputError("", "--out " + dir,
                       fs::exists(key_file) ? "holds the results of another study (or of this one changed); use another "
                                              "directory or --force to replace them"
                                            : "is not empty and holds no study; use an empty directory or --force");
    // only what a sweep writes is removed
    fs::remove_all(dir + "/runs");
    for (const char* f : {"results.csv", "study.json", "study.key"}) fs::remove(dir + "/" + f);
  }
  io::ensure_directory(dir + "/runs");
  if (!same) io::write_text_atomically(key_file, key + "\n");
}

// The study's fingerprint in DIR/study.key: the resolved study and the scenario's text.
std::string study_key(const std::string& resolved, const std::string& scenario_text) {
  return fingerprint(resolved + "\n" + scenario_text);
}

}  // namespace

StudyPlan plan_study(const Study& study, int threads) {
  StudyPlan plan;
  plan.study = study;
  plan.resolved = study_json(study);
  plan.scenario_text = read_file(study.scenario);
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  // every grid point's scenario read and checked, and its nominal loop guarded, before any run
  const long P = study.points();
  std::vector<std::optional<Scenario>> points(static_cast<std::size_t>(P));
  std::vector<bool> stable(static_cast<std::size_t>(P), true);
  std::vector<std::string> point_error(static_cast<std::size_t>(P));
  constexpr int k_unknown = 0;  // no perturbation: the joint count is not needed
  // the grid alone (its run p is point p, unperturbed)
  Study grid_only = study;
  grid_only.monte_carlo = false;
  grid_only.draws = 1;
  grid_only.perturbations.clear();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<long>(0, P, 1), [&](const tbb::blocked_range<long>& range) {
      for (long p = range.begin(); p < range.end(); ++p) {
        const auto i = static_cast<std::size_t>(p);
        try {
          // the point without perturbation: the scenario, the study's sets and the axes
          points[i] = io::parse_scenario(plan.scenario_text, study.scenario, fs::path(study.scenario).parent_path().string(),
                                         study_run(grid_only, p, k_unknown).overrides);
          stable[i] = check_loop_guard(*points[i]).stable;
        } catch (const Error& e) {
          point_error[i] = e.what();
        }
      }
    }, tbb::simple_partitioner());
  });
  for (long p = 0; p < P; ++p)
    if (!point_error[static_cast<std::size_t>(p)].empty()) {
      const std::vector<std::string>& axes = study_run(grid_only, p, k_unknown).axis_values;
      std::string where;
      for (std::size_t a = 0; a < axes.size(); ++a) where += (a ? ", " : "") + study.grid[a].key + "=" + axes[a];
      throw InputError(study.file, "grid point " + std::to_string(p) + (where.empty() ? "" : " (" + where + ")"),
                       point_error[static_cast<std::size_t>(p)]);
    }
  const int k = plan.k = points[0]->model.k;
  for (long p = 1; p < P; ++p)
    if (points[static_cast<std::size_t>(p)]->model.k != k)
      throw InputError(study.file, "grid", "every grid point must have a robot of the same number of joints");
  for (const Interaction& it : points[0]->interaction.items) plan.interactions.push_back(it.name);
  for (long p = 0; p < P; ++p) {
    const auto i = static_cast<std::size_t>(p);
    StudyPlan::Point pt{std::move(*points[i]), stable[i], nullptr, nullptr};
    // a grid point's plant is every run's: its automatic RK4 sub-steps chosen once, as the plant
    // would choose them (a perturbed plant chooses its own in each run)
    IntegratorOptions& ig = pt.scenario.sim.plant.integrator;
    if (!study.monte_carlo && ig.method == Integrator::rk4 && pt.scenario.sim.plant.kind == PlantKind::own)
      ig = resolve_integrator(pt.scenario.plant(), pt.scenario.controller.T, ig);
    // the perturbed plants are checked against the point's plant's samples (once per distinct plant)
    if (study.monte_carlo && pt.stable) pt.plant_check = scaled_model_check(pt.scenario.plant());
    // and their automatic RK4 sub-steps against the point's plant's poses (ScaledSubsteps: the
    // same count as the plant's own choice, mostly without its eigenvalue problems)
    if (study.monte_carlo && pt.stable && ig.method == Integrator::rk4 && ig.substeps == 0)
      pt.plant_substeps = scaled_substeps(pt.scenario.plant());
    plan.points.push_back(std::move(pt));
  }

  // the header: run, place, status, the axes, the factors, the metrics per joint and per interaction
  std::string& header = plan.header = "run,point,draw,status";
  for (const StudyAxis& a : study.grid) header += "," + csv_field(a.key);
  for (const StudyPerturbation& p : study.perturbations)
    for (int j = 1; j <= k; ++j) header += "," + p.key + "_scale_" + std::to_string(j);
  for (int m = 0; m < kJointMetricCount; ++m)
    for (int j = 1; j <= k; ++j) header += std::string(",") + kJointMetrics[m] + "_" + std::to_string(j);
  for (const std::string& name : plan.interactions) header += "," + csv_field("peak_force_N_" + name) + "," + csv_field("impulse_Ns_" + name);
  return plan;
}

namespace {

// The scenario file's tree for a run's document: parsed once per thread and study, and each run
// a deep copy (YAML::Clone, a fraction of a parse's cost). Nodes from the file lose their line and
// column in the copy; the file itself was read with them when the study was planned.
io::YamlCursor scenario_document(const StudyPlan& plan) {
  thread_local std::string text, name;
  thread_local YAML::Node parsed;
  thread_local bool have = false;
  if (!have || text != plan.scenario_text || name != plan.study.scenario) {
    have = false;
    parsed = io::load_yaml_string(plan.scenario_text, plan.study.scenario).node;
    text = plan.scenario_text;
    name = plan.study.scenario;
    have = true;
  }
  return {YAML::Clone(parsed), plan.study.scenario, "", nullptr};
}

}  // namespace

Scenario study_scenario(const StudyPlan& plan, const StudyRun& r) {
  const StudyPlan::Point& point = plan.points.at(static_cast<std::size_t>(r.point));
  Scenario sc = point.scenario;
  if (!plan.study.monte_carlo) return sc;
  // the run's document (the scenario and every override of the run, as `psmc run --set` reads it):
  // the perturbed plant_model of the point's nominal model, and the plant's rest state
  io::YamlCursor root = scenario_document(plan);
  // the sets and axes from their text; the draws' "plant_model.KEY={scale: [f1, …]}" (the last
  // overrides, study_run) as the nodes YAML reads from that text (the same scalars), unparsed
  const std::size_t draws = plan.study.perturbations.size();
  for (std::size_t i = 0; i + draws < r.overrides.size(); ++i) io::apply_override(root, r.overrides[i]);
  for (std::size_t i = 0; i < draws; ++i) {
    YAML::Node scale(YAML::NodeType::Sequence);
    for (Eigen::Index j = 0; j < r.factors.cols(); ++j) scale.push_back(factor_text(r.factors(static_cast<Eigen::Index>(i), j)));
    YAML::Node value(YAML::NodeType::Map);
    value["scale"] = scale;
    io::apply_override(root, "plant_model." + plan.study.perturbations[i].key, value);
  }
  root.sets = std::make_shared<const std::vector<std::string>>(r.overrides);
  sc.plant_model = io::plant_model_from_yaml(root["plant_model"], sc.model, point.plant_check.get());
  sc.x0 = io::initial_state_from_yaml(root, sc.plant());
  // the plant's automatic sub-steps (auto_substeps of the perturbed plant), given to it explicitly
  IntegratorOptions& ig = sc.sim.plant.integrator;
  if (point.plant_substeps && ig.method == Integrator::rk4 && ig.substeps == 0 && sc.controller.T > 0.0)
    ig.substeps = point.plant_substeps->substeps(sc.plant(), sc.controller.T);
  return sc;
}

Scenario study_scenario(const StudyPlan& plan, long run) { return study_scenario(plan, study_run(plan.study, run, plan.k)); }

namespace {

// One run's row of results.csv from its status and result (none: the metric cells empty).
std::string study_row_text(const StudyPlan& plan, const StudyRun& r, const std::string& status,
                           const std::optional<ScenarioResult>& res) {
  const int k = plan.k;
  std::string row = std::to_string(r.run) + "," + std::to_string(r.point) + "," + std::to_string(r.draw) + "," + status;
  for (const std::string& v : r.axis_values) row += "," + csv_field(v);
  for (Eigen::Index i = 0; i < r.factors.rows(); ++i)
    for (int j = 0; j < k; ++j) row += "," + num(r.factors(i, j));
  if (res && static_cast<int>(res->metrics.joints.size()) == k) {
    // metric-major like the header
    std::vector<std::string> cells(static_cast<std::size_t>(kJointMetricCount * k));
    for (int j = 0; j < k; ++j) {
      const std::vector<std::string> one = joint_cells(res->metrics.joints[static_cast<std::size_t>(j)]);
      for (int m = 0; m < kJointMetricCount; ++m) cells[static_cast<std::size_t>(m * k + j)] = one[static_cast<std::size_t>(m)];
    }
    for (const std::string& c : cells) row += "," + c;
  } else {
    row += std::string(static_cast<std::size_t>(kJointMetricCount * k), ',');
  }
  for (std::size_t i = 0; i < plan.interactions.size(); ++i) {
    const bool have = res && res->interaction && i < res->interaction->items.size();
    row += "," + (have ? num(res->interaction->items[i].peak_force_N) : std::string());
    row += "," + (have ? num(res->interaction->items[i].impulse_Ns) : std::string());
  }
  return row;
}

}  // namespace

std::vector<StudyRow> study_rows(const StudyPlan& plan, const std::vector<long>& runs, const std::atomic<bool>* stop) {
  const std::size_t n = runs.size();
  std::vector<StudyRow> out(n);
  std::vector<StudyRun> rs;
  const auto t0 = std::chrono::steady_clock::now();
  // each run's scenario (a run whose scenario cannot be made is invalid)
  std::vector<std::optional<Scenario>> scs(n);
  std::vector<std::optional<ScenarioResult>> res(n);
  for (std::size_t i = 0; i < n; ++i) {
    rs.push_back(study_run(plan.study, runs[i], plan.k));
    if (!plan.points.at(static_cast<std::size_t>(rs[i].point)).stable) {
      out[i].status = "refused";  // the guard on the nominal loop (docs/stability.md)
      continue;
    }
    try {
      Scenario sc = study_scenario(plan, rs[i]);
      sc.sim.keep_log = false;
      sc.sim.keep_trace = false;
      sc.sim.stop = stop;
      scs[i] = std::move(sc);
    } catch (const Error& e) {
      out[i].status = "invalid";
      out[i].message = e.what();
    }
  }
  // the runs, those in SIMD lanes together (run_scenarios)
  std::vector<const Scenario*> todo;
  std::vector<std::size_t> where;
  for (std::size_t i = 0; i < n; ++i)
    if (scs[i]) todo.push_back(&*scs[i]), where.push_back(i);
  try {
    std::vector<ScenarioResult> done = run_scenarios(todo);
    for (std::size_t j = 0; j < where.size(); ++j) res[where[j]] = std::move(done[j]);
  } catch (const Error&) {
    // one of them cannot start (its controller does not validate or design): each on its own, its
    // row as in any batch; the one that fails again fails through run_scenario, whose message
    // names the scenario's key
    for (std::size_t j = 0; j < where.size(); ++j) {
      try {
        try {
          res[where[j]] = std::move(run_scenarios({todo[j]}).front());
        } catch (const Error&) {
          res[where[j]] = run_scenario(*todo[j]);
        }
      } catch (const Error& e) {
        out[where[j]].status = "invalid";
        out[where[j]].message = e.what();
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    StudyRow& o = out[i];
    if (res[i]) {
      if (res[i]->sim.health().interrupted) {
        o.interrupted = true;  // not recorded: run again on resume
        continue;
      }
      o.status = to_string(res[i]->sim.health().status);
      o.sim_time_s = res[i]->sim.wall_time_s;
    }
    o.row = study_row_text(plan, rs[i], o.status, res[i]);
  }
  // the runs' tasks overlap (lanes): each row is given an equal share of the whole
  const double task = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (StudyRow& o : out) o.task_time_s = task / static_cast<double>(n);
  return out;
}

StudyRow study_row(const StudyPlan& plan, long run, const std::atomic<bool>* stop) {
  return study_rows(plan, {run}, stop).front();
}

std::vector<std::string> open_study_directory(const StudyPlan& plan, const std::string& dir, bool force) {
  prepare_study_directory(dir, study_key(plan.resolved, plan.scenario_text), force);
  // the runs recorded by an earlier sweep of this study
  const long R = plan.study.runs();
  std::vector<std::string> rows(static_cast<std::size_t>(R));
  for (long r = 0; r < R; ++r) {
    const std::string f = run_file(dir, r);
    std::string row = fs::exists(f) ? read_file(f) : std::string();
    if (!row.empty() && row.back() == '\n' && row.rfind(std::to_string(r) + ",", 0) == 0) {
      row.pop_back();
      rows[static_cast<std::size_t>(r)] = row;
    }
  }
  return rows;
}

void record_study_row(const std::string& dir, long run, const std::string& row) {
  io::write_text_atomically(run_file(dir, run), row + "\n");
}

StudySummary write_study_results(const StudyPlan& plan, const std::string& dir, const std::vector<std::string>& rows,
                                 StudySummary sum, int threads) {
  const long R = plan.study.runs();
  sum.runs = R;
  sum.ok = sum.faulted = sum.diverged = sum.refused = sum.invalid = 0;
  sum.interrupted = static_cast<long>(rows.size()) != R;
  for (const std::string& row : rows) {
    if (row.empty()) {
      sum.interrupted = true;
      continue;
    }
    // the status is the fourth field
    std::size_t c = 0;
    for (int i = 0; i < 3; ++i) c = row.find(',', c) + 1;
    const std::string s = row.substr(c, row.find(',', c) - c);
    (s == "ok" ? sum.ok : s == "faulted" ? sum.faulted : s == "diverged" ? sum.diverged : s == "refused" ? sum.refused : sum.invalid)++;
  }
  if (sum.interrupted) return sum;
  std::string csv = plan.header + "\n";
  for (const std::string& row : rows) csv += row + "\n";
  io::write_text_atomically(dir + "/results.csv", csv);
  const long ran = R - sum.reused;
  std::string js = "{\n  \"study\": " + plan.resolved + ",\n  \"joints\": " + std::to_string(plan.k) + ",\n  \"counts\": {\"ok\": " +
                   std::to_string(sum.ok) + ", \"faulted\": " + std::to_string(sum.faulted) + ", \"diverged\": " +
                   std::to_string(sum.diverged) + ", \"refused\": " + std::to_string(sum.refused) + ", \"invalid\": " +
                   std::to_string(sum.invalid) + "},\n  \"timings\": {\"threads\": " + std::to_string(threads) +
                   ", \"runs_this_sweep\": " + std::to_string(ran) + ", \"reused\": " + std::to_string(sum.reused) +
                   ", \"wall_time_s\": " + io::json_number(sum.wall_time_s) + ", \"task_time_s\": " +
                   io::json_number(sum.task_time_s) + ", \"sim_time_s\": " + io::json_number(sum.sim_time_s) +
                   ", \"overhead_fraction\": " +
                   io::json_number(sum.sim_time_s > 0 ? (sum.task_time_s - sum.sim_time_s) / sum.sim_time_s : 0.0) +
                   ", \"lanes\": \"" + (lanes_enabled() ? lane_isa() : "off") + "\"}\n}\n";
  io::write_text_atomically(dir + "/study.json", js);
  return sum;
}

StudySummary run_study(const Study& study, const std::string& dir, const StudyOptions& opt) {
  // the directory is checked before the points are read (a refused one costs nothing)
  prepare_study_directory(dir, study_key(study_json(study), read_file(study.scenario)), opt.force);
  return run_study(plan_study(study, opt.threads), dir, opt);
}

StudySummary run_study(const StudyPlan& plan, const std::string& dir, const StudyOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  auto seconds_since = [](std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<std::string> rows = open_study_directory(plan, dir, opt.force);
  const long R = plan.study.runs();
  StudySummary sum;
  std::vector<long> todo;
  for (long r = 0; r < R; ++r) {
    if (rows[static_cast<std::size_t>(r)].empty()) todo.push_back(r);
    else ++sum.reused;
  }
  tbb::task_arena arena(opt.threads > 0 ? opt.threads : tbb::task_arena::automatic);
  std::mutex mu;
  StudyProgress prog;
  prog.total = R;
  prog.done = prog.reused = sum.reused;
  arena.execute([&] {
    // tasks of kLaneWidth runs: those that run in SIMD lanes go together (study_rows)
    const std::size_t chunk = static_cast<std::size_t>(kLaneWidth);
    const std::size_t tasks = (todo.size() + chunk - 1) / chunk;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tasks, 1), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t t = range.begin(); t < range.end(); ++t) {
        if (opt.stop && opt.stop->load()) return;
        const std::vector<long> runs(todo.begin() + static_cast<long>(t * chunk),
                                     todo.begin() + static_cast<long>(std::min(todo.size(), (t + 1) * chunk)));
        std::vector<StudyRow> rows_here = study_rows(plan, runs, opt.stop);
        for (std::size_t i = 0; i < runs.size(); ++i) {
          const long run = runs[i];
          StudyRow& r = rows_here[i];
          if (r.interrupted) return;
          const auto t_record = std::chrono::steady_clock::now();
          record_study_row(dir, run, r.row);
          r.task_time_s += seconds_since(t_record);
          std::lock_guard<std::mutex> lock(mu);
          if (!r.message.empty()) std::fprintf(stderr, "psmc sweep: run %ld invalid: %s\n", run, r.message.c_str());
          rows[static_cast<std::size_t>(run)] = std::move(r.row);
          ++prog.done;
          if (r.status != "ok") ++prog.not_ok;
          sum.task_time_s += r.task_time_s;
          sum.sim_time_s += r.sim_time_s;
          prog.elapsed_s = seconds_since(t_start);
          if (opt.progress) opt.progress(prog);
        }
      }
    }, tbb::simple_partitioner());
  });
  sum.wall_time_s = seconds_since(t_start);
  return write_study_results(plan, dir, rows, sum,
                             opt.threads > 0 ? opt.threads : arena.max_concurrency());
}

}  // namespace psmc
