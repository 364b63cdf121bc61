#pragma once
// Writing simulation results: the log as CSV (DIR/NAME.csv) and the metrics as JSON
// (DIR/metrics.json, {"runs": {NAME: {...}}}). Formats in docs/simulator.md.
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "psmc/errors.hpp"
#include "psmc/io/files.hpp"
#include "psmc/io/json.hpp"
#include "psmc/experiments/scenario.hpp"

namespace psmc::io {

/// Header `t,qd1,q1,dq1,theta1,dtheta1,qbar1,p1,tau_r1,tau_t1,tau_m1,…` then one row per
/// logged sample, shortest round-trip decimals (full double precision). Throws InputError
/// if the file cannot be written.
void write_csv(const std::string& path, const SimLog& log);
/// The same CSV into an open stream (the caller checks for errors).
void write_csv(std::FILE* f, const SimLog& log);

/// Streams a run's log to PATH without holding it in memory, byte for byte what
/// write_csv(PATH, log) writes for the same rows: the header (log_columns(k)) at construction,
/// one line per row(), and the file under its final name only after commit(). Until then the
/// lines go to temporary_path(PATH); a stream destroyed or moved-over uncommitted (an
/// exception, an abandoned run) removes its temporary and leaves PATH as it was. The temporary
/// is unique per process, not per stream: one writer per PATH at a time.
class CsvLogStream {
 public:
  /// Opens temporary_path(PATH) and writes the header of a K-joint log. Throws InputError
  /// naming PATH if the temporary cannot be created (missing or unwritable directory) or K < 0.
  CsvLogStream(const std::string& path, int k);
  ~CsvLogStream();
  CsvLogStream(CsvLogStream&& other) noexcept;
  CsvLogStream& operator=(CsvLogStream&& other) noexcept;
  CsvLogStream(const CsvLogStream&) = delete;
  CsvLogStream& operator=(const CsvLogStream&) = delete;

  /// Appends one row: COLS = 1 + 11k values in SimLog's column order (t, then per joint qd q dq
  /// theta dtheta qbar p tau_r tau_t tau_m tau_m_cmd), shortest round-trip decimals. Throws InputError
  /// naming PATH if COLS is not 1 + 11k (the stream stays usable), after commit(), or when the
  /// write fails (e.g. the disk is full; the temporary is then removed and the stream is dead),
  /// so that a long run stops at the failure rather than at its end.
  void row(const double* values, int cols);
  /// Flushes, fsyncs and renames the temporary to PATH (atomic on one file system). Throws
  /// InputError naming PATH if that fails (the temporary is removed) or if already committed.
  void commit();

  const std::string& path() const { return path_; }
  int k() const { return k_; }
  int cols() const { return 1 + kLogSignals * k_; }
  long rows() const { return rows_; }  ///< rows written so far
  bool is_open() const { return f_ != nullptr; }  ///< neither committed nor failed

 private:
  void abandon() noexcept;                     // closes and removes the temporary
  [[noreturn]] void fail(const std::string& what);  // abandon, then InputError with errno's text
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  int k_ = 0;
  long rows_ = 0;
  std::string line_;  // one row's text, reused
};

/// The run status keys of a run object: "status" ("ok" | "faulted" | "diverged"),
/// "fault_sample", "fault_time_s" (first sample that latched a controller fault), "divergence_sample",
/// "divergence_time_s", "divergence" (what diverged); null where unset (docs/simulator.md).
void write_run_health(JsonWriter& w, const RunHealth& h);

/// One run's metrics as a JSON object: {"controller", "Gamma" (the controller's Γ per joint, for
/// plots; omitted when unknown), the run status keys (write_run_health), "joints": [{"joint": i, docs/method.md §9 keys…}],
/// "nr_iterations_max", "substeps" (RK4 sub-steps per sample, 0 for dopri5), "faults" (latched bits), "fault_names", "non_finite_samples", "wall_time_s"}; null where a metric is undefined. With interaction
/// metrics the object also holds "interaction": {...} (docs/interaction.md).
void write_run_metrics(JsonWriter& w, const ScenarioResult& run);

/// The "interaction" object of a run (docs/interaction.md); null where a metric is undefined.
void write_interaction_metrics(JsonWriter& w, const InteractionMetrics& m);

/// metrics.json's top-level "schema_version" (docs/units.md).
inline constexpr int kMetricsSchemaVersion = 1;

/// {"schema_version": 1, "runs": {NAME: run object, …}} for every result, in the given order.
void write_metrics_json(const std::string& path, const std::vector<const ScenarioResult*>& runs);

}  // namespace psmc::io
