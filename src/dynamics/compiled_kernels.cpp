// The table of compiled kernels and how a model finds its own (docs/dynamics.md, "Compiled kernels").
#include "psmc/dynamics/compiled_kernels.hpp"

#include <cmath>

namespace psmc {

// The generated kernels (src/dynamics/compiled/<robot>.inc, written by `psmc codegen`) with T =
// double; a new robot is listed in compiled/robots.inc and in tests/test_compiled_kernels.cpp.
namespace compiled {
namespace {

inline double kernel_sqrt(double x) { return std::sqrt(x); }
template <class T>
inline T kernel_constant(double v) {
  return v;
}

#include "compiled/robots.inc"

// the table entry of the robot class template K
template <template <class> class K>
CompiledKernels entry() {
  using D = K<double>;
  return {D::robot, D::k, D::structure, D::derived, &D::derive, &D::forward_dynamics, &D::mass, &D::gravity,
          &D::gravity_jacobian};
}

}  // namespace
}  // namespace compiled

std::vector<double> kernel_parameters(const Model& model) {
  std::vector<double> p;
  p.reserve(static_cast<std::size_t>(25 * model.k + 3));
  for (int i = 0; i < model.k; ++i) {
    const Link& L = model.links[static_cast<std::size_t>(i)];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) p.push_back(L.R0(r, c));
    for (int c = 0; c < 3; ++c) p.push_back(L.p0[c]);
    for (int c = 0; c < 3; ++c) p.push_back(L.axis[c]);
    p.push_back(L.mass);
    for (int c = 0; c < 3; ++c) p.push_back(L.com[c]);
    p.push_back(L.inertia(0, 0));
    p.push_back(L.inertia(0, 1));
    p.push_back(L.inertia(0, 2));
    p.push_back(L.inertia(1, 1));
    p.push_back(L.inertia(1, 2));
    p.push_back(L.inertia(2, 2));
  }
  for (int c = 0; c < 3; ++c) p.push_back(model.gravity[c]);
  return p;
}

std::string kernel_structure(const Model& model) {
  std::string s;
  for (const double v : kernel_parameters(model)) s += v == 0.0 ? '0' : v == 1.0 ? '1' : v == -1.0 ? 'm' : 'x';
  return s;
}

std::string compiled_kernels_unsupported(const Model& model) {
  if (model.k < 1 || model.k > 16) return "k = " + std::to_string(model.k) + " joints (1 to 16 are supported)";
  for (const Link& L : model.links) {
    int unit = 0, zero = 0;
    for (int c = 0; c < 3; ++c) {
      unit += std::abs(L.axis[c]) == 1.0;
      zero += L.axis[c] == 0.0;
    }
    if (unit != 1 || zero != 2)
      return "joint '" + L.joint_name + "' turns about a general axis (a coordinate axis ±x, ±y, ±z is needed)";
  }
  return "";
}

const std::vector<const CompiledKernels*>& compiled_kernel_table() {
  static const CompiledKernels entries[] = {
#define PSMC_COMPILED_ENTRY(name) compiled::entry<compiled::name>(),
      PSMC_COMPILED_ROBOTS(PSMC_COMPILED_ENTRY)
#undef PSMC_COMPILED_ENTRY
  };
  static const std::vector<const CompiledKernels*> table = [] {
    std::vector<const CompiledKernels*> t;
    for (const CompiledKernels& e : entries) t.push_back(&e);
    return t;
  }();
  return table;
}

const CompiledKernels* find_compiled_kernels(const Model& model) {
  if (model.k < 1 || static_cast<int>(model.links.size()) != model.k) return nullptr;
  const std::string s = kernel_structure(model);
  for (const CompiledKernels* t : compiled_kernel_table())
    if (t->k == model.k && s == t->structure) return t;
  return nullptr;
}

}  // namespace psmc
