#pragma once
// Controller parameters in YAML (docs/controllers.md). Every gain takes one value for all joints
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

/// The T a controller mapping asks for (its `T`, default 1 ms; node may be null). Fails naming
/// the file and key unless it is finite and > 0.
double peek_sample_period(const YamlCursor* node);

/// params as a YAML `controller:` block (every key parse_controller_params reads for the cascade:
/// kind, form, T, K_P, K_I, K_D, Gamma, lambda, D_a, lq, qbar, max_speed, range_margin), numbers
/// with 17 significant digits so that reading it back gives the same doubles; `comment` lines
/// (may be empty) are written first, each prefixed with "# ".
std::string controller_params_yaml(const ControllerParams& params, const std::vector<std::string>& comment = {});

/// The keys parse_controller_params accepts.
const std::vector<std::string>& controller_param_keys();

}  // namespace psmc::io
