#pragma once
// Kernels compiled for one robot's structure (docs/dynamics.md, "Compiled kernels"): straight-line
// code that `psmc codegen` writes from the model (dynamics/codegen.hpp) with the structural zeros,
// ones and coordinate-axis rotations folded away and every term that depends on the parameters
// alone computed once per Data. The generic algorithms of rigid_body.hpp stay the fallback and the
// oracle of the tests; a Data uses compiled kernels when its model has their structure.
#include <string>
#include <vector>

#include "psmc/model/model.hpp"

namespace psmc {

/// One compiled kernel: (P derived parameters, c, s = cos, sin of the joint angles a_i = ±q_i,
/// q̇, τ) → out. Arguments a kernel does not read may be nullptr.
using CompiledKernel = void (*)(const double* P, const double* c, const double* s, const double* dq,
                                const double* tau, double* out);

/// The kernels compiled for one structure (src/dynamics/compiled/<robot>.inc, generated).
struct CompiledKernels {
  const char* robot = "";      ///< the model they were generated from
  int k = 0;                   ///< joints
  const char* structure = "";  ///< kernel_structure() of that model: what a model must match
  int derived = 0;             ///< size of P
  void (*derive)(const double* p, double* P) = nullptr;  ///< P [derived] from kernel_parameters p
  CompiledKernel forward_dynamics = nullptr;  ///< out = q̈ [k] = M⁻¹(τ − c − g)   (eq. 3)
  CompiledKernel mass = nullptr;              ///< out = M(q) [k×k], column-major (eq. 3)
  CompiledKernel gravity = nullptr;           ///< out = g(q) [k]                 (eq. 6)
  CompiledKernel gravity_jacobian = nullptr;  ///< out = ∂g/∂q [k×k], column-major (eq. 8)
};

/// The chain's parameters in the order the compiled kernels read them [25 k + 3]: per link R0
/// (9, row by row), p0 (3), axis (3), mass (1), com (3), inertia about the CoM (xx, xy, xz, yy,
/// yz, zz), then g0 (3).
std::vector<double> kernel_parameters(const Model& model);

/// The structure of kernel_parameters(model), one character per parameter: '0' exactly 0, '1'
/// exactly 1, 'm' exactly −1, 'x' any other value. Kernels compiled for a structure serve every
/// model with it (the values are read at run time).
std::string kernel_structure(const Model& model);

/// Why the generator cannot compile the model ("" when it can): it needs every joint axis to be a
/// coordinate axis (±x, ±y, ±z, the usual URDF joint) and 1 ≤ k ≤ 16.
std::string compiled_kernels_unsupported(const Model& model);

/// The compiled kernels of the model's structure, or nullptr (then the generic algorithms run).
const CompiledKernels* find_compiled_kernels(const Model& model);

/// Every compiled structure in this build, in the order of src/dynamics/compiled/robots.inc.
const std::vector<const CompiledKernels*>& compiled_kernel_table();

}  // namespace psmc
