// CSV log and metrics JSON of simulation runs.
#include "psmc/experiments/sim_output.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace psmc::io {

namespace {

// The CSV header of a k-joint log: log_columns(k) joined by ',', then '\n'.
std::string csv_header(int k) {
  const auto cols = log_columns(k);
  std::string line;
  for (std::size_t c = 0; c < cols.size(); ++c) line.append(c ? "," : "").append(cols[c]);
  line += '\n';
  return line;
}

// Appends one CSV row to LINE: COLS values as the shortest decimal that reads back to the same
// double (std::to_chars), ',' between them, '\n' at the end. The one row format of every log.
void append_csv_row(std::string& line, const double* values, int cols) {
  char buf[32];
  for (int c = 0; c < cols; ++c) {
    if (c) line += ',';
    const auto res = std::to_chars(buf, buf + sizeof buf, values[c]);
    line.append(buf, res.ptr);
  }
  line += '\n';
}

}  // namespace

void write_csv(const std::string& path, const SimLog& log) {
  write_file_atomically(path, [&log](std::FILE* f) { write_csv(f, log); });
}

void write_csv(std::FILE* f, const SimLog& log) {
  std::fputs(csv_header(log.k).c_str(), f);
  std::string line;
  const int nc = log.cols();
  for (long r = 0; r < log.rows; ++r) {
    line.clear();
    append_csv_row(line, log.values.data() + r * nc, nc);
    std::fputs(line.c_str(), f);
  }
}

CsvLogStream::CsvLogStream(const std::string& path, int k)
    : path_(path), tmp_(temporary_path(path)), k_(k) {
  if (k < 0) throw InputError(path_, "", "a log needs k >= 0 joints, got " + std::to_string(k));
  f_ = open_temporary(tmp_, path_);
  line_.reserve(static_cast<std::size_t>(cols()) * 25 + 1);  // 24 characters at most per value, and ','
  if (std::fputs(csv_header(k_).c_str(), f_) == EOF) fail("write failed");
}

CsvLogStream::~CsvLogStream() { abandon(); }

CsvLogStream::CsvLogStream(CsvLogStream&& o) noexcept
    : path_(std::move(o.path_)), tmp_(std::move(o.tmp_)), f_(o.f_), k_(o.k_), rows_(o.rows_), line_(std::move(o.line_)) {
  o.f_ = nullptr;
}

CsvLogStream& CsvLogStream::operator=(CsvLogStream&& o) noexcept {
  if (this != &o) {
    abandon();
    path_ = std::move(o.path_);
    tmp_ = std::move(o.tmp_);
    f_ = o.f_;
    k_ = o.k_;
    rows_ = o.rows_;
    line_ = std::move(o.line_);
    o.f_ = nullptr;
  }
  return *this;
}

void CsvLogStream::abandon() noexcept {
  if (!f_) return;
  std::fclose(f_);
  std::remove(tmp_.c_str());
  f_ = nullptr;
}

void CsvLogStream::fail(const std::string& what) {
  const int e = errno;
  abandon();
  throw InputError(path_, "", what + ": " + std::strerror(e));
}

void CsvLogStream::row(const double* values, int n) {
  if (!f_) throw InputError(path_, "", "log row after the log was committed or abandoned");
  if (n != cols())
    throw InputError(path_, "", "log row of " + std::to_string(n) + " values; a log of " + std::to_string(k_) +
                                    " joints has " + std::to_string(cols()) + " columns");
  line_.clear();
  append_csv_row(line_, values, n);
  // a failed write (disk full) stops the run here rather than at the end of a long run
  if (std::fputs(line_.c_str(), f_) == EOF) fail("write failed");
  ++rows_;
}

void CsvLogStream::commit() {
  if (!f_) throw InputError(path_, "", "log committed twice, or after a failed write");
  std::FILE* f = f_;
  f_ = nullptr;  // finish_file closes it, and removes the temporary on failure
  finish_file(f, tmp_, path_);
}

void write_run_health(JsonWriter& w, const RunHealth& h) {
  w.field("status", std::string(to_string(h.status)));
  w.field("fault_sample", h.fault_sample);
  w.field("fault_time_s", h.fault_time_s);
  w.field("divergence_sample", h.divergence_sample);
  w.field("divergence_time_s", h.divergence_time_s);
  if (h.divergence.empty()) w.key("divergence").null();
  else w.field("divergence", h.divergence);
}

void write_run_metrics(JsonWriter& w, const ScenarioResult& run) {
  const RunMetrics& m = run.metrics;
  const InteractionMetrics* interaction = run.interaction ? &*run.interaction : nullptr;
  w.begin_object();
  w.field("controller", run.sim.controller);
  if (run.Gamma.size() != 0) w.field("Gamma", run.Gamma);
  // ok / faulted / diverged, with the first fault and the first divergence (docs/simulator.md)
  write_run_health(w, m.health);
  w.key("joints").begin_array();
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    const JointMetrics& jm = m.joints[j];
    w.begin_object();
    w.field("joint", static_cast<int>(j + 1));
    w.field("overshoot_pct", jm.overshoot_pct);
    w.field("rise_time_s", jm.rise_time_s);
    w.field("settling_time_s", jm.settling_time_s);
    w.field("rms_error_rad", jm.rms_error_rad);
    w.field("peak_tau_m", jm.peak_tau_m);
    w.field("peak_tau_m_commanded", jm.peak_tau_m_commanded);
    w.field("saturated_samples", jm.saturated_samples);
    w.field("peak_dtau_m", jm.peak_dtau_m);
    w.field("peak_dq_after_event", jm.peak_dq_after_event);
    w.field("dq_sign_changes_after_event", jm.dq_sign_changes_after_event);
    w.field("tau_m_chatter_amplitude", jm.tau_m_chatter_amplitude);
    w.end_object();
  }
  w.end_array();
  w.field("nr_iterations_max", m.nr_iterations_max);
  w.field("substeps", m.substeps);
  // latched controller faults (bit mask and names) and non-finite samples: 0 / [] in a healthy run
  w.field("faults", static_cast<long>(m.faults));
  w.key("fault_names").begin_array();
  for (const std::string& f : fault_names(m.faults)) w.value(f);
  w.end_array();
  w.field("non_finite_samples", m.non_finite_samples);
  w.field("wall_time_s", m.wall_time_s);
  if (interaction) {
    w.key("interaction");
    write_interaction_metrics(w, *interaction);
  }
  w.end_object();
}

void write_metrics_json(const std::string& path, const std::vector<const ScenarioResult*>& runs) {
  // composed in memory (small), then written atomically
  std::ostringstream out;
  JsonWriter w(out);
  w.begin_object();
  // the layout of this file (docs/units.md); raised when a key changes meaning or is removed
  w.field("schema_version", kMetricsSchemaVersion);
  w.key("runs").begin_object();
  for (const ScenarioResult* r : runs) {
    w.key(r->name);
    write_run_metrics(w, *r);
  }
  w.end_object();
  w.end_object();
  out << "\n";
  write_text_atomically(path, out.str());
}

}  // namespace psmc::io
