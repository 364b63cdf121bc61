// The scene of a rendered run (docs/render.md): mjcf_from_model's scene with the URDF's own link
// geometry and the walls of the interactions; clamps and pushes are drawn per frame (render.cpp).
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "psmc/errors.hpp"
#include "psmc/render/render.hpp"
#include "psmc/sim/mujoco/mujoco_model.hpp"

namespace psmc::render {

namespace {

std::string v3(const Eigen::Vector3d& v) {
  char b[96];
  std::snprintf(b, sizeof b, "%.9g %.9g %.9g", v.x(), v.y(), v.z());
  return b;
}

Eigen::Matrix3d rotation(const urdf::Rotation& r) { return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix(); }
Eigen::Vector3d vec(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

// The file of a URDF mesh (relative to the URDF's folder, or file://), if MuJoCo can read it.
std::string mesh_file(const std::string& name, const std::filesystem::path& urdf_dir) {
  namespace fs = std::filesystem;
  std::string f = name.rfind("file://", 0) == 0 ? name.substr(7) : name;
  if (f.find("://") != std::string::npos) return "";  // package:// needs a ROS package path
  fs::path path = fs::path(f).is_absolute() ? fs::path(f) : urdf_dir / f;
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if ((ext != ".stl" && ext != ".obj" && ext != ".msh") || !fs::is_regular_file(path)) return "";
  return fs::absolute(path).lexically_normal().string();
}

// One <geom> of a URDF geometry at (R, p) in the body frame; "" for a mesh MuJoCo cannot read
// (drawn as the capsule). A mesh adds its <mesh> to `assets`.
std::string geom_mjcf(const urdf::Geometry& g, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, const std::string& rgba,
                      const std::filesystem::path& urdf_dir, std::string& assets) {
  char size[128] = "";
  std::string mesh;
  const char* type = nullptr;
  if (g.type == urdf::Geometry::MESH) {
    const auto& m = static_cast<const urdf::Mesh&>(g);
    const std::string file = mesh_file(m.filename, urdf_dir);
    if (file.empty()) return "";
    mesh = "urdf_mesh" + std::to_string(std::count(assets.begin(), assets.end(), '\n') + 1);
    assets += "    <mesh name=\"" + mesh + "\" file=\"" + file + "\" scale=\"" + v3(Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z)) + "\"/>\n";
    type = "mesh";
  } else if (g.type == urdf::Geometry::SPHERE) {
    type = "sphere";
    std::snprintf(size, sizeof size, "%.9g", static_cast<const urdf::Sphere&>(g).radius);
  } else if (g.type == urdf::Geometry::BOX) {
    const urdf::Vector3& d = static_cast<const urdf::Box&>(g).dim;
    type = "box";
    std::snprintf(size, sizeof size, "%.9g %.9g %.9g", 0.5 * d.x, 0.5 * d.y, 0.5 * d.z);
  } else if (g.type == urdf::Geometry::CYLINDER) {
    const auto& c = static_cast<const urdf::Cylinder&>(g);
    type = "cylinder";  // both along the local z axis; MuJoCo's size is (radius, half length)
    std::snprintf(size, sizeof size, "%.9g %.9g", c.radius, 0.5 * c.length);
  } else {
    return "";
  }
  const Eigen::Quaterniond q(R);
  char quat[128];
  std::snprintf(quat, sizeof quat, "%.9g %.9g %.9g %.9g", q.w(), q.x(), q.y(), q.z());
  const std::string shape = mesh.empty() ? std::string("\" size=\"") + size : "\" mesh=\"" + mesh;
  return std::string("      <geom type=\"") + type + shape + "\" pos=\"" + v3(p) + "\" quat=\"" + quat + "\" rgba=\"" + rgba +
         "\" contype=\"0\" conaffinity=\"0\"/>\n";
}

// The geoms of one URDF link whose frame is (R, p) in its body: its visuals, else its collisions.
std::string link_geoms(const urdf::Link& link, const Eigen::Matrix3d& R, const Eigen::Vector3d& p,
                       const std::filesystem::path& dir, std::string& assets) {
  std::string x;
  for (const auto& v : link.visual_array) {
    if (!v || !v->geometry) continue;
    std::string rgba = "0.62 0.64 0.72 1";
    if (v->material && v->material->color.a > 0.0) {
      const urdf::Color& c = v->material->color;
      char b[64];
      std::snprintf(b, sizeof b, "%.3g %.3g %.3g %.3g", c.r, c.g, c.b, c.a);
      rgba = b;
    }
    x += geom_mjcf(*v->geometry, R * rotation(v->origin.rotation), p + R * vec(v->origin.position), rgba, dir, assets);
  }
  if (!x.empty()) return x;
  for (const auto& c : link.collision_array)
    if (c && c->geometry)
      x += geom_mjcf(*c->geometry, R * rotation(c->origin.rotation), p + R * vec(c->origin.position), "0.55 0.6 0.65 1", dir,
                     assets);
  return x;
}

}  // namespace

UrdfGeoms urdf_geoms_mjcf(const std::string& urdf_file, int k) {
  std::ifstream in(urdf_file);
  if (!in) throw InputError(urdf_file, "", "cannot read the URDF for the link geometry");
  std::ostringstream text;
  text << in.rdbuf();
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(text.str());
  if (!urdf || !urdf->getRoot()) throw InputError(urdf_file, "<robot>", "not a valid URDF");
  UrdfGeoms geoms;
  geoms.bodies.resize(static_cast<std::size_t>(k) + 1);
  const std::filesystem::path dir = std::filesystem::path(urdf_file).parent_path();
  // walk the chain as the model's reader does: fixed joints merge a link into the current body
  urdf::LinkConstSharedPtr link = urdf->getRoot();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // the link's frame in its body (world for the base)
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  int body = 0;
  while (link) {
    geoms.bodies[body] += link_geoms(*link, R, p, dir, geoms.assets);
    if (link->child_joints.size() != 1) break;
    const urdf::Joint& J = *link->child_joints.front();
    const Eigen::Matrix3d R_J = rotation(J.parent_to_joint_origin_transform.rotation);
    const Eigen::Vector3d p_J = vec(J.parent_to_joint_origin_transform.position);
    if (J.type == urdf::Joint::FIXED) {
      p += R * p_J;
      R = R * R_J;
    } else {
      if (++body > k) break;
      R.setIdentity();
      p.setZero();
    }
    link = urdf->getLink(J.child_link_name);
  }
  return geoms;
}

RenderScene make_render_scene(const Scenario& sc) {
  RenderScene scene;
  scene.model = sc.plant();
  scene.interaction = sc.interaction;
  scene.title = sc.name;
  const int k = scene.model.k;
  const Eigen::VectorXd q0 = sc.x0.head(k);
  sim::MjcfOptions mjcf = sc.sim.plant.mujoco;
  mjcf.contacts = false;  // drawn only: psmc computed the run
  mjcf.scene = true;
  mjcf.pose = q0;
  mjcf.keyframe = Eigen::VectorXd();
  // the URDF's own geometry where it has some (the model's source is "URDF[ + actuators]")
  const std::string src = scene.model.source.substr(0, scene.model.source.find(" + "));
  UrdfGeoms g;
  if (!src.empty() && std::filesystem::is_regular_file(src)) {
    g = urdf_geoms_mjcf(src, k);
    mjcf.extra_worldbody += g.bodies[0];
    mjcf.link_geoms.assign(g.bodies.begin() + 1, g.bodies.end());
  }
  // walls are fixed: in the model; a clamp's or push's hand follows the run (render.cpp)
  InteractionSpec walls;
  for (const Interaction& it : sc.interaction.items)
    if (it.kind == InteractionKind::wall) walls.items.push_back(it);
  mjcf.extra_worldbody += obstacles_mjcf(scene.model, walls, q0);
  scene.mjcf = sim::mjcf_from_model(scene.model, mjcf);
  // the URDF's meshes: an <asset> section before <worldbody>
  if (!g.assets.empty()) scene.mjcf.insert(scene.mjcf.find("  <worldbody>"), "  <asset>\n" + g.assets + "  </asset>\n");
  return scene;
}

}  // namespace psmc::render
