// The SEA arm as MJCF for MuJoCo 2.2.2, and an RAII owner of the compiled model.
#include "psmc/sim/mujoco/mujoco_model.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <memory>
#include <sstream>

#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"

namespace psmc::sim {

namespace {

// Mass and diagonal inertia of a rotor body: MuJoCo needs > 1e-15 on a moving body even
// with armature; 1e-12 adds 1e-12 kg m² to B (relative 1e-11 for B = 0.1).
constexpr double kRotorMass = 1e-12;

// A number with round-trip precision.
std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

// "prefix<i>" (built by append: GCC 12 warns falsely on "q" + std::to_string(i) under -O2)
std::string indexed(const char* prefix, int i) {
  std::string s(prefix);
  s.append(std::to_string(i));
  return s;
}

std::string vec3(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

// MuJoCo quaternion "w x y z" of a rotation matrix.
std::string quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

// <inertial>: diagonal inertia as given, otherwise principal moments and the principal-axes
// quaternion from our own eigen-decomposition (round-trip precision, a proper rotation).
std::string inertial_element(const Link& L) {
  std::ostringstream s;
  s << "<inertial pos=\"" << vec3(L.com) << "\" mass=\"" << num(L.mass) << "\" ";
  const Eigen::Matrix3d& I = L.inertia;
  if (I(0, 1) == 0.0 && I(0, 2) == 0.0 && I(1, 2) == 0.0) {
    s << "diaginertia=\"" << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << "\"/>";
    return s.str();
  }
  // I = V diag(λ) Vᵀ with det V = +1
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (I + I.transpose()));
  Eigen::Matrix3d V = es.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);
  const Eigen::Vector3d ev = es.eigenvalues();
  s << "quat=\"" << quat(V) << "\" diaginertia=\"" << vec3(ev) << "\"/>";
  return s.str();
}

// Floor, lights and cameras for viewing the arm at pose q (q = 0 when empty): the floor 5 cm below
// the lowest joint origin or tip (at most at the base), cameras at 2.5 times the reach, aimed at
// the arm's subtree centre of mass.
std::string scene_elements(const Model& model, const Eigen::VectorXd& pose) {
  const int k = model.k;
  Data d(model);
  forward_kinematics(model, d, pose.size() == k ? pose : Eigen::VectorXd::Zero(k));
  double z_low = 0.0, reach = 0.1;
  for (int i = 0; i < k; ++i) {
    z_low = std::min(z_low, d.p_w[i].z());
    reach += model.links[i].p0.norm();
  }
  const Link& last = model.links[k - 1];
  const Eigen::Vector3d tip = d.p_w[k - 1] + d.R_w[k - 1] * (2.0 * last.com);
  z_low = std::min(z_low, tip.z());
  reach += 2.0 * last.com.norm();
  const double r = 2.5 * reach, zc = 0.5 * z_low;
  std::ostringstream x;
  x << "    <geom name=\"floor\" type=\"plane\" pos=\"0 0 " << num(z_low - 0.05) << "\" size=\"" << num(2.0 * reach) << " "
    << num(2.0 * reach) << " 0.01\" rgba=\"0.85 0.85 0.8 1\" contype=\"0\" conaffinity=\"0\"/>\n";
  x << "    <light name=\"key\" directional=\"true\" pos=\"0 0 " << num(3.0 * reach) << "\" dir=\"0.3 0.2 -1\"/>\n";
  x << "    <light name=\"fill\" directional=\"true\" pos=\"0 0 " << num(3.0 * reach) << "\" dir=\"-0.4 -0.3 -1\" diffuse=\"0.4 0.4 0.4\"/>\n";
  struct Cam {
    const char* name;
    Eigen::Vector3d pos;
  };
  for (const Cam& c : {Cam{"overview", {r * 0.7, -r * 0.7, zc + 0.5 * r}}, Cam{"front", {r, 0, zc}}, Cam{"side", {0, -r, zc}},
                       Cam{"top", {0, -1e-3, zc + r}}})
    x << "    <camera name=\"" << c.name << "\" pos=\"" << vec3(c.pos) << "\" mode=\"targetbodycom\" target=\"link1\"/>\n";
  return x.str();
}

}  // namespace

std::string mjcf_from_model(const Model& model, const MjcfOptions& options) {
  if (options.integrator != "RK4" && options.integrator != "Euler" && options.integrator != "implicit")
    throw Error("mjcf_from_model: integrator must be RK4, Euler or implicit, got '" + options.integrator + "'");
  if (!(options.timestep > 0.0)) throw Error("mjcf_from_model: timestep must be > 0, got " + num(options.timestep));
  if (model.k <= 0 || static_cast<int>(model.links.size()) != model.k)
    throw Error("mjcf_from_model: the model has no joints or links.size() != k");
  const int k = model.k;
  // geom collision bits: none, or "touches the environment but not itself"
  const std::string geom_bits = options.contacts ? " contype=\"1\" conaffinity=\"0\"" : " contype=\"0\" conaffinity=\"0\"";

  std::ostringstream x;
  x << "<mujoco model=\"" << (model.name.empty() ? "psmc" : model.name) << "_sea\">\n";
  x << "  <!-- Written by psmc::sim::mjcf_from_model: flexible-joint arm, eq. (3)-(5); docs/mujoco.md -->\n";
  x << "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>\n";
  x << "  <option timestep=\"" << num(options.timestep) << "\" integrator=\"" << options.integrator
    << "\" gravity=\"" << vec3(model.gravity) << "\">\n";
  if (!options.contacts) x << "    <flag contact=\"disable\"/>\n";
  x << "  </option>\n";
  x << "  <worldbody>\n";

  // link chain (eq. 3): body frame = joint frame, at p0 with orientation R0 in the parent body
  std::string indent = "    ";
  for (int i = 0; i < k; ++i) {
    const Link& L = model.links[i];
    const std::string n = std::to_string(i + 1);
    x << indent << "<body name=\"link" << n << "\" pos=\"" << vec3(L.p0) << "\" quat=\"" << quat(L.R0) << "\">\n";
    x << indent << "  " << inertial_element(L) << "\n";
    x << indent << "  <joint name=\"q" << n << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"" << vec3(L.axis)
      << "\" damping=\"0\" armature=\"0\" frictionloss=\"0\" stiffness=\"0\"/>\n";
    if (options.visual_geoms && i < static_cast<int>(options.link_geoms.size()) && !options.link_geoms[i].empty()) {
      x << options.link_geoms[i];
    } else if (options.visual_geoms) {
      x << indent << "  <geom name=\"joint" << n << "\" type=\"sphere\" size=\"0.03\" rgba=\"0.8 0.3 0.2 1\"" << geom_bits << "/>\n";
      // capsule to the next joint origin, or to twice the CoM on the last link
      const Eigen::Vector3d tip = i + 1 < k ? model.links[i + 1].p0 : Eigen::Vector3d(2.0 * L.com);
      if (tip.norm() > 1e-6)
        x << indent << "  <geom name=\"bone" << n << "\" type=\"capsule\" size=\"0.02\" fromto=\"0 0 0 " << vec3(tip)
          << "\" rgba=\"0.6 0.6 0.7 1\"" << geom_bits << "/>\n";
    }
    indent += "  ";
  }
  for (int i = k - 1; i >= 0; --i) {
    indent.resize(indent.size() - 2);
    x << indent << "</body>\n";
  }

  // rotors (eq. 4): near-massless bodies on the world, hinge armature = B, damping = D_m
  for (int i = 0; i < k; ++i) {
    const std::string n = std::to_string(i + 1);
    x << "    <body name=\"rotor" << n << "\" pos=\"0 0 0\">\n";
    x << "      <inertial pos=\"0 0 0\" mass=\"" << num(kRotorMass) << "\" diaginertia=\"" << num(kRotorMass) << " "
      << num(kRotorMass) << " " << num(kRotorMass) << "\"/>\n";
    x << "      <joint name=\"theta" << n << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"0 0 1\" armature=\""
      << num(model.B[i]) << "\" damping=\"" << num(model.D_m[i]) << "\" frictionloss=\"0\" stiffness=\"0\"/>\n";
    x << "    </body>\n";
  }
  if (!options.extra_worldbody.empty()) x << options.extra_worldbody << "\n";
  if (options.scene) x << scene_elements(model, options.pose);
  x << "  </worldbody>\n";

  // transmissions (eq. 5): tendon length θ_i − q_i, force −K_t φ − D_t φ̇ on it
  x << "  <tendon>\n";
  for (int i = 0; i < k; ++i) {
    const std::string n = std::to_string(i + 1);
    x << "    <fixed name=\"phi" << n << "\" stiffness=\"" << num(model.K_t[i]) << "\" damping=\"" << num(model.D_t[i])
      << "\" springlength=\"0\">\n";
    x << "      <joint joint=\"theta" << n << "\" coef=\"1\"/>\n";
    x << "      <joint joint=\"q" << n << "\" coef=\"-1\"/>\n";
    x << "    </fixed>\n";
  }
  x << "  </tendon>\n";

  // motors: ctrl = τ_m on θ_i, limited to ±motor_torque_limit by MuJoCo's ctrlrange where
  // finite (the torque–speed derating is added by MujocoPlant at every stage)
  x << "  <actuator>\n";
  for (int i = 0; i < k; ++i) {
    const std::string n = std::to_string(i + 1);
    const double limit = model.tau_m_max.size() ? model.tau_m_max[i] : INFINITY;
    x << "    <motor name=\"motor" << n << "\" joint=\"theta" << n << "\" gear=\"1\"";
    if (std::isfinite(limit)) x << " ctrllimited=\"true\" ctrlrange=\"" << num(-limit) << " " << num(limit) << "\"/>\n";
    else x << " ctrllimited=\"false\"/>\n";
  }
  x << "  </actuator>\n";
  // the state to start from in MuJoCo's tools: qpos = [q; θ], qvel = [q̇; θ̇] (the bodies' order)
  if (options.keyframe.size() != 0) {
    if (options.keyframe.size() != 4 * k) throw Error("mjcf_from_model: keyframe must have 4k entries");
    auto list = [&](Eigen::Index from, Eigen::Index n) {
      std::string s;
      for (Eigen::Index i = 0; i < n; ++i) s += (i ? " " : "") + num(options.keyframe[from + i]);
      return s;
    };
    x << "  <keyframe>\n    <key name=\"initial\" qpos=\"" << list(0, 2 * k) << "\" qvel=\"" << list(2 * k, 2 * k)
      << "\"/>\n  </keyframe>\n";
  }
  x << "</mujoco>\n";
  return x.str();
}

SeaIndex find_sea_index(const mjModel* m) {
  SeaIndex ix;
  // id of a named object, or throw if it must exist
  auto id_of = [m](int type, const std::string& name) {
    const int id = mj_name2id(m, type, name.c_str());
    if (id < 0) throw Error("MuJoCo model: '" + name + "' not found (not written by mjcf_from_model?)");
    return id;
  };
  for (int i = 1; mj_name2id(m, mjOBJ_JOINT, indexed("q", i).c_str()) >= 0; ++i) {
    const int jq = id_of(mjOBJ_JOINT, indexed("q", i));
    const int jt = id_of(mjOBJ_JOINT, indexed("theta", i));
    ix.q_qpos.push_back(m->jnt_qposadr[jq]);
    ix.theta_qpos.push_back(m->jnt_qposadr[jt]);
    ix.q_dof.push_back(m->jnt_dofadr[jq]);
    ix.theta_dof.push_back(m->jnt_dofadr[jt]);
    ix.tendon.push_back(id_of(mjOBJ_TENDON, indexed("phi", i)));
    ix.actuator.push_back(id_of(mjOBJ_ACTUATOR, indexed("motor", i)));
    ix.k = i;
  }
  return ix;
}

MjModelHandle::MjModelHandle(const std::string& xml, const std::string& name) {
  // mjVFS holds 2000 fixed-size names (~2 MB): keep it off the stack
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string file = name.empty() ? std::string("psmc_model.xml") : name;
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(), static_cast<int>(xml.size())) != 0)
    throw Error(file + ": could not create the MuJoCo virtual file");
  const int slot = mj_findFileVFS(vfs.get(), file.c_str());
  std::memcpy(vfs->filedata[slot], xml.data(), xml.size());
  char err[1000] = "";
  model = mj_loadXML(file.c_str(), vfs.get(), err, static_cast<int>(sizeof(err)));
  mj_deleteVFS(vfs.get());
  if (!model) throw Error(file + ": MuJoCo could not load the model: " + err);
  data = mj_makeData(model);
  if (!data) {
    mj_deleteModel(model);
    model = nullptr;
    throw Error(file + ": MuJoCo could not allocate mjData");
  }
  try {
    index = find_sea_index(model);
  } catch (...) {
    mj_deleteData(data);
    mj_deleteModel(model);
    throw;
  }
}

MjModelHandle::MjModelHandle(const Model& m, const MjcfOptions& options)
    : MjModelHandle(mjcf_from_model(m, options), (m.name.empty() ? std::string("psmc") : m.name) + "_sea.xml") {
  if (index.k != m.k) throw Error("MuJoCo model of '" + m.name + "': expected " + std::to_string(m.k) + " joints");
}

MjModelHandle::~MjModelHandle() {
  if (data) mj_deleteData(data);
  if (model) mj_deleteModel(model);
}

MjModelHandle::MjModelHandle(MjModelHandle&& other) noexcept
    : model(other.model), data(other.data), index(std::move(other.index)) {
  other.model = nullptr;
  other.data = nullptr;
}

MjModelHandle& MjModelHandle::operator=(MjModelHandle&& other) noexcept {
  if (this != &other) {
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
    model = other.model;
    data = other.data;
    index = std::move(other.index);
    other.model = nullptr;
    other.data = nullptr;
  }
  return *this;
}

void MjModelHandle::set_state(const VecRef& x) {
  const int k = index.k;
  if (x.size() != 4 * k) throw Error("MjModelHandle::set_state: x must have 4k = " + std::to_string(4 * k) + " entries");
  for (int i = 0; i < k; ++i) {
    data->qpos[index.q_qpos[i]] = x[i];
    data->qpos[index.theta_qpos[i]] = x[k + i];
    data->qvel[index.q_dof[i]] = x[2 * k + i];
    data->qvel[index.theta_dof[i]] = x[3 * k + i];
  }
}

void MjModelHandle::get_state(VecMut x) const {
  const int k = index.k;
  if (x.size() != 4 * k) throw Error("MjModelHandle::get_state: x must have 4k = " + std::to_string(4 * k) + " entries");
  for (int i = 0; i < k; ++i) {
    x[i] = data->qpos[index.q_qpos[i]];
    x[k + i] = data->qpos[index.theta_qpos[i]];
    x[2 * k + i] = data->qvel[index.q_dof[i]];
    x[3 * k + i] = data->qvel[index.theta_dof[i]];
  }
}

void MjModelHandle::set_ctrl(const VecRef& tau_m) {
  const int k = index.k;
  if (tau_m.size() != k) throw Error("MjModelHandle::set_ctrl: tau_m must have k = " + std::to_string(k) + " entries");
  for (int i = 0; i < k; ++i) data->ctrl[index.actuator[i]] = tau_m[i];
}

void MjModelHandle::get_accelerations(VecMut acc) const {
  const int k = index.k;
  if (acc.size() != 2 * k) throw Error("MjModelHandle::get_accelerations: acc must have 2k = " + std::to_string(2 * k) + " entries");
  for (int i = 0; i < k; ++i) {
    acc[i] = data->qacc[index.q_dof[i]];
    acc[k + i] = data->qacc[index.theta_dof[i]];
  }
}

}  // namespace psmc::sim
