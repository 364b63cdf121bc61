#pragma once
// Numbers in the messages of the core's design errors (Riccati solver, LQ design): six
// significant digits, complex numbers as "a + bi", vectors as "(a, b, ...)", sizes as "rxc".
#include <Eigen/Core>
#include <complex>
#include <cstdlib>
#include <sstream>
#include <string>

namespace psmc::detail {

inline std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

inline std::string fmt(std::complex<double> z) {
  std::ostringstream os;
  os.precision(6);
  os << z.real() << (z.imag() < 0 ? " - " : " + ") << std::abs(z.imag()) << "i";
  return os.str();
}

inline std::string fmt(const Eigen::VectorXd& v) {
  std::string s = "(";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(v(i));
  return s + ")";
}

inline std::string size_str(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

}  // namespace psmc::detail
