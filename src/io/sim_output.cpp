// CSV log and metrics JSON of simulation runs.
#include "psmc/io/sim_output.hpp"

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace psmc::io {

void ensure_directory(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) throw InputError(dir, "", "cannot create the output directory");
}

void write_csv(const std::string& path, const SimLog& log) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw InputError(path, "", "cannot open for writing");
  const auto cols = log_columns(log.k);
  std::string line;
  for (std::size_t c = 0; c < cols.size(); ++c) line += (c ? "," : "") + cols[c];
  line += '\n';
  std::fputs(line.c_str(), f);
  // shortest decimal that reads back to the same double
  char buf[32];
  const int nc = log.cols();
  for (long r = 0; r < log.rows; ++r) {
    line.clear();
    for (int c = 0; c < nc; ++c) {
      if (c) line += ',';
      const auto res = std::to_chars(buf, buf + sizeof buf, log.at(r, c));
      line.append(buf, res.ptr);
    }
    line += '\n';
    std::fputs(line.c_str(), f);
  }
  if (std::fclose(f) != 0) throw InputError(path, "", "write failed");
}

namespace {
template <class T>
void opt_field(JsonWriter& w, const char* key, const std::optional<T>& v) {
  w.key(key);
  if (v) w.value(*v);
  else w.null();
}
}  // namespace

void write_run_metrics(JsonWriter& w, const RunMetrics& m, const std::string& controller) {
  w.begin_object();
  w.field("controller", controller);
  w.key("joints").begin_array();
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    const JointMetrics& jm = m.joints[j];
    w.begin_object();
    w.field("joint", static_cast<int>(j + 1));
    opt_field(w, "overshoot_pct", jm.overshoot_pct);
    opt_field(w, "rise_time_s", jm.rise_time_s);
    opt_field(w, "settling_time_s", jm.settling_time_s);
    w.field("rms_error_rad", jm.rms_error_rad);
    w.field("peak_tau_m", jm.peak_tau_m);
    w.field("peak_dtau_m", jm.peak_dtau_m);
    opt_field(w, "peak_dq_after_event", jm.peak_dq_after_event);
    opt_field(w, "dq_sign_changes_after_event", jm.dq_sign_changes_after_event);
    w.end_object();
  }
  w.end_array();
  w.field("nr_iterations_max", m.nr_iterations_max);
  w.field("wall_time_s", m.wall_time_s);
  w.end_object();
}

void write_metrics_json(const std::string& path, const std::vector<const ScenarioResult*>& runs) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "", "cannot open for writing");
  JsonWriter w(out);
  w.begin_object();
  w.key("runs").begin_object();
  for (const ScenarioResult* r : runs) {
    w.key(r->name);
    write_run_metrics(w, r->metrics, r->sim.controller);
  }
  w.end_object();
  w.end_object();
  out << "\n";
  if (!out) throw InputError(path, "", "write failed");
}

}  // namespace psmc::io
