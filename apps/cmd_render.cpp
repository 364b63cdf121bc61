// psmc render RUN_DIR [--run NAME] --out FILE.mp4|FILE.gif|FILE.png [--fps 30] [--width 1280 --height 720]
// [--speed 1.0] [--camera NAME] [--scenario S [--set k=v ...]] [--at T]: a video of a run folder of
// `psmc run` through MuJoCo's offscreen renderer and ffmpeg (src/render/, docs/render.md). The
// scene comes from the scenario `psmc run` recorded in RUN_DIR/NAME_scenario.yaml (or --scenario).
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "psmc/errors.hpp"
#include "psmc/experiments/scenario_file.hpp"
#include "psmc/render/render.hpp"

namespace psmc::cli {

namespace {

// The scenario of run NAME in DIR: --scenario if given, else the one psmc run recorded.
Scenario scenario_of_run(const std::string& dir, const std::string& name, const std::string& scenario,
                         const std::vector<std::string>& sets) {
  io::ScenarioReadOptions read(false);  // the scene needs no gains
  if (!scenario.empty()) return io::load_scenario(scenario, sets, read);
  const std::string file = (std::filesystem::path(dir) / (name + "_scenario.yaml")).string();
  if (!std::filesystem::is_regular_file(file))
    throw InputError(file, "", "missing: psmc run writes it beside the log; for another folder (psmc paper's) give --scenario");
  YAML::Node n;
  try {
    n = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw InputError(file, "", std::string("not valid YAML: ") + e.what());
  }
  if (!n["scenario"] || !n["scenario"].IsScalar()) throw InputError(file, "scenario", "expected the scenario file's path");
  std::vector<std::string> recorded;
  if (n["set"])
    for (const auto& s : n["set"]) recorded.push_back(s.as<std::string>());
  recorded.insert(recorded.end(), sets.begin(), sets.end());
  if (n["urdf"]) read.urdf = n["urdf"].as<std::string>();
  if (n["actuators"]) read.actuators = n["actuators"].as<std::string>();
  return io::load_scenario(n["scenario"].as<std::string>(), recorded, read);
}

}  // namespace

void add_render_command(CLI::App& app) {
  struct Opts {
    std::string run_dir, run, out, scenario;
    std::vector<std::string> sets;
    render::VideoOptions video;
    double at = -1.0;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("render", "a video of a run folder (psmc run output): MP4 or GIF, headless (EGL or OSMesa), ffmpeg");
  sub->add_option("run_dir", o->run_dir, "the folder psmc run --out wrote")->required();
  sub->add_option("--run", o->run, "the run to render (default: the folder's only run)");
  sub->add_option("--out", o->out, "FILE.mp4 (H.264) or FILE.gif; FILE.png: one still frame at --at")->required();
  sub->add_option("--fps", o->video.fps, "frames per second of video")->capture_default_str();
  sub->add_option("--width", o->video.width, "frame width [px], even")->capture_default_str();
  sub->add_option("--height", o->video.height, "frame height [px], even")->capture_default_str();
  sub->add_option("--speed", o->video.speed, "seconds of run per second of video")->capture_default_str();
  sub->add_option("--camera", o->video.camera, "overview, front, side or top")->capture_default_str();
  sub->add_option("--scenario", o->scenario, "the run's scenario (default: RUN_DIR/NAME_scenario.yaml, recorded by psmc run)");
  sub->add_option("--set", o->sets, "override a scenario key: dotted.key=YAML value (repeatable)");
  sub->add_flag("--shadows", o->video.shadows, "shadows and 4x multisampling (about 3x slower on a CPU renderer)");
  sub->add_flag("--no-overlay", [o](std::int64_t) { o->video.overlay = false; }, "leave out the time and status text");
  sub->add_option("--at", o->at, "time of a .png still [s] (default: the middle of the run)");
  sub->callback([o]() {
    const std::vector<std::string> names = render::run_names(o->run_dir);
    std::string name = o->run;
    if (name.empty()) {
      if (names.size() != 1) {
        std::string list;
        for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
        throw InputError(o->run_dir, "--run", "the folder has " + std::to_string(names.size()) + " runs (" + list + "): name one");
      }
      name = names.front();
    }
    const render::RunLog log = render::read_run_log(o->run_dir, name);
    const Scenario sc = scenario_of_run(o->run_dir, name, o->scenario, o->sets);
    const render::RenderScene scene = render::make_render_scene(sc);
    const double at = o->at >= 0.0 ? o->at : 0.5 * (log.t.front() + log.t.back());
    const render::VideoStats st = render::render_video(scene, {log}, {}, o->video, o->out, at);
    if (std::filesystem::path(o->out).extension() == ".png") {
      std::printf("wrote %s: the frame at t = %g s, %dx%d, %s, in %.2f s\n", o->out.c_str(), at, o->video.width,
                  o->video.height, st.backend.c_str(), st.wall_seconds);
      return;
    }
    std::printf("wrote %s: %ld frame%s, %.3g s of video at %g fps, %dx%d, %s, rendered in %.2f s (%.2f s per second of video)\n",
                o->out.c_str(), st.frames, st.frames == 1 ? "" : "s", st.video_seconds, o->video.fps, o->video.width,
                o->video.height, st.backend.c_str(), st.wall_seconds, st.wall_seconds / st.video_seconds);
  });
}

}  // namespace psmc::cli
