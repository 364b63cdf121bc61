#include "psmc/dynamics/data.hpp"

#include <cmath>
#include <limits>

namespace psmc {

Data::Data(const Model& model)
    : k(model.k),
      axis_index(model.k, -1),
      axis_sign(model.k, 1.0),
      R0_identity(model.k, 0),
      p0_zero(model.k, 0),
      coord_axis(model.k, -1),
      I_o(model.k, Eigen::Matrix3d::Zero()),
      R(model.k, Eigen::Matrix3d::Identity()),
      cos_q(model.k, 1.0),
      sin_q(model.k, 0.0),
      cell_a(model.k, std::numeric_limits<double>::quiet_NaN()),
      cell_cos(model.k, 1.0),
      cell_sin(model.k, 0.0),
      R_w(model.k, Eigen::Matrix3d::Identity()),
      p_w(model.k, Eigen::Vector3d::Zero()),
      z_w(model.k, Eigen::Vector3d::Zero()),
      c_w(model.k, Eigen::Vector3d::Zero()),
      h_w(model.k, Eigen::Vector3d::Zero()),
      w(model.k, Eigen::Vector3d::Zero()),
      dw(model.k, Eigen::Vector3d::Zero()),
      a(model.k, Eigen::Vector3d::Zero()),
      f(model.k, Eigen::Vector3d::Zero()),
      n(model.k, Eigen::Vector3d::Zero()),
      mc(model.k, 0.0),
      hc(model.k, Eigen::Vector3d::Zero()),
      Ic(model.k, Eigen::Matrix3d::Zero()),
      ab(static_cast<std::size_t>(model.k)),
      tau(Eigen::VectorXd::Zero(model.k)),
      g(Eigen::VectorXd::Zero(model.k)),
      dgdq(Eigen::MatrixXd::Zero(model.k, model.k)),
      M(Eigen::MatrixXd::Identity(model.k, model.k)),
      nle(Eigen::VectorXd::Zero(model.k)),
      M_llt(model.k),
      ddq(Eigen::VectorXd::Zero(model.k)),
      ddtheta(Eigen::VectorXd::Zero(model.k)),
      tau_t(Eigen::VectorXd::Zero(model.k)),
      tmp(Eigen::VectorXd::Zero(model.k)) {
  // a valid factor from the start (M = I)
  M_llt.compute(M);
  for (int i = 0; i < model.k && i < static_cast<int>(model.links.size()); ++i) {
    const Link& L = model.links[static_cast<std::size_t>(i)];
    R0_identity[i] = L.R0 == Eigen::Matrix3d::Identity();
    p0_zero[i] = L.p0 == Eigen::Vector3d::Zero();
    // parallel axis, with S(a)S(b) = b aᵀ − (a·b) I: I_o = I_c − m S(c)² = I_c + m (|c|² I − c cᵀ)
    I_o[i] = L.inertia - L.mass * L.com * L.com.transpose();
    I_o[i].diagonal().array() += L.mass * L.com.squaredNorm();
    // a coordinate axis: exactly one non-zero component, ±1
    for (int c = 0; c < 3; ++c) {
      if (std::abs(L.axis[c]) == 1.0 && L.axis.squaredNorm() == 1.0) {
        axis_index[i] = c;
        axis_sign[i] = L.axis[c];
      }
    }
    if (R0_identity[i]) coord_axis[i] = axis_index[i];
  }
  // the compiled kernels of this structure, their derived parameters from this model's values
  compiled = find_compiled_kernels(model);
  if (compiled) {
    compiled_P.assign(static_cast<std::size_t>(compiled->derived), 0.0);
    compiled->derive(kernel_parameters(model).data(), compiled_P.data());
  }
}

}  // namespace psmc
