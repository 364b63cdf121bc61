#pragma once
// Rendered video of a run (docs/render.md): the scene of a scenario (model), the offscreen
// renderer and the FFmpeg encoder (the GL and process state), and the free function that
// replays logs through them. The GL context is headless: EGL surfaceless first, OSMesa as the
// fallback, both loaded at run time (dlopen), so this target links no GL library and a machine
// without one gets an error naming what is missing. No MuJoCo or GL type appears here.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "psmc/experiments/scenario.hpp"
#include "psmc/model/model.hpp"
#include "psmc/render/replay.hpp"
#include "psmc/sim/interaction.hpp"

namespace psmc::render {

/// What is drawn: the arm's MJCF scene (floor, lights, the cameras overview/front/side/top of
/// mjcf_from_model's scene, link geometry from the URDF where it has some, obstacles) and the
/// interactions whose force is drawn as an arrow.
struct RenderScene {
  Model model;                 ///< the plant's robot (kinematics of the force points)
  std::string mjcf;            ///< MJCF text of the scene
  InteractionSpec interaction; ///< force arrows (empty: none)
  std::string title;           ///< scenario name, shown in the overlay
};

/// The scene of a scenario: the plant's robot at its initial pose, the interactions' obstacles
/// (obstacles_mjcf), links drawn from the URDF's <visual> (else <collision>) geometry where
/// present (box, cylinder, sphere, a mesh file MuJoCo reads), capsules otherwise.
RenderScene make_render_scene(const Scenario& sc);

/// The URDF's visual (else collision) geometry as MJCF.
struct UrdfGeoms {
  /// [k + 1] geoms per moving body: entry 0 the base (the links before the first moving joint,
  /// world frame), entry i the body of joint i (its frame); "" where the URDF has none.
  std::vector<std::string> bodies;
  /// <mesh> elements for the <asset> section: meshes whose file exists and MuJoCo reads
  /// (binary STL, OBJ, MSH; a path relative to the URDF's folder, or file://); others are left out.
  std::string assets;
};

/// The geoms of `urdf_file`'s chain; fixed joints are merged as in the model's reader. Throws
/// InputError naming the file on an unreadable URDF.
UrdfGeoms urdf_geoms_mjcf(const std::string& urdf_file, int k);

/// How a video is made.
struct VideoOptions {
  int width = 1280, height = 720;  ///< frame size [px], even (H.264 with yuv420p)
  double fps = 30.0;               ///< frames per second of video
  double speed = 1.0;              ///< seconds of run per second of video
  std::string camera = "overview"; ///< a camera of the scene
  double force_scale = 0.004;      ///< arrow length per newton [m/N] (capped at 0.6 m)
  bool shadows = false;            ///< shadows and 4x multisampling (about 3x slower on llvmpipe)
  bool overlay = true;             ///< the time and status text
  /// The ffmpeg binary: "" = $PSMC_FFMPEG if set, else "ffmpeg" on PATH.
  std::string ffmpeg;
};

/// The figures of a render.
struct VideoStats {
  long frames = 0;
  double video_seconds = 0.0;  ///< frames / fps
  double wall_seconds = 0.0;   ///< rendering and encoding
  std::string backend;         ///< "EGL (surfaceless)" or "OSMesa"
};

/// The ffmpeg binary VideoOptions::ffmpeg names, resolved on PATH; throws psmc::Error naming
/// it (and the Debian package) when it is not an executable file.
std::string find_ffmpeg(const VideoOptions& opt);

/// Checks the options (size even and within 16…4096, fps, speed > 0, camera known to the scene,
/// output .mp4, .gif or .png); throws InputError naming the option.
void check_video_options(const RenderScene& scene, const VideoOptions& opt, const std::string& out);

/// Renders the runs side by side (one panel each, same scene, each with its own overlay: the
/// label, time, status and forces) into `out`: .mp4 (H.264, yuv420p) or .gif through ffmpeg,
/// frames at opt.fps for the longest run / opt.speed; .png: the single frame at time `still_t`.
/// Written under a temporary name and renamed when complete. Throws psmc::Error when GL or
/// ffmpeg is missing or fails, InputError on bad options.
VideoStats render_video(const RenderScene& scene, const std::vector<RunLog>& runs, const std::vector<std::string>& labels,
                        const VideoOptions& opt, const std::string& out, double still_t = 0.0);

}  // namespace psmc::render
