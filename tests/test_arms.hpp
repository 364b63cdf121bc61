#pragma once
// Two test arms built in code for the gain design (the shipped model files are separate):
//   ur5_like():   6 joints, the UR5's standard DH table (Universal Robots' published values),
//                 its link masses, CoMs at the middle of each DH segment, isotropic rod inertias;
//   panda_like(): 7 joints, the Panda's modified DH table, link masses, CoMs and principal
//                 inertias of the identified model of Gaz et al. (RA-L 2019), its joint ranges.
// Series elastic actuators of the class the gain design must serve: K_t 400–4000 N m/rad,
// B 0.012–1.2 kg m² (heavy shoulders, light wrists).
#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "psmc/dynamics/model_check.hpp"
#include "psmc/model/model.hpp"

namespace psmc::test {

namespace detail {

inline Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }

inline void set_actuators(Model& m, std::initializer_list<double> K_t, std::initializer_list<double> D_t,
                          std::initializer_list<double> B, std::initializer_list<double> D_m,
                          std::initializer_list<double> Gamma) {
  auto vec = [](std::initializer_list<double> l) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(l.size()));
    Eigen::Index i = 0;
    for (double x : l) v[i++] = x;
    return v;
  };
  m.K_t = vec(K_t);
  m.D_t = vec(D_t);
  m.B = vec(B);
  m.D_m = vec(D_m);
  m.Gamma = vec(Gamma);
}

}  // namespace detail

/// 6-DOF arm of the UR5 class (see the file comment). Validated.
inline Model ur5_like() {
  const double pi = 3.14159265358979323846;
  const double d[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  const double a[6] = {0, -0.425, -0.39225, 0, 0, 0};
  const double alpha[6] = {pi / 2, 0, 0, pi / 2, -pi / 2, 0};
  const double mass[6] = {3.7, 8.393, 2.275, 1.219, 1.219, 0.1879};
  Model m;
  m.name = "ur5_like";
  m.source = "tests/test_arms.hpp ur5_like()";
  m.k = 6;
  m.links.resize(6);
  // standard DH: body i = frame_{i-1} Rz(q_i); the next joint frame is Tz(d_i) Tx(a_i) Rx(alpha_i) in it
  for (int i = 0; i < 6; ++i) {
    Link& l = m.links[static_cast<std::size_t>(i)];
    l.joint_name = "j" + std::to_string(i + 1);
    l.body_name = "link" + std::to_string(i + 1);
    if (i > 0) {
      l.p0 = Eigen::Vector3d(a[i - 1], 0, d[i - 1]);
      l.R0 = detail::rot_x(alpha[i - 1]);
    }
    l.axis = Eigen::Vector3d::UnitZ();
    l.mass = mass[i];
    // CoM halfway along the segment to the next joint; a rod of radius 0.05 m, isotropic bound
    const Eigen::Vector3d seg(a[i], 0, d[i]);
    l.com = 0.5 * seg;
    const double L = std::max(seg.norm(), 0.05), r = 0.05;
    l.inertia = Eigen::Matrix3d::Identity() * mass[i] * (3 * r * r + L * L) / 12.0;
  }
  detail::set_actuators(m, {4000, 4000, 2500, 800, 400, 400}, {20, 20, 10, 2, 1, 1}, {1.2, 1.2, 0.6, 0.05, 0.012, 0.012},
                        {5, 5, 3, 0.5, 0.2, 0.2}, {150, 150, 150, 28, 28, 28});
  m.q_min = Eigen::VectorXd::Constant(6, -pi);
  m.q_max = Eigen::VectorXd::Constant(6, pi);
  require_valid_model(m);
  return m;
}

/// 7-DOF arm of the Panda class (see the file comment). Validated.
inline Model panda_like() {
  const double pi = 3.14159265358979323846;
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -pi / 2, pi / 2, pi / 2, -pi / 2, pi / 2, pi / 2};
  const double mass[7] = {4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522};
  const double com[7][3] = {{0.003875, 0.002081, -0.04762}, {-0.003141, -0.02872, 0.003495},
                            {0.027518, 0.039252, -0.066502}, {-0.05317, 0.104419, 0.027454},
                            {-0.011953, 0.041065, -0.038437}, {0.060149, -0.014117, -0.010517},
                            {0.010517, -0.004252, 0.061597}};
  const double inertia[7][3] = {{0.7034, 0.7066, 0.0091}, {0.0080, 0.0281, 0.0260}, {0.0372, 0.0361, 0.0108},
                                {0.0259, 0.0196, 0.0283}, {0.0355, 0.0294, 0.0086}, {0.0020, 0.0043, 0.0054},
                                {0.0126, 0.0101, 0.0048}};
  Model m;
  m.name = "panda_like";
  m.source = "tests/test_arms.hpp panda_like()";
  m.k = 7;
  m.links.resize(7);
  // modified DH: joint frame i = Rx(alpha_{i-1}) Tx(a_{i-1}) Tz(d_i) in body i-1, rotating about its z
  for (int i = 0; i < 7; ++i) {
    Link& l = m.links[static_cast<std::size_t>(i)];
    l.joint_name = "panda_joint" + std::to_string(i + 1);
    l.body_name = "panda_link" + std::to_string(i + 1);
    l.R0 = detail::rot_x(alpha[i]);
    l.p0 = Eigen::Vector3d(a[i], 0, 0) + l.R0 * Eigen::Vector3d(0, 0, d[i]);
    l.axis = Eigen::Vector3d::UnitZ();
    l.mass = mass[i];
    l.com = Eigen::Vector3d(com[i][0], com[i][1], com[i][2]);
    l.inertia = Eigen::Vector3d(inertia[i][0], inertia[i][1], inertia[i][2]).asDiagonal();
  }
  detail::set_actuators(m, {3000, 3000, 2000, 2000, 800, 600, 400}, {15, 15, 10, 10, 2, 1.5, 1},
                        {1.0, 1.0, 0.5, 0.5, 0.05, 0.03, 0.012}, {4, 4, 2, 2, 0.5, 0.3, 0.2}, {87, 87, 87, 87, 12, 12, 12});
  Eigen::VectorXd lo(7), hi(7);
  lo << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973;
  hi << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973;
  m.q_min = lo;
  m.q_max = hi;
  require_valid_model(m);
  return m;
}

}  // namespace psmc::test
