#pragma once
// A KDL chain built in code from a psmc::Model, so that KDL (orocos-kdl 1.5.1) can serve as an
// independent peer for the dynamics cross-checks (tests) and the benchmarks (bench).
//
// Frame layout. Our link i: joint frame J_i = body_{i-1} · [R0_i, p0_i], body frame
// B_i = J_i · Rot(s_i, q_i). KDL's segment pose is joint.pose(q) · f_tip, with the joint's axis
// expressed in the segment's root frame, and the segment inertia expressed in the segment's tip
// frame (centre of mass relative to the tip). To keep every KDL joint origin at zero (so no
// convention of KDL's joint origin is relied on) and to use no more segments than necessary:
//
//   - an optional leading fixed segment with f_tip = [I, p0_0] (omitted when p0_0 = 0);
//   - KDL segment i (root frame T_i = B_{i-1} translated to the origin of joint i, i.e. with
//     body i−1's orientation) rotates about R0_i s_i (root-frame coordinates) through the root
//     origin, and its f_tip = [R0_i, R0_i p0_{i+1}] (p0_k := 0). Then
//       Rot(R0_i s_i, q) · R0_i = R0_i · Rot(s_i, q),
//     so the tip frame has body i's orientation and sits at the origin of joint i+1:
//       T_{i+1} = B_i · [I, p0_{i+1}].
//   - Body i's inertia is therefore expressed in body i's axes with the centre of mass at
//     com_i − p0_{i+1} relative to the tip; the rotational inertia about the CoM is unchanged.
//
// For the last link the tip frame is exactly body k's frame.
#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>

#include <Eigen/Core>
#include <string>

#include "psmc/model/model.hpp"

namespace psmc::test {

/// Eigen 3-vector → KDL::Vector.
inline KDL::Vector to_kdl(const Eigen::Vector3d& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

/// Eigen rotation matrix → KDL::Rotation (row-major element order).
inline KDL::Rotation to_kdl(const Eigen::Matrix3d& R) {
  return KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
}

/// KDL::Vector → Eigen 3-vector.
inline Eigen::Vector3d from_kdl(const KDL::Vector& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

/// KDL::Rotation → Eigen rotation matrix.
inline Eigen::Matrix3d from_kdl(const KDL::Rotation& R) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = R(r, c);
  return out;
}

/// Eigen vector → KDL::JntArray of the same size.
inline KDL::JntArray to_jnt(const Eigen::VectorXd& v) {
  KDL::JntArray out(static_cast<unsigned int>(v.size()));
  out.data = v;
  return out;
}

/// Whether kdl_chain_from_model() adds a leading fixed segment for p0 of the first joint.
inline bool kdl_chain_has_base_offset(const psmc::Model& model) {
  return model.k > 0 && model.links[0].p0.squaredNorm() > 0.0;
}

/// The KDL chain equivalent to `model` (layout above): k revolute segments, plus one leading
/// fixed segment when the first joint's origin is not at the base origin.
inline KDL::Chain kdl_chain_from_model(const psmc::Model& model) {
  KDL::Chain chain;
  if (kdl_chain_has_base_offset(model)) {
    // base frame → translated frame at joint 1 (orientation of the base)
    chain.addSegment(KDL::Segment("base_offset", KDL::Joint(KDL::Joint::Fixed),
                                  KDL::Frame(KDL::Rotation::Identity(), to_kdl(model.links[0].p0))));
  }
  for (int i = 0; i < model.k; ++i) {
    const psmc::Link& L = model.links[i];
    const Eigen::Vector3d p_next = (i + 1 < model.k) ? Eigen::Vector3d(model.links[i + 1].p0) : Eigen::Vector3d::Zero();
    // joint axis in the segment root frame (body i−1 axes), rotation through the root origin
    const Eigen::Vector3d axis_root = L.R0 * L.axis;
    const KDL::Joint joint(L.joint_name.empty() ? "j" + std::to_string(i) : L.joint_name, KDL::Vector::Zero(),
                           to_kdl(axis_root), KDL::Joint::RotAxis);
    // tip = body i frame translated to joint i+1's origin
    const KDL::Frame f_tip(to_kdl(L.R0), to_kdl(Eigen::Vector3d(L.R0 * p_next)));
    // inertia in the tip frame: body axes, CoM relative to the tip, rotational inertia about the CoM
    const Eigen::Matrix3d& I = L.inertia;
    const KDL::RotationalInertia Ic(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
    const KDL::RigidBodyInertia rbi(L.mass, to_kdl(Eigen::Vector3d(L.com - p_next)), Ic);
    chain.addSegment(KDL::Segment(L.body_name.empty() ? "b" + std::to_string(i) : L.body_name, joint, f_tip, rbi));
  }
  return chain;
}

}  // namespace psmc::test
