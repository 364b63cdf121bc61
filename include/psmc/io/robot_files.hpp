#pragma once
// Loading a robot: a URDF serial chain (urdfdom) plus an actuator file (YAML), see
// docs/model.md for the formats. The result is validated (require_valid_model, dynamics/model_check.hpp) before it is returned.
#include <string>

#include "psmc/model/model.hpp"

namespace psmc::io {

/// Directory of the shipped models (models/ in the source tree, or the installed share dir).
std::string models_dir();
/// Paths of the built-in robot compact4.
std::string default_urdf();
std::string default_actuators();

/// Reads the URDF chain into model.links (fixed joints lumped into their parent body).
/// Throws InputError naming the file and the element.
Model load_urdf_chain(const std::string& urdf_path);
/// Same from URDF text; `name` stands for the file in messages.
Model parse_urdf_chain(const std::string& urdf_text, const std::string& name);

/// Fills the actuator vectors of a model whose chain is loaded (one entry per joint, by name).
void load_actuators(Model& model, const std::string& actuators_path);
void parse_actuators(Model& model, const std::string& yaml_text, const std::string& name);

/// URDF + actuators, validated (throws InputError or ModelError).
Model load_robot(const std::string& urdf_path, const std::string& actuators_path);
/// The built-in compact4 robot (models_dir()/compact4.{urdf,yaml}), parsed and validated once per
/// process and again only when those files change.
Model load_default_robot();

}  // namespace psmc::io
