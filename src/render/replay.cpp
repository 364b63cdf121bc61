// A run's log for replay (docs/render.md): the CSV columns by name, metrics.json's health, and
// the frame clock with linear interpolation between logged rows.
#include "psmc/render/replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "psmc/errors.hpp"

namespace psmc::render {

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// A CSV of numbers with a header line: the columns by name, the rows as numbers.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int column(const std::string& file, const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(file, name, "column missing (expected the log of psmc run or psmc paper)");
    return static_cast<int>(it - header.begin());
  }
};

Csv read_csv(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "", "cannot open the log");
  Csv csv;
  std::string line;
  if (!std::getline(in, line)) throw InputError(file, "", "empty file: expected a header line");
  csv.header = split(line);
  long row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != csv.header.size())
      throw InputError(file, "row " + std::to_string(row),
                       std::to_string(cells.size()) + " values, expected " + std::to_string(csv.header.size()));
    std::vector<double> v(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      v[c] = std::strtod(cells[c].c_str(), &end);
      // non-finite values are logged as "nan"/"inf" by a diverged run: strtod reads them
      if (cells[c].empty() || *end != '\0')
        throw InputError(file, "row " + std::to_string(row) + ", column " + csv.header[c], "not a number: '" + cells[c] + "'");
    }
    csv.rows.push_back(std::move(v));
  }
  return csv;
}

std::string read_text(const std::string& file) {
  std::ifstream in(file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The JSON object that follows `"key":` at or after pos (its braces matched; strings skipped), or "".
std::string object_after(const std::string& text, const std::string& key, std::size_t pos = 0) {
  const std::size_t at = text.find("\"" + key + "\":", pos);
  if (at == std::string::npos) return "";
  const std::size_t open = text.find('{', at);
  if (open == std::string::npos) return "";
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = open; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{') {
      ++depth;
    } else if (c == '}' && --depth == 0) {
      return text.substr(open, i - open + 1);
    }
  }
  return "";
}

// The scalar value of "key" at the top level of a JSON object written by our JsonWriter
// (the first occurrence: the run's own keys come before its nested objects), or "".
std::string scalar(const std::string& object, const std::string& key) {
  const std::size_t at = object.find("\"" + key + "\":");
  if (at == std::string::npos) return "";
  std::size_t i = at + key.size() + 3;
  while (i < object.size() && object[i] == ' ') ++i;
  if (i < object.size() && object[i] == '"') {
    const std::size_t end = object.find('"', i + 1);
    return end == std::string::npos ? "" : object.substr(i + 1, end - i - 1);
  }
  const std::size_t end = object.find_first_of(",}\n", i);
  return object.substr(i, end - i);
}

std::optional<double> number_or_null(const std::string& v) {
  if (v.empty() || v == "null") return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (end == v.c_str()) return std::nullopt;
  return x;
}

}  // namespace

std::vector<std::string> run_names(const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw InputError(dir, "", "not a directory: expected the output folder of psmc run or psmc paper");
  const std::string file = (fs::path(dir) / "metrics.json").string();
  if (!fs::is_regular_file(file)) throw InputError(dir, "", "no metrics.json here: expected the output folder of psmc run or psmc paper");
  const std::string runs = object_after(read_text(file), "runs");
  if (runs.empty()) throw InputError(file, "runs", "missing: expected the metrics.json of psmc run or psmc paper");
  // the keys at depth 1 of "runs"
  std::vector<std::string> names;
  int depth = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const char c = runs[i];
    if (c == '"') {
      const std::size_t end = runs.find('"', i + 1);
      if (depth == 1 && runs.compare(end + 1, 1, ":") == 0) names.push_back(runs.substr(i + 1, end - i - 1));
      i = end;
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
  return names;
}

RunLog read_run_log(const std::string& dir, const std::string& name) {
  namespace fs = std::filesystem;
  RunLog log;
  log.name = name;
  const std::string file = (fs::path(dir) / (name + ".csv")).string();
  if (!fs::is_regular_file(file)) throw InputError(file, "", "no such log: expected the CSV that psmc run wrote for run '" + name + "'");
  const Csv csv = read_csv(file);
  if (csv.rows.empty()) throw InputError(file, "", "no rows: the log is empty");
  int k = 0;
  while (std::find(csv.header.begin(), csv.header.end(), "q" + std::to_string(k + 1)) != csv.header.end()) ++k;
  if (k == 0) throw InputError(file, "q1", "column missing (expected the log of psmc run or psmc paper)");
  log.k = k;
  const int ct = csv.column(file, "t");
  std::vector<int> cq(k), cd(k);
  for (int j = 0; j < k; ++j) {
    cq[j] = csv.column(file, "q" + std::to_string(j + 1));
    cd[j] = csv.column(file, "qd" + std::to_string(j + 1));
  }
  const long n = static_cast<long>(csv.rows.size());
  log.t.resize(n);
  log.q.resize(k, n);
  log.q_d.resize(k, n);
  for (long r = 0; r < n; ++r) {
    const std::vector<double>& row = csv.rows[r];
    log.t[r] = row[ct];
    if (!std::isfinite(log.t[r]) || (r > 0 && !(log.t[r] > log.t[r - 1])))
      throw InputError(file, "row " + std::to_string(r + 2) + ", column t", "times must be finite and increasing");
    for (int j = 0; j < k; ++j) {
      log.q(j, r) = row[cq[j]];
      log.q_d(j, r) = row[cd[j]];
    }
  }
  // the interaction log (psmc run of an interaction scenario, psmc paper's interaction runs)
  const std::string force_file = (fs::path(dir) / (name + "_force.csv")).string();
  if (fs::is_regular_file(force_file)) {
    const Csv fc = read_csv(force_file);
    int items = 0;
    while (std::find(fc.header.begin(), fc.header.end(), "force" + std::to_string(items + 1)) != fc.header.end()) ++items;
    const int ft = fc.column(force_file, "t");
    const long m = static_cast<long>(fc.rows.size());
    log.force_t.resize(m);
    log.force.resize(items, m);
    for (long r = 0; r < m; ++r) {
      log.force_t[r] = fc.rows[r][ft];
      if (!std::isfinite(log.force_t[r]) || (r > 0 && !(log.force_t[r] > log.force_t[r - 1])))
        throw InputError(force_file, "row " + std::to_string(r + 2) + ", column t", "times must be finite and increasing");
      for (int i = 0; i < items; ++i) log.force(i, r) = fc.rows[r][fc.column(force_file, "force" + std::to_string(i + 1))];
    }
  }
  // the run's health (optional: a folder may hold a bare log)
  const std::string metrics = (fs::path(dir) / "metrics.json").string();
  if (fs::is_regular_file(metrics)) {
    const std::string runs = object_after(read_text(metrics), "runs");
    const std::string run = runs.empty() ? "" : object_after(runs, name);
    if (!run.empty()) {
      log.controller = scalar(run, "controller");
      log.status = scalar(run, "status");
      log.fault_time_s = number_or_null(scalar(run, "fault_time_s"));
      log.divergence_time_s = number_or_null(scalar(run, "divergence_time_s"));
    }
  }
  return log;
}

double frame_time(const RunLog& log, long i, double fps, double speed) {
  return log.t.front() + static_cast<double>(i) * speed / fps;
}

long frame_count(const RunLog& log, double fps, double speed) {
  const double d = (log.t.back() - log.t.front()) / speed;
  return std::max(1L, std::lround(d * fps));
}

namespace {
// Index r and weight w with t ≈ (1 − w) t[r] + w t[r + 1], clamped to the ends.
std::pair<long, double> bracket(const std::vector<double>& t, double x) {
  const long n = static_cast<long>(t.size());
  if (n == 1 || x <= t.front()) return {0, 0.0};
  if (x >= t.back()) return {n - 2, 1.0};
  const long r = static_cast<long>(std::upper_bound(t.begin(), t.end(), x) - t.begin()) - 1;
  return {r, (x - t[r]) / (t[r + 1] - t[r])};
}
}  // namespace

void sample_log(const RunLog& log, double t, FrameState& s) {
  s.t = t;
  const auto [r, w] = bracket(log.t, t);
  const long r1 = log.t.size() > 1 ? r + 1 : r;
  s.q = (1.0 - w) * log.q.col(r) + w * log.q.col(r1);
  s.q_d = (1.0 - w) * log.q_d.col(r) + w * log.q_d.col(r1);
  if (log.force_t.empty()) {
    s.force.resize(0);
    return;
  }
  const auto [f, fw] = bracket(log.force_t, t);
  const long f1 = log.force_t.size() > 1 ? f + 1 : f;
  s.force = (1.0 - fw) * log.force.col(f) + fw * log.force.col(f1);
}

}  // namespace psmc::render
