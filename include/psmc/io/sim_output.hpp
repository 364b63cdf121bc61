#pragma once
// Writing simulation results: the log as CSV (DIR/NAME.csv) and the metrics as JSON
// (DIR/metrics.json, {"runs": {NAME: {...}}}). Formats in docs/simulator.md.
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "psmc/errors.hpp"
#include "psmc/io/json.hpp"
#include "psmc/sim/scenario.hpp"

namespace psmc::io {

/// Header `t,qd1,q1,dq1,theta1,dtheta1,qbar1,p1,tau_r1,tau_t1,tau_m1,…` then one row per
/// logged sample, shortest round-trip decimals (full double precision). Throws InputError
/// if the file cannot be written.
void write_csv(const std::string& path, const SimLog& log);
/// The same CSV into an open stream (the caller checks for errors).
void write_csv(std::FILE* f, const SimLog& log);

/// One run's metrics as a JSON object: {"controller", "joints": [{"joint": i, spec §9 keys…}],
/// "nr_iterations_max", "wall_time_s"}; null where a metric is undefined. With interaction
/// metrics the object also holds "interaction": {...} (docs/interaction.md).
void write_run_metrics(JsonWriter& w, const RunMetrics& m, const std::string& controller,
                       const InteractionMetrics* interaction = nullptr);

/// The "interaction" object of a run (docs/interaction.md); null where a metric is undefined.
void write_interaction_metrics(JsonWriter& w, const InteractionMetrics& m);

/// {"runs": {NAME: run object, …}} for every result, in the given order.
void write_metrics_json(const std::string& path, const std::vector<const ScenarioResult*>& runs);

/// Creates the directory (and parents); throws InputError naming it on failure.
void ensure_directory(const std::string& dir);

/// Safe outputs (issue 6): a result file is written under a temporary name in its own
/// directory (".NAME.partial-PID") and renamed to its final name only when complete, so a
/// failed or interrupted run never leaves a truncated file under a result's name.
/// `write` fills the open file; it is then flushed, fsync'ed and renamed. If `write` throws,
/// or writing, syncing or renaming fails, the temporary is removed, PATH is left as it was
/// and the error propagates (InputError naming PATH for I/O failures).
void write_file_atomically(const std::string& path, const std::function<void(std::FILE*)>& write);
/// The temporary name used for PATH (same directory, hidden, unique per process).
std::string temporary_path(const std::string& path);
/// Renames a finished temporary to PATH (atomic on one file system); on failure removes the
/// temporary and throws InputError naming PATH.
void commit_file(const std::string& tmp, const std::string& path);

/// Checks an output directory before a command spends time computing (`--out` of run and
/// paper) and creates it if missing. Throws InputError, naming the directory and what to do,
/// when it is an existing non-directory, cannot be created, has no room for a new file (not
/// writable), or — unless `force` — already holds results: metrics.json or any of `files`
/// (names relative to dir) that the command would write.
void prepare_output_directory(const std::string& dir, const std::vector<std::string>& files, bool force);

}  // namespace psmc::io
