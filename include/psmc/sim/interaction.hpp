#pragma once
// Physical interaction with the arm (docs/interaction.md): contact and force models on
// a point of a link, turned into the external joint torque τ_ext of eq. (3) (the safety metrics
// of a run with them are analysis/interaction_metrics.hpp's). Everything here works on the plant state x = [q; θ; q̇; θ̇] only,
// so the same model drives our plant (psmc::FlexibleJointPlant) and MuJoCo's (psmc::MujocoPlant) through
// the ExternalTorque hook.
//
// A force F (world frame) on the point p of body b gives the joint torque
//
//     τ_ext = J_b(q, p)ᵀ F,   J_b = [z_1 × (p − p_1), …, z_b × (p − p_b), 0, …, 0]   (3 × k)
//
// (p_i the origin and z_i the axis of joint i in the world frame); the same J gives the point
// velocity v = J q̇.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "psmc/fwd.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/recorder.hpp"
#include "psmc/sim/plant.hpp"

namespace psmc {

/// Active time window [start, end) [s]; end = +∞: until the end of the run.
struct TimeWindow {
  double start = 0.0;
  double end = std::numeric_limits<double>::infinity();
  bool contains(double t) const { return t >= start && t < end; }
};

/// A point fixed in a link: the link index b (0-based, the body moved by joint b + 1) and its
/// offset r in that body's frame [m]. World position p = p_w[b] + R_w[b] r.
struct BodyPoint {
  std::string body;  ///< URDF link name (for messages and reports)
  int link = -1;     ///< index into Model::links
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
};

/// Index of the link whose URDF name is `name` (Model::links[i].body_name), or −1.
int find_body(const Model& model, const std::string& name);

/// World position of the point; needs forward_kinematics(model, data, q) first.
Eigen::Vector3d point_position(const Data& data, const BodyPoint& pt);

/// The point Jacobian J [3 × k] of the header comment (columns past the body are 0); needs
/// forward_kinematics first. J must be 3 × model.k.
void point_jacobian(const Model& model, const Data& data, const BodyPoint& pt, Eigen::Ref<Eigen::MatrixXd> J);

/// Adds Jᵀ F to tau [k] without forming J (p: the point's world position). No allocation.
void add_point_force(const Data& data, const BodyPoint& pt, const Eigen::Vector3d& p, const Eigen::Vector3d& F,
                     VecMut tau);

/// Point velocity v = J q̇ (p: the point's world position; dq [k]). No allocation.
Eigen::Vector3d point_velocity(const Data& data, const BodyPoint& pt, const Eigen::Vector3d& p, const VecRef& dq);

enum class InteractionKind { wall, push, clamp };
enum class WallShape { plane, sphere };
enum class PushProfile { constant, half_sine };

/// "wall", "push", "clamp".
std::string to_string(InteractionKind k);

/// One contact or force model acting on one body point while t ∈ window.
///
/// wall (penalty contact, Kelvin–Voigt, no adhesion): penetration d and contact normal n
///     plane:  d = nᵀ(c − p),      n the unit normal pointing to the free side, c on the plane
///     sphere: d = ρ − ‖p − c‖,    n = (p − c)/‖p − c‖ (a solid ball of radius ρ around c)
///     F = max(0, k d + b ḋ) n  if d > 0,  else 0;   ḋ = −nᵀ v
/// push:  F = f           (constant)      or   F = f sin(π (t − t_0)/(t_1 − t_0))   (half_sine)
/// clamp: F = −k (p − p_a) − b v, p_a = the point's position at the first evaluation with
///        t ≥ t_0 (the clamp start); released at t_1.
struct Interaction {
  std::string name;  ///< for reports ("wall", "push 2", …)
  InteractionKind kind = InteractionKind::wall;
  BodyPoint point;
  TimeWindow window;
  // wall
  WallShape shape = WallShape::plane;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< plane: a point on it; sphere: the centre [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();   ///< plane: unit normal towards the free side
  double radius = 0.0;                                 ///< sphere radius ρ [m]
  // wall and clamp
  double stiffness = 0.0;  ///< k [N/m]
  double damping = 0.0;    ///< b [N s/m]
  // push
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< f, world frame [N]
  PushProfile profile = PushProfile::constant;
};

/// The interactions of a scenario and the options of their metrics.
struct InteractionSpec {
  std::vector<Interaction> items;
  double settle_band = 0.01;  ///< |q − q_d| band of the settling time after release [rad]
  bool empty() const { return items.empty(); }
};

/// The contact/force models of a spec as one external-torque source, with the state they carry
/// over a run (the clamp anchors and a per-sample record of the transmission energy). One
/// instance per run: make a new one (or reset()) before each run.
class InteractionModel {
 public:
  /// model must outlive this object. T, samples: the controller grid t_n = nT, n < samples,
  /// on which the transmission energy is recorded (samples = 0: no record).
  InteractionModel(const Model& model, InteractionSpec spec, double T, long samples);

  const InteractionSpec& spec() const { return spec_; }
  /// Forgets the clamp anchors and the energy record.
  void reset();

  /// τ_ext(t, x) = Σ_i J_iᵀ F_i(t, x) into tau [k] (overwritten); x = [q; θ; q̇; θ̇] [4k].
  /// Latches a clamp's anchor on its first evaluation at t ≥ start, and records
  /// ½ φᵀ K_t φ when t is a sample time (the last evaluation at t_n wins: the sample state in
  /// RK4 and in MuJoCo). No allocation.
  void evaluate(double t, const VecRef& x, VecMut tau);

  /// Force [N] (world frame) of interaction i at (t, q, q̇) [k each], without changing any state
  /// (a clamp not yet latched gives 0). Runs forward kinematics on its own workspace.
  Eigen::Vector3d force(std::size_t i, double t, const VecRef& q, const VecRef& dq);

  /// World position of interaction i's point at q [k].
  Eigen::Vector3d position(std::size_t i, const VecRef& q);
  /// World velocity of interaction i's point at (q, q̇).
  Eigen::Vector3d velocity(std::size_t i, const VecRef& q, const VecRef& dq);

  /// The latched anchor of a clamp (std::nullopt if not latched or not a clamp).
  std::optional<Eigen::Vector3d> anchor(std::size_t i) const;

  /// ½ Σ K_t,j φ_j² at each sample time [J] (NaN where the hook was never called at t_n).
  const std::vector<double>& energy_record() const { return energy_; }

 private:
  // Force of item i at the point p with velocity v; uses the latched anchor of a clamp.
  Eigen::Vector3d force_at(std::size_t i, double t, const Eigen::Vector3d& p, const Eigen::Vector3d& v) const;

  const Model* model_;
  InteractionSpec spec_;
  double T_;
  Data data_;
  std::vector<Eigen::Vector3d> anchor_;
  std::vector<char> latched_;
  std::vector<double> energy_;
};

/// The hook for Plant / Simulator::set_external_torque; shares ownership of the model so its
/// state can be read after the run.
ExternalTorque make_external_torque(std::shared_ptr<InteractionModel> model);

/// MJCF <worldbody> elements that show the interactions of `spec` (visual only: contype =
/// conaffinity = 0, psmc computes the contact): a plane wall as a thin box behind its plane, a
/// sphere wall as a sphere, a clamp as a hand-sized sphere and a push as a sphere with a rod
/// along the force, both at the point's position at pose q [k] (docs/mujoco.md).
std::string obstacles_mjcf(const Model& model, const InteractionSpec& spec, const VecRef& q);

}  // namespace psmc
