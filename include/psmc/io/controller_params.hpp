#pragma once
// Controller parameters in YAML (issue 3 item 5). Every gain takes one value for all joints
// or a list of k values; keys are documented in docs/controllers.md:
//   kind: psmc | pd | tomei      form: discrete | continuous      T: 0.001
//   K_P, K_I, K_D, Gamma, lambda, D_a: number or [k numbers]
//   lq: {q_phi, q_dphi, q_tauI, r, mu}      qbar: {tolerance, residual_tolerance, r_max}
//   max_speed, range_margin      oscillation: {amplitude, samples}
#include <string>

#include "psmc/control/controller.hpp"
#include "psmc/io/yaml_util.hpp"

namespace psmc::io {

/// Applies the keys present in `node` (a mapping) on top of `base` and validates the result
/// (validate_params); unknown keys, wrong types and sizes → InputError naming file and key.
ControllerParams parse_controller_params(const YamlCursor& node, const Model& model, ControllerParams base);

/// Reads a parameter file (the mapping at its root, or under a `controller:` key).
ControllerParams load_controller_params(const std::string& path, const Model& model);

/// The keys parse_controller_params accepts.
const std::vector<std::string>& controller_param_keys();

}  // namespace psmc::io
