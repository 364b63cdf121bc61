#pragma once
// The `interaction:` key of a scenario file (docs/interaction.md): a list of wall / push / clamp
// models on link points, validated against the robot and the run length.
#include "psmc/io/yaml_util.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/interaction.hpp"

namespace psmc::io {

/// Parses `interaction:` — either a list of items or {settle_band: B, items: [...]}. Unknown
/// body, malformed obstacle (shape, normal, radius), negative or zero stiffness, negative
/// damping, a window that starts before 0, ends before it starts or starts at/after the end of
/// the run (duration) → InputError naming the file and the key.
InteractionSpec parse_interaction(const YamlCursor& c, const Model& model, double duration);

}  // namespace psmc::io
