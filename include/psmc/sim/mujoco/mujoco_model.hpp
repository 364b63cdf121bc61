#pragma once
// The SEA arm as a MuJoCo 2.2.2 model: an independent implementation of the plant of
// eq. (3)–(5), used to cross-check our dynamics (tests/test_mujoco_dynamics.cpp), for
// benchmarks and for the viewer. See docs/mujoco.md for how the MJCF is built.
//
// The MJCF encodes
//   M(q) q̈ + c(q, q̇) + g(q) = τ_t              (eq. 3, link chain, no armature/damping/friction)
//   B θ̈ + D_m θ̇ + τ_t = τ_m                     (eq. 4, rotor hinge: armature = B, damping = D_m)
//   τ_t = K_t (θ − q) + D_t (θ̇ − q̇)             (eq. 5, fixed tendon θ_i − q_i: stiffness K_t, damping D_t)
// with τ_m the ctrl of a gear-1 motor on θ_i. The header does not include MuJoCo: callers
// that use mjModel/mjData directly include <mujoco/mujoco.h> themselves.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "psmc/fwd.hpp"
#include "psmc/model/model.hpp"

typedef struct mjModel_ mjModel;
typedef struct mjData_ mjData;

namespace psmc::sim {

/// How mjcf_from_model() writes the MuJoCo model.
struct MjcfOptions {
  std::string integrator = "RK4";  ///< "RK4", "Euler" or "implicit" (2.2.2 has no implicitfast)
  double timestep = 1e-4;          ///< MuJoCo step [s]
  bool visual_geoms = true;        ///< capsules between joint origins and spheres at joints
  /// [k] or empty: MJCF geoms written in body link<i+1> instead of its capsule and sphere where
  /// entry i is not "" (the URDF's own geometry, psmc render; visual_geoms must be on).
  std::vector<std::string> link_geoms;
  /// Off (default): geoms have contype = conaffinity = 0 and <flag contact="disable"/>.
  /// On: link geoms get contype = 1, conaffinity = 0 (they touch environment geoms with the
  /// default conaffinity 1 but never each other), and contacts are enabled.
  bool contacts = false;
  /// MJCF text pasted inside <worldbody> after the arm (e.g. an obstacle for interaction runs).
  std::string extra_worldbody;
  /// For viewing (psmc export-mjcf): a floor below the arm's lowest point at `pose`, lights, and
  /// the cameras "overview", "front", "side", "top" aimed at the arm (visual only; the plant's
  /// model has none). Off: the arm alone.
  bool scene = false;
  /// [4k] a state x = [q; θ; q̇; θ̇] written as the <keyframe> "initial" (empty: no keyframe).
  Eigen::VectorXd keyframe;
  /// [k] the pose the scene's floor and cameras are placed for (empty: q = 0).
  Eigen::VectorXd pose;
};

/// MJCF XML of the SEA arm (eq. 3–5) for `model`; gravity from model.gravity.
/// Names (i = 1..k): link bodies "link<i>", link joints "q<i>", rotor bodies "rotor<i>",
/// rotor joints "theta<i>", tendons "phi<i>", actuators "motor<i>".
std::string mjcf_from_model(const Model& model, const MjcfOptions& options = {});

/// Addresses of the SEA quantities in a MuJoCo model written by mjcf_from_model (each [k]).
struct SeaIndex {
  int k = 0;                    ///< number of joints found ("q1", "q2", … in order)
  std::vector<int> q_qpos;      ///< qpos address of link joint q_i
  std::vector<int> theta_qpos;  ///< qpos address of rotor joint θ_i
  std::vector<int> q_dof;       ///< dof (qvel/qacc) address of q_i
  std::vector<int> theta_dof;   ///< dof address of θ_i
  std::vector<int> tendon;      ///< tendon id of the transmission φ_i = θ_i − q_i
  std::vector<int> actuator;    ///< actuator id of the motor on θ_i (ctrl index)
};

/// Looks up the SeaIndex by name; k = 0 when the model has no joint "q1".
/// Throws psmc::Error if q<i> exists but one of its companions does not.
SeaIndex find_sea_index(const mjModel* m);

/// RAII owner of an mjModel and its mjData (move-only).
struct MjModelHandle {
  mjModel* model = nullptr;  ///< owned
  mjData* data = nullptr;    ///< owned
  SeaIndex index;            ///< filled from the names (k = 0 for a non-SEA model)

  /// Compiles MJCF text (through MuJoCo's virtual file system, no temp file); `name` is the
  /// file name used in messages. Throws psmc::Error with MuJoCo's error text on failure.
  explicit MjModelHandle(const std::string& xml, const std::string& name = "psmc_model.xml");
  /// mjcf_from_model(model, options) compiled.
  explicit MjModelHandle(const Model& model, const MjcfOptions& options = {});
  ~MjModelHandle();
  MjModelHandle(MjModelHandle&& other) noexcept;
  MjModelHandle& operator=(MjModelHandle&& other) noexcept;
  MjModelHandle(const MjModelHandle&) = delete;
  MjModelHandle& operator=(const MjModelHandle&) = delete;

  /// Writes x = [q; θ; q̇; θ̇] (4k) into data->qpos/qvel (other entries untouched).
  void set_state(const VecRef& x);
  /// Reads x = [q; θ; q̇; θ̇] (4k) from data->qpos/qvel.
  void get_state(VecMut x) const;
  /// data->ctrl[actuator_i] = τ_m,i  (τ_m [k]).
  void set_ctrl(const VecRef& tau_m);
  /// Reads [q̈; θ̈] (2k) from data->qacc (valid after mj_forward / mj_step).
  void get_accelerations(VecMut acc) const;
};

}  // namespace psmc::sim
