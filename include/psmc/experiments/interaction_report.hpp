#pragma once
// The interaction part of `psmc paper` (docs/interaction.md): the wall, push and clamp
// scenarios with four controllers each, their CSV logs and metrics.json in DIR/interaction/,
// the figure (tools/plot_interaction.py) and the "interaction" section of report.md.
#include <atomic>
#include <ostream>
#include <string>
#include <vector>

#include "psmc/experiments/batch.hpp"
#include "psmc/experiments/scenario.hpp"

namespace psmc::io {

/// The 21 runs: {wall, push, clamp} × ({PD (K_I = 0), PID (the scenario's K_I), PSMC with the
/// same gains and K_I} × {torque loop of eq. 31, passive torque loop} + Tomei); run names e.g.
/// "wall_pid", "wall_pid_passive" (DIR/interaction/NAME.csv). The clamp on eq. (31) is marked
/// unstable_on_purpose (docs/stability.md).
const std::vector<ExperimentRun>& interaction_runs();

/// An interaction run with its scenario and result (a run of the interaction batch).
using InteractionOutcome = ExperimentOutcome;

/// The interaction batch (load_batch + run_batch): every run from scenarios_dir(), DIR/NAME.csv,
/// DIR/NAME_force.csv and DIR/metrics.json (dir is created), each atomically. Progress on stderr.
/// The loops are checked before the first run (BatchOptions::allow_unstable).
std::vector<InteractionOutcome> run_interaction_experiments(const std::string& dir, const BatchOptions& opt = {});

/// PATH (DIR/NAME_force.csv): header `t,force1,…`, then per sample t (%.6g) and ‖F‖ of each
/// interaction item (%.9g, N); only `t` without interactions. Written atomically
/// (io::write_file_atomically); throws InputError naming PATH if it cannot be written.
void write_force_csv(const std::string& path, const ScenarioResult& r);

/// The "interaction" section of report.md: what runs, the figure (subdir/fig_interaction.png
/// when figures_drawn), the comparison table and what the numbers say.
void write_interaction_section(std::ostream& md, const std::vector<InteractionOutcome>& out, const std::string& subdir,
                               bool figures_drawn, const std::string& figures_note);

}  // namespace psmc::io
