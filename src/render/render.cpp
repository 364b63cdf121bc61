// Rendered video of runs (render.hpp, docs/render.md): each frame replays the logs' q in MuJoCo
// (kinematics only: psmc computed the run), adds the reference pose q_d as a translucent ghost
// (the dynamic geoms of a second mjData), the force arrows and the hands of clamps and pushes,
// renders offscreen and pipes the RGB rows to ffmpeg.
#include "psmc/render/render.hpp"

#include <mujoco/mujoco.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "gl_context.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/files.hpp"
#include "psmc/io/suggest.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"

namespace psmc::render {

namespace {

const std::vector<std::string> kCameras = {"overview", "front", "side", "top"};
// the scene's camera distance to its target, scaled for video
constexpr double kCameraDistance = 0.65;

std::string extension(const std::string& out) { return std::filesystem::path(out).extension().string(); }

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The encoder's arguments after the raw-video input, per output kind.
std::string encoder_args(const std::string& ext) {
  if (ext == ".mp4") return "-c:v libx264 -preset ultrafast -crf 23 -pix_fmt yuv420p -movflags +faststart -f mp4";
  if (ext == ".gif") return "-vf \"split[a][b];[a]palettegen=stats_mode=diff[p];[b][p]paletteuse\" -f gif";
  return "-frames:v 1 -c:v png -f image2";
}

// The status the overlay shows at time t: "ok" until the run's first fault or divergence.
std::string status_at(const RunLog& log, double t) {
  if (log.divergence_time_s && t >= *log.divergence_time_s) return "diverged";
  if (log.fault_time_s && t >= *log.fault_time_s) return "faulted";
  return log.status.empty() ? "-" : "ok";
}

// A pipe to ffmpeg that is closed (and its temporary removed) on every path.
struct Encoder {
  std::FILE* pipe = nullptr;
  std::string tmp, out;
  void (*old_sigpipe)(int) = SIG_DFL;
  Encoder(const std::string& ffmpeg, const std::string& out_, int w, int h, double fps) : tmp(io::temporary_path(out_)), out(out_) {
    char input[160];
    std::snprintf(input, sizeof input, "-f rawvideo -pix_fmt rgb24 -s %dx%d -r %.9g -i -", w, h, fps);
    const std::string cmd = shell_quote(ffmpeg) + " -hide_banner -loglevel error -nostdin -y " + input + " " +
                            encoder_args(extension(out)) + " " + shell_quote(tmp);
    // a dying ffmpeg must give a write error, not kill psmc
    old_sigpipe = std::signal(SIGPIPE, SIG_IGN);
    pipe = popen(cmd.c_str(), "w");
    if (!pipe) {
      std::signal(SIGPIPE, old_sigpipe);
      throw Error("could not start " + ffmpeg);
    }
  }
  void write(const std::vector<unsigned char>& rgb) {
    if (std::fwrite(rgb.data(), 1, rgb.size(), pipe) != rgb.size())
      throw Error("ffmpeg stopped reading frames while writing " + out + " (see its message above)");
  }
  // Waits for ffmpeg and renames its output; throws if it failed.
  void finish() {
    const int rc = pclose(pipe);
    pipe = nullptr;
    std::signal(SIGPIPE, old_sigpipe);
    if (rc != 0) {
      std::remove(tmp.c_str());
      throw Error("ffmpeg failed writing " + out + " (exit status " + std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : rc) +
                  ", its message above)");
    }
    io::commit_file(tmp, out);
  }
  ~Encoder() {
    if (!pipe) return;
    pclose(pipe);
    std::signal(SIGPIPE, old_sigpipe);
    std::remove(tmp.c_str());
  }
};

// One panel's overlay text: label and scenario top left, time, status and forces bottom left.
void overlay(const RenderScene& scene, const RunLog& log, const std::string& label, const FrameState& s, const mjrRect& vp,
             const mjrContext& con) {
  const std::string top = (label.empty() ? log.controller : label) + "\n" + scene.title;
  mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, vp, top.c_str(), nullptr, &con);
  char b[64];
  std::snprintf(b, sizeof b, "%.3f s", s.t);
  std::string names = "t\nstatus", values = std::string(b) + "\n" + status_at(log, s.t);
  for (Eigen::Index i = 0; i < s.force.size() && i < static_cast<Eigen::Index>(scene.interaction.items.size()); ++i) {
    std::snprintf(b, sizeof b, "%.1f N", s.force[i]);
    names += "\n" + scene.interaction.items[i].name;
    values += "\n" + std::string(b);
  }
  mjr_overlay(mjFONT_NORMAL, mjGRID_BOTTOMLEFT, vp, names.c_str(), values.c_str(), &con);
}

// Appends a decor geom to the scene (when there is room).
mjvGeom* add_geom(mjvScene& scn) {
  if (scn.ngeom >= scn.maxgeom) return nullptr;
  mjvGeom* g = scn.geoms + scn.ngeom++;
  mjv_initGeom(g, mjGEOM_NONE, nullptr, nullptr, nullptr, nullptr);
  g->category = mjCAT_DECOR;
  g->objtype = mjOBJ_UNKNOWN;
  g->objid = -1;
  return g;
}

void add_sphere(mjvScene& scn, const Eigen::Vector3d& p, double r, const float rgba[4]) {
  mjvGeom* g = add_geom(scn);
  if (!g) return;
  const mjtNum size[3] = {r, r, r}, pos[3] = {p.x(), p.y(), p.z()};
  mjv_initGeom(g, mjGEOM_SPHERE, size, pos, nullptr, rgba);
  g->category = mjCAT_DECOR;
}

void add_arrow(mjvScene& scn, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const float rgba[4]) {
  mjvGeom* g = add_geom(scn);
  if (!g) return;
  mjv_initGeom(g, mjGEOM_ARROW, nullptr, nullptr, nullptr, rgba);
  g->category = mjCAT_DECOR;
  mjv_makeConnector(g, mjGEOM_ARROW, 0.02, a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
}

// The interactions at frame state s: a clamp's hand at its anchor, a push's hand at the point,
// each force as an arrow from its point along the force, opt.force_scale metres per newton.
void add_interactions(const RenderScene& scene, const RunLog& log, const FrameState& s, const VideoOptions& opt, Data& kin,
                      mjvScene& scn) {
  const InteractionSpec& spec = scene.interaction;
  if (spec.empty()) return;
  static const float hand[4] = {0.9f, 0.7f, 0.6f, 0.9f}, arrow[4] = {0.9f, 0.15f, 0.1f, 1.0f};
  forward_kinematics(scene.model, kin, s.q);
  for (std::size_t i = 0; i < spec.items.size(); ++i) {
    const Interaction& it = spec.items[i];
    const Eigen::Vector3d p = point_position(kin, it.point);
    const bool active = it.window.contains(s.t);
    Eigen::Vector3d dir = Eigen::Vector3d::Zero();
    if (it.kind == InteractionKind::wall) {
      dir = it.shape == WallShape::plane ? it.normal.normalized() : (p - it.position).normalized();
    } else if (it.kind == InteractionKind::push) {
      if (active) add_sphere(scn, p - 0.05 * it.force.normalized(), 0.035, hand);
      dir = it.force.normalized();
    } else if (active) {
      // the anchor: the point where the clamp closed (its position at the window's start)
      FrameState at;
      sample_log(log, it.window.start, at);
      Data d0(scene.model);
      forward_kinematics(scene.model, d0, at.q);
      const Eigen::Vector3d anchor = point_position(d0, it.point);
      add_sphere(scn, anchor, 0.04, hand);
      if ((anchor - p).norm() > 1e-9) dir = (anchor - p).normalized();
    }
    const double F = static_cast<Eigen::Index>(i) < s.force.size() ? s.force[static_cast<Eigen::Index>(i)] : 0.0;
    const double L = std::min(0.6, opt.force_scale * std::abs(F));
    if (std::isfinite(L) && L > 0.005 && dir.allFinite() && dir.norm() > 0.5) add_arrow(scn, p, p + L * dir, arrow);
  }
}

}  // namespace

std::string find_ffmpeg(const VideoOptions& opt) {
  std::string name = opt.ffmpeg;
  if (name.empty()) {
    const char* env = std::getenv("PSMC_FFMPEG");
    name = env && *env ? env : "ffmpeg";
  }
  auto executable = [](const std::string& p) { return std::filesystem::is_regular_file(p) && access(p.c_str(), X_OK) == 0; };
  if (name.find('/') != std::string::npos) {
    if (executable(name)) return name;
  } else if (const char* path = std::getenv("PATH")) {
    std::string dirs = path;
    for (std::size_t a = 0; a <= dirs.size();) {
      const std::size_t b = std::min(dirs.find(':', a), dirs.size());
      const std::string cand = (b > a ? dirs.substr(a, b - a) : std::string(".")) + "/" + name;
      if (executable(cand)) return cand;
      a = b + 1;
    }
  }
  throw Error("psmc render needs the ffmpeg program to encode video: '" + name +
              "' is not an executable file (PSMC_FFMPEG or PATH). Debian: apt-get install ffmpeg");
}

void check_video_options(const RenderScene& scene, const VideoOptions& opt, const std::string& out) {
  (void)scene;
  const std::string ext = extension(out);
  if (ext != ".mp4" && ext != ".gif" && ext != ".png")
    throw InputError(out, "--out", "expected a .mp4 or .gif video (or a .png still), got '" + ext + "'");
  if (opt.width < 16 || opt.width > 4096 || opt.width % 2 || opt.height < 16 || opt.height > 4096 || opt.height % 2)
    throw InputError("", "--width/--height", std::to_string(opt.width) + "x" + std::to_string(opt.height) +
                                                 ": expected even sizes from 16 to 4096 (H.264 with yuv420p)");
  if (!(opt.fps > 0.0 && opt.fps <= 240.0)) throw InputError("", "--fps", "expected 0 < fps <= 240");
  if (!(opt.speed > 0.0 && std::isfinite(opt.speed))) throw InputError("", "--speed", "expected a finite speed > 0");
  if (std::find(kCameras.begin(), kCameras.end(), opt.camera) == kCameras.end()) {
    const auto best = io::closest_name(opt.camera, kCameras);
    throw InputError("", "--camera", "unknown camera '" + opt.camera + "'" + (best ? ", did you mean '" + *best + "'?" : "") +
                                         " (the cameras: overview, front, side, top)");
  }
}

VideoStats render_video(const RenderScene& scene, const std::vector<RunLog>& runs, const std::vector<std::string>& labels,
                        const VideoOptions& opt, const std::string& out, double still_t) {
  const auto start = std::chrono::steady_clock::now();
  check_video_options(scene, opt, out);
  if (runs.empty()) throw Error("render_video: no run to render");
  for (const RunLog& log : runs)
    if (log.k != scene.model.k)
      throw InputError(log.name + ".csv", "", "the log has " + std::to_string(log.k) + " joints, the scenario's robot " +
                                                  std::to_string(scene.model.k));
  const std::string ffmpeg = find_ffmpeg(opt);
  const bool still = extension(out) == ".png";
  const int W = opt.width, H = opt.height;

  sim::MjModelHandle arm(scene.mjcf, scene.title + "_render.xml");
  mjModel* m = arm.model;
  // the offscreen buffer is the frame (<visual><global offwidth offheight/>)
  m->vis.global.offwidth = W;
  m->vis.global.offheight = H;
  // shadows and 4x multisampling cost ~3x the frame time on llvmpipe (docs/render.md): opt-in
  m->vis.quality.offsamples = opt.shadows ? 4 : 0;
  detail::GlContext gl(W, H);

  // the camera stays where it is at the initial pose (the scene's cameras aim at link 1's subtree)
  mj_forward(m, arm.data);
  const int cam_id = mj_name2id(m, mjOBJ_CAMERA, opt.camera.c_str());
  if (cam_id < 0) throw Error("the scene has no camera '" + opt.camera + "'");
  mjtNum cam_pos[3], cam_mat[9];
  // closer than the exported scene's 2.5 reaches (which leave room to orbit in a viewer): the
  // arm fills more of a video frame, the obstacles stay in view
  const int target = m->cam_targetbodyid[cam_id] >= 0 ? m->cam_targetbodyid[cam_id] : 0;
  for (int a = 0; a < 3; ++a)
    cam_pos[a] = arm.data->subtree_com[3 * target + a] +
                 kCameraDistance * (arm.data->cam_xpos[3 * cam_id + a] - arm.data->subtree_com[3 * target + a]);
  std::copy(arm.data->cam_xmat + 9 * cam_id, arm.data->cam_xmat + 9 * cam_id + 9, cam_mat);

  std::unique_ptr<mjData, void (*)(mjData*)> ghost(mj_makeData(m), mj_deleteData);
  mjvScene scn;
  mjvCamera cam;
  mjvOption vopt;
  mjrContext con;
  mjv_defaultScene(&scn);
  mjv_defaultCamera(&cam);
  mjv_defaultOption(&vopt);
  mjr_defaultContext(&con);
  mjv_makeScene(m, &scn, 2 * m->ngeom + 8 * static_cast<int>(scene.interaction.items.size()) + 16);
  mjr_makeContext(m, &con, W >= 960 ? mjFONTSCALE_150 : mjFONTSCALE_100);
  struct Free {
    mjvScene* s;
    mjrContext* c;
    ~Free() {
      mjr_freeContext(c);
      mjv_freeScene(s);
    }
  } free_gl{&scn, &con};
  mjr_setBuffer(mjFB_OFFSCREEN, &con);
  if (con.currentBuffer != mjFB_OFFSCREEN) throw Error("MuJoCo could not make its offscreen buffer (" + gl.backend() + ")");
  cam.type = mjCAMERA_FIXED;
  cam.fixedcamid = cam_id;
  scn.flags[mjRND_SHADOW] = opt.shadows ? 1 : 0;

  long frames = 1;
  if (!still)
    for (const RunLog& log : runs) frames = std::max(frames, frame_count(log, opt.fps, opt.speed));
  const int panels = static_cast<int>(runs.size());
  const int k = scene.model.k;
  Data kin(scene.model);
  FrameState s;
  std::vector<unsigned char> rgb(static_cast<std::size_t>(W) * H * 3), row_up(rgb.size());
  Encoder enc(ffmpeg, out, W, H, opt.fps);
  for (long f = 0; f < frames; ++f) {
    for (int p = 0; p < panels; ++p) {
      const RunLog& log = runs[p];
      sample_log(log, still ? still_t : std::min(frame_time(log, f, opt.fps, opt.speed), log.t.back()), s);
      for (int i = 0; i < k; ++i) {
        arm.data->qpos[arm.index.q_qpos[i]] = s.q[i];
        ghost->qpos[arm.index.q_qpos[i]] = s.q_d[i];
      }
      mj_kinematics(m, arm.data);
      mj_kinematics(m, ghost.get());
      std::copy(cam_pos, cam_pos + 3, arm.data->cam_xpos + 3 * cam_id);
      std::copy(cam_mat, cam_mat + 9, arm.data->cam_xmat + 9 * cam_id);
      mjv_updateScene(m, arm.data, &vopt, nullptr, &cam, mjCAT_ALL, &scn);
      // the ghost: the arm's own geoms at q_d, translucent green
      const int first = scn.ngeom;
      mjv_addGeoms(m, ghost.get(), &vopt, nullptr, mjCAT_DYNAMIC, &scn);
      for (int g = first; g < scn.ngeom; ++g) {
        scn.geoms[g].rgba[0] = 0.3f;
        scn.geoms[g].rgba[1] = 0.85f;
        scn.geoms[g].rgba[2] = 0.4f;
        scn.geoms[g].rgba[3] = 0.3f;
        scn.geoms[g].category = mjCAT_DECOR;
      }
      add_interactions(scene, log, s, opt, kin, scn);
      const int x0 = p * W / panels, x1 = (p + 1) * W / panels;
      const mjrRect vp = {x0, 0, x1 - x0, H};
      mjr_render(vp, &scn, &con);
      if (opt.overlay) overlay(scene, log, p < static_cast<int>(labels.size()) ? labels[p] : std::string(), s, vp, con);
    }
    mjr_readPixels(row_up.data(), nullptr, mjrRect{0, 0, W, H}, &con);
    // mjr_readPixels gives the rows bottom-up; ffmpeg wants them top-down
    const std::size_t stride = static_cast<std::size_t>(W) * 3;
    for (int r = 0; r < H; ++r)
      std::copy_n(row_up.begin() + static_cast<std::ptrdiff_t>((H - 1 - r) * stride), stride,
                  rgb.begin() + static_cast<std::ptrdiff_t>(r * stride));
    enc.write(rgb);
  }
  enc.finish();
  VideoStats st;
  st.frames = frames;
  st.video_seconds = static_cast<double>(frames) / opt.fps;
  st.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  st.backend = gl.backend();
  return st;
}

}  // namespace psmc::render
