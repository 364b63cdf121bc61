#pragma once
// The file side of `psmc paper`: where the shipped scenarios and the plotting tool live, running
// the plotting tool, the Markdown report (DIR/report.md) and the summary table on stdout. The
// experiments and the claim verdicts themselves are experiments/paper.hpp. docs/paper.md describes
// the outputs.
#include <optional>
#include <string>
#include <vector>

#include "psmc/experiments/paper.hpp"

namespace psmc::io {

/// Directory of the shipped scenarios: $PSMC_SCENARIOS_DIR, else the source tree's
/// scenarios/ (if it holds step.yaml), else /usr/local/share/psmc/scenarios.
std::string scenarios_dir();

/// Directory of the tools: $PSMC_TOOLS_DIR, else the source tree's tools/, else
/// /usr/local/share/psmc/tools.
std::string tools_dir();

/// A Python interpreter that can import matplotlib: /usr/bin/python3 first, then python3 on
/// PATH; std::nullopt if neither can.
std::optional<std::string> find_plot_python();

/// Runs `PYTHON tools_dir()/SCRIPT DIR [MORE_ARGS...]` (plot_paper.py, plot_interaction.py,
/// plot_run.py); returns its exit
/// code (0 = figures drawn), 128 + N if signal N ended it, -1 if it could not be started.
int run_plot_tool(const std::string& python, const std::string& dir, const std::string& script = "plot_paper.py",
                  const std::vector<std::string>& more_args = {});

/// The figures `psmc paper` draws, without extension (.png and .svg exist for each).
const std::vector<std::string>& paper_figure_names();

using InteractionOutcome = ExperimentOutcome;  ///< a run of the interaction batch (interaction_report.hpp)

/// What the report says about the circumstances of the run.
struct ReportContext {
  bool figures_drawn = false;  ///< plot_paper.py succeeded
  std::string figures_note;    ///< why not, when not
  double total_wall_s = 0.0;   ///< wall time of the whole `psmc paper` (simulation, files, plots)
  /// The interaction runs (docs/interaction.md) for their report section; null: no such section.
  const std::vector<InteractionOutcome>* interaction = nullptr;
  std::string interaction_dir = "interaction";  ///< their files, relative to the report
  bool interaction_figures_drawn = false;       ///< plot_interaction.py succeeded
  std::string interaction_figures_note;         ///< why not, when not
  /// Markdown written after the interaction section: psmc paper's videos of the interaction runs
  /// (docs/render.md) or why there are none; "" writes nothing.
  std::string videos_md;
};

/// Writes DIR/report.md: the setup (which values are the paper's and which reconstructed), the
/// interpretation choices of the spec, a metrics table per experiment, the figures, the verdict
/// on each claim and the discussion of docs/method.md §3 property (v). Written atomically
/// (io::write_file_atomically): PATH appears only complete, and a failure leaves an earlier
/// PATH as it was and no temporary. Throws InputError naming PATH if it cannot be written.
void write_paper_report(const std::string& path, const std::vector<PaperOutcome>& outcomes,
                        const std::vector<Claim>& claims, const ReportContext& ctx);

/// The short table `psmc paper` prints: one line per run (worst joint of each metric) and one
/// line per claim verdict.
std::string paper_summary(const std::vector<PaperOutcome>& outcomes, const std::vector<Claim>& claims);

}  // namespace psmc::io
