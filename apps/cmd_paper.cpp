// psmc paper [--out DIR] [--force] [--allow-unstable] [--allow-faults]: the paper's experiments:
// nine runs, their CSV logs, metrics.json, the figures (tools/plot_paper.py) and report.md; the
// interaction runs in DIR/interaction/ (tools/plot_interaction.py); a summary table on stdout,
// progress on stderr. Every batch's loops are checked before its first run (exit 3 if one is
// unstable); SIGINT/SIGTERM stop the current run at a sample boundary (exit 128 + signal).
#include <chrono>
#include <cstdio>
#include <iterator>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "psmc/experiments/interaction_report.hpp"
#include "psmc/experiments/paper.hpp"
#include "psmc/experiments/report.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/experiments/sim_output.hpp"
#include "psmc/analysis/stability.hpp"
#include "psmc/experiments/loop_guard.hpp"
#include "psmc/render/render.hpp"

namespace psmc::cli {

namespace {

// The interaction scenarios psmc paper renders: PSMC (left) against PID (right), eq. (31) loop,
// each from the camera that sees its force across the view (the wall's and clamp's along x, the
// push along y).
constexpr const char* kVideoExperiments[] = {"wall", "push", "clamp"};
constexpr const char* kVideoCameras[] = {"side", "front", "side"};

// Renders DIR/video_EXP.mp4 per interaction scenario (docs/render.md) and returns report.md's
// section on them: the links, or why there are none (no GL, no ffmpeg: the paper goes on).
std::string render_paper_videos(const std::string& dir, const std::vector<io::InteractionOutcome>& inter) {
  std::ostringstream md;
  md << "### Videos of the interaction runs\n\n";
  render::VideoOptions opt;
  opt.width = 960;  // two 480x360 panels
  opt.height = 360;
  opt.fps = 15;
  std::string links;
  double wall = 0.0, seconds = 0.0;
  try {
    for (std::size_t e = 0; e < std::size(kVideoExperiments); ++e) {
      const char* exp = kVideoExperiments[e];
      opt.camera = kVideoCameras[e];
      const io::InteractionOutcome* ps = nullptr;
      const io::InteractionOutcome* pid = nullptr;
      for (const io::InteractionOutcome& o : inter) {
        if (o.run.name == std::string(exp) + "_psmc") ps = &o;
        if (o.run.name == std::string(exp) + "_pid") pid = &o;
      }
      if (!ps || !pid) continue;
      render::RenderScene scene = render::make_render_scene(ps->scenario);
      scene.title = exp;
      const std::vector<render::RunLog> logs = {render::read_run_log(dir + "/interaction", ps->run.name),
                                                render::read_run_log(dir + "/interaction", pid->run.name)};
      const std::string file = std::string("video_") + exp + ".mp4";
      std::fprintf(stderr, "rendering %s/%s\n", dir.c_str(), file.c_str());
      const render::VideoStats st = render::render_video(scene, logs, {"PSMC", "PID"}, opt, dir + "/" + file);
      wall += st.wall_seconds;
      seconds += st.video_seconds;
      links += "- [`" + file + "`](" + file + "): " + exp + ", camera " + opt.camera + ", " + std::to_string(st.frames) + " frames\n";
    }
  } catch (const Error& e) {
    // all or none: a report that says "skipped" links no video
    for (const char* exp : kVideoExperiments) std::remove((dir + "/video_" + exp + ".mp4").c_str());
    std::fprintf(stderr, "warning: no videos: %s\n", e.what());
    md << "Videos skipped: " << e.what() << "\n\n";
    return md.str();
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "rendered %.1f s of video in %.1f s (960x360, 15 fps).\n\n", seconds, wall);
  md << "PSMC (left) against PID (right) on the torque loop of eq. (31), the reference as a translucent green "
        "ghost, the contact or push force as a red arrow (4 mm/N; `psmc render`, docs/render.md); "
     << buf << links << "\n";
  return md.str();
}

}  // namespace

void add_paper_command(CLI::App& app) {
  auto out = std::make_shared<std::string>("out/paper");
  auto force = std::make_shared<bool>(false);
  auto allow_unstable = std::make_shared<bool>(false);
  auto allow_faults = std::make_shared<bool>(false);
  auto no_video = std::make_shared<bool>(false);
  CLI::App* sub = app.add_subcommand("paper", "reproduce the paper's Fig. 5-8 on its arm, the built-in compact4 (no --urdf: run a scenario for another robot): runs, metrics.json, figures and report.md");
  sub->add_option("--out", *out, "output directory")->capture_default_str();
  sub->add_flag("--force", *force, "overwrite the results of an earlier run in the output directory");
  sub->add_flag("--allow-unstable", *allow_unstable,
                "run even if a run's linearised loop is unstable at an operating point (otherwise exit 3)");
  sub->add_flag("--allow-faults", *allow_faults,
                "exit 0 even if one of the nine paper runs faulted or diverged (otherwise exit 4)");
  sub->add_flag("--no-video", *no_video, "do not render the videos of the interaction runs (docs/render.md)");
  sub->callback([out, force, allow_unstable, allow_faults, no_video]() {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string& dir = *out;
    const std::vector<ExperimentRun>& runs = paper_runs();
    const StopOnSignal stop;
    // every run read and its loop checked before the first one (docs/stability.md)
    const BatchOptions batch_opt{*allow_unstable, stop.flag(), ""};
    std::vector<ExperimentOutcome> batch = load_batch(runs, batch_opt);
    // refuse a bad --out (a file, unwritable, another run's results) before any run
    std::vector<std::string> files = {"report.md", "interaction/metrics.json", "interaction/fig_interaction.png"};
    for (const ExperimentRun& r : runs) files.push_back(r.name + ".csv");
    for (const char* exp : kVideoExperiments) files.push_back(std::string("video_") + exp + ".mp4");
    for (const std::string& f : io::paper_figure_names())
      for (const char* ext : {".png", ".svg"}) files.push_back(f + ext);
    io::prepare_output_directory(dir, files, *force);
    try {
      run_batch(batch, dir, batch_opt);
    } catch (const InterruptedError& e) {
      stop.throw_interrupted(std::string("psmc paper: ") + e.what() + "; the report was not written");
    }
    std::vector<PaperOutcome> outcomes;
    outcomes.reserve(batch.size());
    for (ExperimentOutcome& o : batch) outcomes.push_back(paper_outcome(std::move(o)));
    // interaction runs (docs/interaction.md): wall, push, clamp × four controllers, in DIR/interaction/
    std::vector<io::InteractionOutcome> inter;
    try {
      inter = io::run_interaction_experiments(dir + "/interaction", {*allow_unstable, stop.flag(), "interaction "});
    } catch (const InterruptedError& e) {
      stop.throw_interrupted(std::string("psmc paper: interaction ") + e.what() + "; the report was not written");
    }

    // figures: a Python with matplotlib, or a report that says there are none
    io::ReportContext ctx;
    if (const auto py = io::find_plot_python()) {
      std::fprintf(stderr, "drawing figures with %s\n", py->c_str());
      const int rc = io::run_plot_tool(*py, dir);
      ctx.figures_drawn = rc == 0;
      if (rc != 0) ctx.figures_note = "tools/plot_paper.py failed (exit status " + std::to_string(rc) + ")";
    } else {
      ctx.figures_note = "no Python interpreter with matplotlib was found (tried /usr/bin/python3 and python3)";
    }
    if (!ctx.figures_drawn) {
      std::fprintf(stderr, "warning: no figures: %s\n", ctx.figures_note.c_str());
      // figures of an earlier run (--force) would not show these logs
      for (const std::string& f : io::paper_figure_names())
        for (const char* ext : {".png", ".svg"}) std::remove((dir + "/" + f + ext).c_str());
    }
    ctx.interaction = &inter;
    ctx.interaction_figures_note = ctx.figures_note;
    if (const auto py = io::find_plot_python()) {
      const int rc = io::run_plot_tool(*py, dir + "/interaction", "plot_interaction.py");
      ctx.interaction_figures_drawn = rc == 0;
      if (rc != 0) ctx.interaction_figures_note = "tools/plot_interaction.py failed (exit status " + std::to_string(rc) + ")";
    }
    if (!ctx.interaction_figures_drawn) std::remove((dir + "/interaction/fig_interaction.png").c_str());
    // videos of an earlier run (--force) would not show these runs
    for (const char* exp : kVideoExperiments) std::remove((dir + "/video_" + exp + ".mp4").c_str());
    if (*no_video) {
      ctx.videos_md = "### Videos of the interaction runs\n\nNot rendered (`--no-video`).\n\n";
    } else {
      ctx.videos_md = render_paper_videos(dir, inter);
    }

    stop.throw_if_stopped("psmc paper stopped while drawing the figures; the report was not written");
    const std::vector<Claim> claims = assess_claims(outcomes);
    ctx.total_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // every file above and the report are written atomically (io::write_file_atomically)
    io::write_paper_report(dir + "/report.md", outcomes, claims, ctx);
    std::printf("%s", io::paper_summary(outcomes, claims).c_str());
    std::printf("wrote %s/{%zu CSV logs, metrics.json, report.md%s} in %.2f s\n", dir.c_str(), runs.size(),
                ctx.figures_drawn ? ", figures" : "", ctx.total_wall_s);
    // a faulted or diverged paper run is not a reproduction (the interaction runs' faults are
    // findings of their own, reported in report.md)
    std::string failed;
    for (const PaperOutcome& o : outcomes)
      if (o.result.sim.health().status != RunStatus::ok)
        failed.append(failed.empty() ? "" : ", ").append(o.run.name + " " + to_string(o.result.sim.health().status));
    if (!failed.empty() && !*allow_faults)
      throw ExitStatus{kExitFailedRun, "paper runs failed: " + failed + " (results written; --allow-faults exits 0)"};
  });
}

}  // namespace psmc::cli
