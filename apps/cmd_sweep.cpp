// psmc sweep STUDY.yaml --out DIR [-j N] [--force] [--set key=value ...]: a study (docs/studies.md):
// every run of its grid × Monte Carlo draws on N threads (oneTBB), one row per run in
// DIR/results.csv (byte-identical for any N), the resolved study and the timings in
// DIR/study.json. Re-running into the same DIR resumes; a run refused by the loop guard, faulted
// or diverged is a row with its status (exit 0). Progress on stderr: one line redrawn on a
// terminal, a line every 10 s otherwise. SIGINT/SIGTERM: no new run starts, the finished ones stay
// recorded for a resume, exit 128 + the signal.
#include <unistd.h>

#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "psmc/errors.hpp"
#include "psmc/experiments/report.hpp"
#include "psmc/experiments/study.hpp"

namespace psmc::cli {

namespace {

// --versus KEY=VALUE names a third or later grid axis and one of its values (tools/plot_study.py)
void check_versus(const Study& study, const std::string& versus) {
  if (versus.empty()) return;
  const std::size_t eq = versus.find('=');
  const std::string key = versus.substr(0, eq), value = eq == std::string::npos ? "" : versus.substr(eq + 1);
  for (std::size_t a = 2; a < study.grid.size(); ++a)
    if (study.grid[a].key == key)
      for (const std::string& v : study.grid[a].values)
        if (v == value) return;
  std::string axes;
  for (std::size_t a = 2; a < study.grid.size(); ++a) axes += (axes.empty() ? "" : ", ") + study.grid[a].key;
  throw InputError(study.file, "--versus", "expected KEY=VALUE with KEY a third or later grid axis (" +
                                               (axes.empty() ? std::string("the study has none") : axes) +
                                               ") and VALUE one of its values, got '" + versus + "'");
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  struct Opts {
    std::string study, out;
    int jobs = 0;
    bool force = false;
    std::vector<std::string> sets;
    std::string plot = "overshoot_pct_1";
    std::string versus;
    bool no_plot = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("sweep", "run a study (YAML): a grid of scenario keys x Monte Carlo plant draws, "
                                              "on N threads; writes DIR/results.csv and DIR/study.json");
  sub->add_option("study", o->study, "study file (see docs/studies.md)")->required();
  sub->add_option("--out", o->out, "output directory (default: out/NAME); re-running into it resumes");
  sub->add_option("-j,--jobs", o->jobs, "worker threads (default 0: every core)")->check(CLI::NonNegativeNumber);
  sub->add_flag("--force", o->force, "replace the results of another study in the output directory");
  sub->add_option("--set", o->sets, "override a scenario key of every run: dotted.key=YAML value (repeatable)");
  sub->add_option("--plot", o->plot, "the results.csv column the figures show (default overshoot_pct_1; docs/studies.md)");
  sub->add_option("--versus", o->versus,
                  "KEY=VALUE, KEY a third or later grid axis: also draw each cell minus the cell with KEY=VALUE "
                  "(e.g. controller.kind=pd)");
  sub->add_flag("--no-plot", o->no_plot, "draw no figures");
  sub->callback([o]() {
    const Study study = load_study(o->study, o->sets);
    check_versus(study, o->versus);
    const std::string dir = o->out.empty() ? "out/" + study.name : o->out;
    const StopOnSignal stop;
    const bool tty = isatty(fileno(stderr)) != 0;
    double last = -1.0;
    StudyOptions opt;
    opt.threads = o->jobs;
    opt.force = o->force;
    opt.stop = stop.flag();
    opt.progress = [&](const StudyProgress& p) {
      const bool end = p.done == p.total;
      if (!end && p.elapsed_s - last < (tty ? 0.5 : 10.0)) return;
      last = p.elapsed_s;
      const long ran = p.done - p.reused;
      const double rate = p.elapsed_s > 0 ? static_cast<double>(ran) / p.elapsed_s : 0.0;
      const double left = rate > 0 ? static_cast<double>(p.total - p.done) / rate : 0.0;
      std::fprintf(stderr, "%ssweep %s: %ld/%ld runs (%ld kept), %ld not ok, %.2f runs/s, %.0f s left%s",
                   tty ? "\r" : "", study.name.c_str(), p.done, p.total, p.reused, p.not_ok, rate, left,
                   tty && !end ? "   " : "\n");
    };
    const StudySummary s = run_study(study, dir, opt);
    if (s.interrupted || stop.stopped())
      stop.throw_interrupted("psmc sweep " + study.name + ": the finished runs are kept in " + dir +
                             "/runs; run the same command again to resume");
    std::printf("%s: %ld runs (%ld kept from an earlier sweep): %ld ok, %ld faulted, %ld diverged, %ld refused by the "
                "loop guard, %ld invalid; %.2f s\n",
                study.name.c_str(), s.runs, s.reused, s.ok, s.faulted, s.diverged, s.refused, s.invalid, s.wall_time_s);
    std::printf("wrote %s/results.csv and %s/study.json\n", dir.c_str(), dir.c_str());
    // the figures (tools/plot_study.py): a heatmap over two grid axes, the draws' distribution
    if (o->no_plot) return;
    const auto python = io::find_plot_python();
    if (!python) {
      std::fprintf(stderr, "warning: no figures: no Python interpreter with matplotlib (tried /usr/bin/python3 and python3)\n");
      return;
    }
    std::vector<std::string> args = {o->plot};
    if (!o->versus.empty()) args.insert(args.end(), {"--versus", o->versus});
    const int rc = io::run_plot_tool(*python, dir, "plot_study.py", args);
    if (rc == 2) throw InputError(o->study, "--plot", "'" + o->plot + "' is not a column of " + dir + "/results.csv");
    if (rc != 0) std::fprintf(stderr, "warning: tools/plot_study.py failed (exit status %d)\n", rc);
  });
}

}  // namespace psmc::cli
