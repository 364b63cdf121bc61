// psmc render (docs/render.md): the frames against pixel statistics, the video against ffprobe,
// the log reader against hand-computed rows, and the missing-dependency errors. Small frames
// (160x120) and short runs; the renders go through the CLI as a user's do.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include <cstdint>

#include "psmc/experiments/scenario_file.hpp"
#include "psmc/render/render.hpp"
#include "psmc/render/replay.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"
#include "tolerances.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kW = 160, kH = 120;

struct Out {
  int rc;
  std::string text;
};

// Runs a shell command in the source tree; stdout and stderr together.
Out sh(const std::string& cmd) {
  std::FILE* p = popen(("cd " PSMC_SOURCE_DIR " && " + cmd + " 2>&1").c_str(), "r");
  std::string text;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) text.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, text};
}

std::string cli() { return std::string(PSMC_CLI); }

using Frame = std::vector<unsigned char>;

// The frames of a video (or image) decoded by ffmpeg to RGB.
std::vector<Frame> decode(const std::string& file) {
  std::FILE* p = popen(("ffmpeg -v error -i '" + file + "' -f rawvideo -pix_fmt rgb24 -").c_str(), "r");
  std::vector<Frame> frames;
  Frame f(static_cast<std::size_t>(kW) * kH * 3);
  while (std::fread(f.data(), 1, f.size(), p) == f.size()) frames.push_back(f);
  pclose(p);
  return frames;
}

double stddev(const Frame& f) {
  double s = 0, s2 = 0;
  for (unsigned char c : f) {
    s += c;
    s2 += double(c) * c;
  }
  const double n = static_cast<double>(f.size()), m = s / n;
  return std::sqrt(std::max(0.0, s2 / n - m * m));
}

// Fraction of pixels with a channel differing by more than tol::pixel_change.
double changed(const Frame& a, const Frame& b) {
  long n = 0;
  for (std::size_t i = 0; i < a.size(); i += 3)
    n += std::abs(a[i] - b[i]) > psmc::tol::pixel_change || std::abs(a[i + 1] - b[i + 1]) > psmc::tol::pixel_change ||
         std::abs(a[i + 2] - b[i + 2]) > psmc::tol::pixel_change;
  return static_cast<double>(n) / static_cast<double>(a.size() / 3);
}

// Pixels of the force arrow's red (0.9, 0.15, 0.1), lit or in shade.
long red_pixels(const Frame& f) {
  long n = 0;
  for (std::size_t i = 0; i < f.size(); i += 3) n += f[i] > 120 && f[i + 1] < 0.45 * f[i] && f[i + 2] < 0.45 * f[i];
  return n;
}

class Render : public ::testing::Test {
 protected:
  static fs::path dir_;
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("psmc_render_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // a 1 s step logged every 10th sample; a run that holds its initial pose; the wall
    ASSERT_EQ(sh(cli() + " run scenarios/step.yaml --out " + (dir_ / "step").string() + " --set duration=1.0 --set output.every=10").rc, 0);
    ASSERT_EQ(sh(cli() + " run scenarios/step.yaml --out " + (dir_ / "still").string() +
                 " --set duration=0.5 --set 'reference={all: 0}'").rc, 0);
    ASSERT_EQ(sh(cli() + " run scenarios/wall.yaml --out " + (dir_ / "wall").string() + " --set duration=1.5").rc, 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string render(const std::string& run, const std::string& out, const std::string& extra = "") {
    const std::string file = (dir_ / out).string();
    const Out o = sh(cli() + " render " + (dir_ / run).string() + " --out " + file + " --width 160 --height 120 " + extra);
    EXPECT_EQ(o.rc, 0) << o.text;
    return file;
  }
};
fs::path Render::dir_;

TEST_F(Render, FrameIsNotBlank) {
  const auto frames = decode(render("step", "step.mp4", "--fps 10"));
  ASSERT_FALSE(frames.empty());
  EXPECT_GT(stddev(frames.front()), psmc::tol::frame_not_blank_stddev);
  EXPECT_GT(stddev(frames.back()), psmc::tol::frame_not_blank_stddev);
}

TEST_F(Render, ArmMovesInAStepRunAndNotInAStillOne) {
  const auto step = decode(render("step", "step_plain.mp4", "--fps 10 --no-overlay"));
  const auto still = decode(render("still", "still_plain.mp4", "--fps 10 --no-overlay"));
  ASSERT_GE(step.size(), 2u);
  ASSERT_GE(still.size(), 2u);
  // the step moves every joint by 0.5 rad; the run at rest must not change the picture
  EXPECT_GT(changed(step.front(), step.back()), psmc::tol::arm_moved_pixels);
  // frames 2 (t = 0.2 s) and the last (0.9 s) show the same ghost (q_d = 0.5 rad since the step at
  // 0.1 s): what changes between them is the arm itself
  EXPECT_GT(changed(step[2], step.back()), psmc::tol::arm_moved_pixels);
  EXPECT_LT(changed(still.front(), still.back()), 0.1 * psmc::tol::arm_moved_pixels);
}

TEST_F(Render, TwoRendersAreIdenticalFrameByFrame) {
  const auto a = decode(render("step", "a.mp4", "--fps 10"));
  const auto b = decode(render("step", "b.mp4", "--fps 10"));
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i] == b[i]) << "frame " << i;
}

TEST_F(Render, FrameCountAndDurationMatchTheRunAndFps) {
  // the run's span from its own log, read here
  std::ifstream csv(dir_ / "step" / "step.csv");
  std::string line, first, last;
  std::getline(csv, line);
  std::getline(csv, first);
  while (std::getline(csv, line))
    if (!line.empty()) last = line;
  const double span = std::stod(last.substr(0, last.find(','))) - std::stod(first.substr(0, first.find(',')));
  for (const auto& [fps, speed] : {std::pair{10.0, 1.0}, std::pair{12.0, 2.0}}) {
    char extra[64];
    std::snprintf(extra, sizeof extra, "--fps %g --speed %g", fps, speed);
    const std::string file = render("step", "count.mp4", extra);
    const long expected = std::lround(span / speed * fps);
    const Out n = sh("ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 " + file);
    const Out d = sh("ffprobe -v error -show_entries format=duration -of csv=p=0 " + file);
    EXPECT_EQ(std::stol(n.text), expected) << extra;
    EXPECT_NEAR(std::stod(d.text), static_cast<double>(expected) / fps, psmc::tol::video_duration) << extra;
  }
  const auto gif = decode(render("step", "step.gif", "--fps 10"));
  EXPECT_EQ(static_cast<long>(gif.size()), std::lround(span * 10.0));
}

TEST_F(Render, WallForceArrowOnlyInContact) {
  // before the swing (t = 0.1 s) no force; pressed into the wall (t = 1.2 s) the arrow is drawn
  const auto before = decode(render("wall", "before.png", "--at 0.1 --no-overlay --camera side"));
  const auto contact = decode(render("wall", "contact.png", "--at 1.2 --no-overlay --camera side"));
  ASSERT_EQ(before.size(), 1u);
  ASSERT_EQ(contact.size(), 1u);
  EXPECT_EQ(red_pixels(before.front()), 0);
  EXPECT_GT(red_pixels(contact.front()), 4);  // the arrow is ~10 px at 160x120
}

TEST_F(Render, MissingFfmpegIsExit2NamingIt) {
  const Out o = sh("PSMC_FFMPEG=/nonexistent/ffmpeg " + cli() + " render " + (dir_ / "step").string() + " --out " +
                   (dir_ / "x.mp4").string() + " --width 160 --height 120");
  EXPECT_EQ(o.rc, 2) << o.text;
  EXPECT_NE(o.text.find("'/nonexistent/ffmpeg' is not an executable file"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("apt-get install ffmpeg"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(dir_ / "x.mp4"));
}

TEST_F(Render, MissingGlIsExit2NamingBothBackends) {
  const Out o = sh("PSMC_EGL_LIBRARY=/nonexistent/libEGL.so.1 PSMC_OSMESA_LIBRARY=/nonexistent/libOSMesa.so.8 " + cli() +
                   " render " + (dir_ / "step").string() + " --out " + (dir_ / "x.mp4").string() + " --width 160 --height 120");
  EXPECT_EQ(o.rc, 2) << o.text;
  EXPECT_NE(o.text.find("no OpenGL for offscreen rendering"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("cannot load /nonexistent/libEGL.so.1"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("cannot load /nonexistent/libOSMesa.so.8"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(dir_ / "x.mp4"));
}

TEST_F(Render, OsmesaFallbackRendersTheSamePicture) {
  // the OSMesa backend on its own draws the scene too (the fallback where EGL is missing)
  const auto egl = decode(render("step", "egl.png", "--at 0.5 --no-overlay"));
  const Out o = sh("PSMC_GL=osmesa " + cli() + " render " + (dir_ / "step").string() + " --out " + (dir_ / "osm.png").string() +
                   " --width 160 --height 120 --at 0.5 --no-overlay");
  ASSERT_EQ(o.rc, 0) << o.text;
  EXPECT_NE(o.text.find("OSMesa"), std::string::npos) << o.text;
  const auto f = decode((dir_ / "osm.png").string());
  ASSERT_EQ(f.size(), 1u);
  ASSERT_EQ(egl.size(), 1u);
  EXPECT_LT(changed(egl.front(), f.front()), psmc::tol::arm_moved_pixels);
}

TEST_F(Render, BadOptionsAreExit2) {
  const std::string base = cli() + " render " + (dir_ / "step").string() + " --out " + (dir_ / "x.mp4").string();
  Out o = sh(base + " --width 161 --height 120");
  EXPECT_EQ(o.rc, 2);
  EXPECT_NE(o.text.find("expected even sizes"), std::string::npos) << o.text;
  o = sh(base + " --camera fornt");
  EXPECT_EQ(o.rc, 2);
  EXPECT_NE(o.text.find("did you mean 'front'?"), std::string::npos) << o.text;
  o = sh(cli() + " render " + (dir_ / "step").string() + " --out " + (dir_ / "x.avi").string());
  EXPECT_EQ(o.rc, 2);
  EXPECT_NE(o.text.find("expected a .mp4 or .gif"), std::string::npos) << o.text;
  o = sh(cli() + " render " + (dir_ / "nothing").string() + " --out " + (dir_ / "x.mp4").string());
  EXPECT_EQ(o.rc, 2);
  EXPECT_NE(o.text.find("not a directory"), std::string::npos) << o.text;
}

// psmc paper's videos: the ctest fixture PaperEndToEnd.RunOnce ran `psmc paper` into
// $PSMC_PAPER_E2E_DIR/out (tests/run_paper_once.cmake)
TEST(RenderPaper, VideosOfTheInteractionRunsAreLinkedFromTheReport) {
  const char* e2e = std::getenv("PSMC_PAPER_E2E_DIR");
  if (!e2e) GTEST_SKIP() << "run under ctest (fixture PaperEndToEnd.RunOnce)";
  const fs::path out = fs::path(e2e) / "out";
  std::ifstream in(out / "report.md");
  std::stringstream report;
  report << in.rdbuf();
  for (const std::string exp : {"wall", "push", "clamp"}) {
    const fs::path video = out / ("video_" + exp + ".mp4");
    ASSERT_TRUE(fs::exists(video)) << video;
    EXPECT_NE(report.str().find("](video_" + exp + ".mp4)"), std::string::npos) << exp;
    // one frame per 1/15 s of the PSMC run's log (both panels' runs last as long)
    psmc::render::RunLog log = psmc::render::read_run_log((out / "interaction").string(), exp + "_psmc");
    const Out n = sh("ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 " +
                     video.string());
    EXPECT_EQ(std::stol(n.text), std::lround((log.t.back() - log.t.front()) * 15.0)) << exp;
  }
}

TEST(RenderPaper, WithoutFfmpegThePaperSucceedsAndTheReportSaysWhy) {
  const fs::path d = fs::temp_directory_path() / ("psmc_render_paper_" + std::to_string(getpid()));
  fs::remove_all(d);
  const Out o = sh("PSMC_FFMPEG=/nonexistent/ffmpeg " + cli() + " paper --out " + d.string());
  EXPECT_EQ(o.rc, 0) << o.text;
  std::ifstream in(d / "report.md");
  std::stringstream report;
  report << in.rdbuf();
  EXPECT_NE(report.str().find("Videos skipped: psmc render needs the ffmpeg program"), std::string::npos);
  for (const std::string exp : {"wall", "push", "clamp"}) EXPECT_FALSE(fs::exists(d / ("video_" + exp + ".mp4"))) << exp;
  fs::remove_all(d);
}

// A binary STL tetrahedron with corners 0, a e_x, a e_y, a e_z (MuJoCo reads binary STL only).
void write_tetrahedron(const fs::path& file, float a) {
  std::ofstream f(file, std::ios::binary);
  const std::string header(80, ' ');
  f.write(header.data(), 80);
  const float v[4][3] = {{0, 0, 0}, {a, 0, 0}, {0, a, 0}, {0, 0, a}};
  const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const std::uint32_t n = 4;
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& face : faces) {
    const float normal[3] = {0, 0, 0};
    f.write(reinterpret_cast<const char*>(normal), 12);
    for (int c : face) f.write(reinterpret_cast<const char*>(v[c]), 12);
    const std::uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

TEST(RenderScene, UrdfMeshesBecomeMujocoMeshesAndUnreadableOnesCapsules) {
  const fs::path d = fs::temp_directory_path() / ("psmc_render_mesh_" + std::to_string(getpid()));
  fs::create_directories(d);
  write_tetrahedron(d / "tet.stl", 0.1f);
  // compact4 with the forearm's cylinder as a mesh next to the URDF, the upper arm's as a ROS
  // package mesh (not resolvable here)
  std::ifstream in(PSMC_SOURCE_DIR "/models/compact4.urdf");
  std::stringstream urdf;
  urdf << in.rdbuf();
  std::string text = urdf.str();
  const std::string forearm = "<cylinder radius=\"0.035\" length=\"0.32\"/>", upper = "<cylinder radius=\"0.04\" length=\"0.30\"/>";
  ASSERT_NE(text.find(forearm), std::string::npos);
  ASSERT_NE(text.find(upper), std::string::npos);
  text.replace(text.find(forearm), forearm.size(), "<mesh filename=\"tet.stl\" scale=\"2 2 2\"/>");
  text.replace(text.find(upper), upper.size(), "<mesh filename=\"package://arm/upper.stl\"/>");
  std::ofstream(d / "mesh_arm.urdf") << text;
  const psmc::render::UrdfGeoms g = psmc::render::urdf_geoms_mjcf((d / "mesh_arm.urdf").string(), 4);
  ASSERT_EQ(g.bodies.size(), 5u);
  EXPECT_NE(g.assets.find("file=\"" + (d / "tet.stl").string() + "\" scale=\"2 2 2\""), std::string::npos) << g.assets;
  EXPECT_EQ(g.assets.find("upper.stl"), std::string::npos) << g.assets;
  EXPECT_NE(g.bodies[4].find("type=\"mesh\" mesh=\"urdf_mesh1\""), std::string::npos) << g.bodies[4];
  EXPECT_EQ(g.bodies[3], "");  // the package mesh: the link keeps its capsule
  EXPECT_NE(g.bodies[1].find("type=\"sphere\""), std::string::npos) << g.bodies[1];
  // MuJoCo compiles the scene with the mesh
  psmc::io::ScenarioReadOptions read(false);
  read.urdf = (d / "mesh_arm.urdf").string();
  read.actuators = PSMC_SOURCE_DIR "/models/compact4.yaml";
  const psmc::Scenario sc = psmc::io::load_scenario(PSMC_SOURCE_DIR "/scenarios/step.yaml", {}, read);
  const psmc::render::RenderScene scene = psmc::render::make_render_scene(sc);
  const psmc::sim::MjModelHandle h(scene.mjcf, "mesh_arm.xml");
  EXPECT_EQ(h.model->nmesh, 1);
  EXPECT_GE(mj_name2id(h.model, mjOBJ_GEOM, "bone3"), 0);  // the upper arm's capsule
  EXPECT_LT(mj_name2id(h.model, mjOBJ_GEOM, "bone4"), 0);  // the forearm is its mesh
  fs::remove_all(d);
}

TEST(RenderLog, InterpolatesBetweenRowsAndCountsFrames) {
  const fs::path d = fs::temp_directory_path() / ("psmc_render_log_" + std::to_string(getpid()));
  fs::create_directories(d);
  {
    std::ofstream f(d / "r.csv");
    f << "t,qd1,q1,dq1\n0,1,0,0\n0.1,1,0.2,0\n0.2,1,0.6,0\n";
  }
  const psmc::render::RunLog log = psmc::render::read_run_log(d.string(), "r");
  ASSERT_EQ(log.k, 1);
  psmc::render::FrameState s;
  psmc::render::sample_log(log, 0.15, s);
  EXPECT_NEAR(s.q[0], 0.4, psmc::tol::log_interpolation);
  EXPECT_NEAR(s.q_d[0], 1.0, psmc::tol::log_interpolation);
  psmc::render::sample_log(log, 0.025, s);
  EXPECT_NEAR(s.q[0], 0.05, psmc::tol::log_interpolation);
  psmc::render::sample_log(log, 5.0, s);  // past the end: the last row
  EXPECT_NEAR(s.q[0], 0.6, psmc::tol::log_interpolation);
  EXPECT_EQ(psmc::render::frame_count(log, 30.0, 1.0), 6);   // 0.2 s at 30 fps
  EXPECT_EQ(psmc::render::frame_count(log, 30.0, 0.5), 12);  // slowed down twice
  EXPECT_NEAR(psmc::render::frame_time(log, 3, 30.0, 0.5), 0.05, psmc::tol::log_interpolation);
  {
    std::ofstream f(d / "bad.csv");
    f << "t,qd1,q1\n0,1,0\n0,1,x\n";
  }
  try {
    psmc::render::read_run_log(d.string(), "bad");
    ADD_FAILURE() << "a bad log was read";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("row 3, column q1: not a number: 'x'"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

}  // namespace
