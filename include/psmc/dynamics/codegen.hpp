#pragma once
// `psmc codegen`: the C++ source of compiled kernels for one robot's structure
// (dynamics/compiled_kernels.hpp; docs/dynamics.md, "Compiled kernels"). The generator runs the
// algorithms of eq. (3), (6) and (8) on symbols: the parameters that are exactly 0, 1 or −1 become
// constants and fold away, terms of the parameters alone go to the derived parameters computed
// once per Data, equal terms are computed once, and what is left is written as straight-line code.
#include <Eigen/Core>
#include <string>

#include "psmc/fwd.hpp"
#include "psmc/model/model.hpp"

namespace psmc {

/// Floating-point operations of each generated kernel (+, −, ×, ÷, √; negations not counted).
struct KernelOperations {
  int derive = 0;            ///< once per Data
  int forward_dynamics = 0;  ///< q̈ = M⁻¹(τ − c − g), eq. (3)
  int mass = 0;              ///< M(q), eq. (3)
  int gravity = 0;           ///< g(q), eq. (6)
  int gravity_jacobian = 0;  ///< ∂g/∂q, eq. (8)
};

struct GeneratedKernels {
  std::string source;    ///< the file src/dynamics/compiled/<symbol>.inc: the class template <symbol><T>
  KernelOperations ops;  ///< what it computes per call
  int derived = 0;       ///< derived parameters
};

/// The compiled kernels of the model's structure (kernel_structure), named `symbol` (a C++
/// identifier). Throws InputError naming the joint when compiled_kernels_unsupported(model) says why not.
GeneratedKernels generate_kernels(const Model& model, const std::string& symbol);

/// What the generated kernels compute, at one state.
struct KernelValues {
  Eigen::VectorXd ddq;   ///< [k] q̈ = M⁻¹(τ − c − g)
  Eigen::MatrixXd M;     ///< [k×k] M(q)
  Eigen::VectorXd g;     ///< [k] g(q)
  Eigen::MatrixXd dgdq;  ///< [k×k] ∂g/∂q
};

/// The generator's expression graph for the model evaluated at (q, q̇, τ) [k each], in the
/// generated code's operations and order (sin/cos by std::sin, std::cos): a check of the generator
/// on any model it accepts, without compiling its output. Throws as generate_kernels.
KernelValues evaluate_generated(const Model& model, const VecRef& q, const VecRef& dq, const VecRef& tau);

}  // namespace psmc
