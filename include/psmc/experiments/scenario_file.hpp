#pragma once
// Scenario files (YAML), documented key by key in docs/scenarios.md. Everything is parsed and
// validated before anything runs: unknown keys, wrong types, wrong sizes, negative durations,
// missing files → InputError naming the file and the key.
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/io/yaml_util.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "psmc/experiments/scenario.hpp"

namespace psmc {
class ScaledModelCheck;
}

namespace psmc::io {

/// Longest scenario `name` [bytes]: it names the output files (NAME.csv, NAME_force.csv and
/// their hidden temporaries), which file systems limit to 255 bytes.
inline constexpr std::size_t kMaxScenarioName = 200;

/// How a scenario is read. design_gains = false: a robot other than the built-in compact4 whose
/// K_P, K_D, D_a and lambda are not all given is refused (InputError naming `controller`) instead of
/// getting designed gains (docs/gain_design.md) — for the fuzz harnesses, which test the reader,
/// not the seconds-long design.
struct ScenarioReadOptions {
  ScenarioReadOptions() = default;
  explicit ScenarioReadOptions(bool design) : design_gains(design) {}
  bool design_gains = true;
  /// A robot from files (`psmc run --urdf F --actuators F`): replaces the scenario's model.urdf and
  /// model.actuators (or the built-in compact4); paths as given, not resolved against the
  /// scenario. The scenario's actuator overrides (model.K_t, …) still apply. Both or neither.
  std::string urdf, actuators;
};

/// Reads and validates a scenario. overrides: "dotted.key=value" assignments (the value is
/// parsed as YAML; numeric path parts index lists, e.g. "reference.2=0.3") applied to the
/// document before validation.
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides = {},
                       const ScenarioReadOptions& read = {});

/// Same from text; `name` stands for the file in messages, relative paths resolve from base_dir.
Scenario parse_scenario(const std::string& yaml_text, const std::string& name, const std::string& base_dir,
                        const std::vector<std::string>& overrides = {}, const ScenarioReadOptions& read = {});

/// Validates a parsed document (root: mapping) into a Scenario; base_dir resolves relative paths.
Scenario scenario_from_yaml(const YamlCursor& root, const std::string& base_dir, const ScenarioReadOptions& read = {});

/// Applies one "dotted.key=value" override to the document (creating missing mappings).
/// Throws InputError(file, "--set", …) for a malformed assignment.
void apply_override(YamlCursor& root, const std::string& assignment);
/// The same for a value that is already a YAML node (dotted key without "=").
void apply_override(YamlCursor& root, const std::string& key, const YAML::Node& value);

/// A reference table from CSV: an optional header line, then rows "t, v1, v2, …" (comma or
/// whitespace separated); t strictly increasing, ≥ 2 rows, all values finite. columns: the
/// header names of the value columns to use, in joint order (empty: columns 2..k+1).
/// Throws InputError naming the file and line.
std::shared_ptr<ReferenceTable> load_reference_csv(const std::string& path, int k,
                                                   const std::vector<std::string>& columns = {});

/// parse_controller_params (psmc/io/controller_params.hpp) on top of the robot's defaults at the mapping's T (default_params of
/// psmc/analysis/gain_design.hpp: the paper's for compact4, designed gains otherwise, with `design`'s
/// options, e.g. the scenario's poses). When the mapping gives K_P, K_D, D_a and lambda all
/// explicitly no design runs. node may be null (no controller section: the defaults alone).
/// A design that misses its targets is a DesignError naming the file.
ControllerParams parse_controller_with_defaults(const YamlCursor* node, const Model& model,
                                                const GainDesignOptions& design = {});

/// Reads a parameter file (the mapping at its root, or under a `controller:` key).
ControllerParams load_controller_params(const std::string& path, const Model& model);

/// The plant's robot of a scenario's `plant_model:` mapping (docs/scenarios.md): `nominal` with
/// its overrides, validated by require_valid_model (its sampled checks decided by `scaled`'s bounds
/// where they can, with the same verdict: ScaledModelCheck). InputError names the key.
Model plant_model_from_yaml(const YamlCursor& plant_model, const Model& nominal, const ScaledModelCheck* scaled = nullptr);

/// The initial plant state [q; θ; q̇; θ̇] [4k] of a scenario document: rest at `initial.q`
/// (default 0) of `plant`, θ = q + K_t⁻¹ g(q), unless `initial` gives θ, q̇ or θ̇.
Eigen::VectorXd initial_state_from_yaml(const YamlCursor& root, const Model& plant);

/// The top-level keys a scenario accepts.
const std::vector<std::string>& scenario_keys();

}  // namespace psmc::io
