#pragma once
// Writing simulation results: the log as CSV (DIR/NAME.csv) and the metrics as JSON
// (DIR/metrics.json, {"runs": {NAME: {...}}}). Formats in docs/simulator.md.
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

/// One run's metrics as a JSON object: {"controller", "joints": [{"joint": i, spec §9 keys…}],
/// "nr_iterations_max", "wall_time_s"}; null where a metric is undefined.
void write_run_metrics(JsonWriter& w, const RunMetrics& m, const std::string& controller);

/// {"runs": {NAME: run object, …}} for every result, in the given order.
void write_metrics_json(const std::string& path, const std::vector<const ScenarioResult*>& runs);

/// Creates the directory (and parents); throws InputError naming it on failure.
void ensure_directory(const std::string& dir);

}  // namespace psmc::io
