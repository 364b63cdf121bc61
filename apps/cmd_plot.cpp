// psmc plot RUN_DIR [--out DIR]: figures of any run folder of `psmc run` or `psmc paper`
// (tools/plot_run.py, docs/plots.md): positions against the reference, q̄ and the proxy,
// velocities, torques with Γ marked, and for interaction runs the contact force and point speed.
#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "psmc/errors.hpp"
#include "psmc/experiments/report.hpp"

namespace psmc::cli {

void add_plot_command(CLI::App& app) {
  struct Opts {
    std::string run_dir, out;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("plot", "draw the figures of a run folder (psmc run or psmc paper output): PNG and SVG");
  sub->add_option("run_dir", o->run_dir, "the folder psmc run --out (or psmc paper) wrote")->required();
  sub->add_option("--out", o->out, "where the figures go (default: RUN_DIR/plots)");
  sub->callback([o]() {
    namespace fs = std::filesystem;
    // a folder with a run: metrics.json beside the logs
    if (!fs::is_directory(o->run_dir))
      throw InputError(o->run_dir, "", "not a directory: expected the output folder of psmc run or psmc paper");
    if (!fs::is_regular_file(fs::path(o->run_dir) / "metrics.json"))
      throw InputError(o->run_dir, "", "no metrics.json here: expected the output folder of psmc run or psmc paper");
    const std::string out = o->out.empty() ? (fs::path(o->run_dir) / "plots").string() : o->out;
    const auto python = io::find_plot_python();
    if (!python)
      throw ExitStatus{2, "psmc plot needs a Python interpreter with matplotlib (tried /usr/bin/python3 and python3; "
                          "Debian: apt-get install python3-matplotlib)"};
    const int rc = io::run_plot_tool(*python, o->run_dir, "plot_run.py", {out});
    // the tool explains its refusals itself (exit 2: no run in the folder)
    if (rc == 2) throw ExitStatus{2, o->run_dir + ": no figures drawn (see above)"};
    if (rc != 0) throw ExitStatus{1, "tools/plot_run.py failed (exit status " + std::to_string(rc) + ")"};
  });
}

}  // namespace psmc::cli
