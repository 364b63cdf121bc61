#include "psmc/dynamics/data.hpp"

namespace psmc {

Data::Data(const Model& model)
    : k(model.k),
      R(model.k, Eigen::Matrix3d::Identity()),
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
}

}  // namespace psmc
