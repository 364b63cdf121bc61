// docs/units.md against real output: every CSV column and every metrics.json key that `psmc run`
// writes (the paper's step scenario, shortened; the wall interaction run) and every column of an
// interaction force CSV must be a row of the units table; metrics.json carries "schema_version": 1.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "psmc/experiments/interaction_report.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "psmc/experiments/study.hpp"
#include "test_files.hpp"

namespace {

namespace fs = std::filesystem;

// The rows of docs/units.md's table: file kind ("CSV log", "force CSV", "metrics.json") → names.
std::map<std::string, std::set<std::string>> units_table() {
  std::map<std::string, std::set<std::string>> rows;
  std::istringstream in(psmc::test::read_file(fs::path(PSMC_SOURCE_DIR) / "docs/units.md"));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| ", 0) != 0) continue;
    // cells between unescaped '|'
    std::vector<std::string> cells(1);
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '|' && line[i - 1] != '\\') cells.emplace_back();
      else cells.back() += line[i];
    }
    if (cells.size() < 4) continue;
    auto trim = [](std::string s) {
      const auto b = s.find_first_not_of(' '), e = s.find_last_not_of(' ');
      return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
    };
    const std::string file = trim(cells[0]), name = trim(cells[1]), unit = trim(cells[3]);
    if (name.size() < 3 || name.front() != '`' || name.back() != '`') continue;
    EXPECT_FALSE(unit.empty()) << "no unit for " << name;
    rows[file].insert(name.substr(1, name.size() - 2));
  }
  return rows;
}

// A CSV header's columns with a trailing joint or item number written as {i}: q3 → q{i}.
std::vector<std::string> header_patterns(const fs::path& csv) {
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  std::vector<std::string> out;
  std::stringstream ss(header);
  for (std::string c; std::getline(ss, c, ',');) {
    std::size_t e = c.size();
    while (e > 0 && std::isdigit(static_cast<unsigned char>(c[e - 1]))) --e;
    out.push_back(e < c.size() && e > 0 ? c.substr(0, e) + "{i}" : c);
  }
  return out;
}

// The key paths of a JSON document as docs/units.md writes them: "runs.NAME.joints[].joint"
// (a run's name is NAME, an array element []). Enough JSON for what JsonWriter writes.
class KeyPaths {
 public:
  explicit KeyPaths(std::string text) : s_(std::move(text)) { value(""); }
  std::set<std::string> paths;

 private:
  void ws() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  std::string string() {
    std::string out;
    ++i_;  // opening quote
    while (i_ < s_.size() && s_[i_] != '"') {
      if (s_[i_] == '\\') ++i_;
      out += s_[i_++];
    }
    ++i_;
    return out;
  }
  void value(const std::string& path) {
    ws();
    if (i_ >= s_.size()) return;
    if (s_[i_] == '{') {
      ++i_;
      ws();
      while (i_ < s_.size() && s_[i_] != '}') {
        const std::string key = string();
        const std::string child = path == "runs" ? path + ".NAME" : (path.empty() ? key : path + "." + key);
        paths.insert(child);
        ws();
        ++i_;  // ':'
        value(child);
        ws();
        if (s_[i_] == ',') ++i_;
        ws();
      }
      ++i_;
    } else if (s_[i_] == '[') {
      ++i_;
      ws();
      while (i_ < s_.size() && s_[i_] != ']') {
        value(path + "[]");
        ws();
        if (s_[i_] == ',') ++i_;
        ws();
      }
      ++i_;
    } else if (s_[i_] == '"') {
      string();
    } else {
      while (i_ < s_.size() && s_[i_] != ',' && s_[i_] != '}' && s_[i_] != ']' &&
             !std::isspace(static_cast<unsigned char>(s_[i_])))
        ++i_;
    }
  }
  std::string s_;
  std::size_t i_ = 0;
};

int run_cli(const std::string& args) {
  const std::string cmd = std::string(PSMC_CLI) + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(UnitsDoc, EveryColumnAndMetricsKeyOfRealRunsHasAUnit) {
  const auto table = units_table();
  ASSERT_TRUE(table.count("CSV log") && table.count("metrics.json") && table.count("force CSV"));
  const fs::path d = fs::temp_directory_path() / ("psmc_units_" + std::to_string(::getpid()));
  fs::remove_all(d);
  const std::string scen = std::string(PSMC_SOURCE_DIR) + "/scenarios/";
  ASSERT_EQ(run_cli("run " + scen + "step.yaml --set duration=0.3 --out '" + (d / "step").string() + "'"), 0);
  ASSERT_EQ(run_cli("run " + scen + "wall.yaml --out '" + (d / "wall").string() + "'"), 0);
  std::size_t keys = 0, columns = 0;
  for (const char* run : {"step", "wall"}) {
    for (const std::string& c : header_patterns(d / run / (std::string(run) + ".csv"))) {
      EXPECT_TRUE(table.at("CSV log").count(c)) << "CSV column " << c << " of " << run << ".csv is not in docs/units.md";
      ++columns;
    }
    const KeyPaths json(psmc::test::read_file(d / run / "metrics.json"));
    for (const std::string& k : json.paths) {
      EXPECT_TRUE(table.at("metrics.json").count(k)) << "metrics.json key " << k << " is not in docs/units.md";
      ++keys;
    }
    // the interaction object's per-joint keys need a release: the wall run has one
    if (std::string(run) == "wall") {
      EXPECT_TRUE(json.paths.count("runs.NAME.interaction.joints[].error_at_release_rad"));
    }
  }
  EXPECT_EQ(columns, 2u * (1 + 11 * 4));
  EXPECT_GT(keys, 50u);
  // the force CSV psmc run writes beside an interaction run's log (t, force{i}, speed{i})
  const std::vector<std::string> force = header_patterns(d / "wall" / "wall_force.csv");
  ASSERT_EQ(force.size(), 3u);
  for (const std::string& c : force) EXPECT_TRUE(table.at("force CSV").count(c)) << "force CSV column " << c;
  fs::remove_all(d);
}

TEST(UnitsDoc, EveryColumnOfAStudysResultsHasAUnit) {
  const auto table = units_table();
  ASSERT_TRUE(table.count("results CSV"));
  const std::set<std::string>& rows = table.at("results CSV");
  const fs::path d = fs::temp_directory_path() / ("psmc_units_study_" + std::to_string(::getpid()));
  fs::remove_all(d);
  // a grid axis, a perturbation and an interaction item (the wall)
  const psmc::Study st = psmc::parse_study("scenario: " + std::string(PSMC_SOURCE_DIR) +
                                               "/scenarios/wall.yaml\nset: {duration: 0.2}\n"
                                               "grid: {controller.kind: [pd]}\n"
                                               "monte_carlo: {draws: 1, plant_model: {B: {relative: 0.1}}}\n",
                                           "units_study.yaml", "");
  psmc::run_study(st, d.string());
  std::size_t columns = 0, items = 0;
  for (const std::string& c : header_patterns(d / "results.csv")) {
    ++columns;
    if (c == "controller.kind") {
      EXPECT_TRUE(rows.count("<axis key>"));
    } else if (c.rfind("peak_force_N_", 0) == 0 || c.rfind("impulse_Ns_", 0) == 0) {
      EXPECT_TRUE(rows.count(c.substr(0, c.rfind('_') + 1) + "<item>")) << "results.csv column " << c;
      ++items;
    } else if (c.find("_scale_") != std::string::npos) {
      EXPECT_TRUE(rows.count("{KEY}_scale_{i}")) << "results.csv column " << c;
    } else {
      EXPECT_TRUE(rows.count(c)) << "results.csv column " << c << " is not in docs/units.md";
    }
  }
  EXPECT_EQ(items, 2u);
  EXPECT_EQ(columns, 4u + 1 + 4 + 11 * 4 + 2);
  fs::remove_all(d);
}

TEST(UnitsDoc, MetricsJsonCarriesSchemaVersionOneAsAnInteger) {
  const fs::path d = fs::temp_directory_path() / ("psmc_schema_" + std::to_string(::getpid()));
  fs::remove_all(d);
  ASSERT_EQ(run_cli("run " + std::string(PSMC_SOURCE_DIR) + "/scenarios/step.yaml --set duration=0.05 --out '" +
                    d.string() + "'"),
            0);
  const std::string json = psmc::test::read_file(d / "metrics.json");
  // first key of the top-level object, an integer (not "1" or 1.0)
  EXPECT_EQ(json.rfind("{\n  \"schema_version\": 1,\n  \"runs\": {", 0), 0u) << json.substr(0, 80);
  EXPECT_EQ(psmc::io::kMetricsSchemaVersion, 1);
  // documented in docs/units.md
  EXPECT_TRUE(units_table()["metrics.json"].count("schema_version"));
  fs::remove_all(d);
}

}  // namespace
