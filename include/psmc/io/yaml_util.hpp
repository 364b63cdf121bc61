#pragma once
// Helpers for reading YAML with error messages that name the file, the key path, the line
// and what was expected. Every psmc YAML reader (actuators, parameters, scenarios) uses them.
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include "psmc/errors.hpp"

namespace psmc::io {

/// A node together with where it came from, for messages: file and dotted key path.
struct YamlCursor {
  YAML::Node node;
  std::string file;
  std::string path;  ///< e.g. "actuators[2].K_t"; "" for the document root
  /// The `--set key=value` assignments applied to the document, in order (null: none). A node at
  /// or under a --set key came from that --set: messages name it instead of a line and column.
  std::shared_ptr<const std::vector<std::string>> sets = nullptr;

  /// Child by key ("" path joins with '.'); the child may be undefined (check with has()).
  YamlCursor operator[](const std::string& key) const;
  /// Element of a sequence.
  YamlCursor operator[](std::size_t i) const;
  bool has(const std::string& key) const;
  /// " (line L, column C)" of this node, or "" when unknown or the node came from a --set.
  std::string where() const;
  /// The --set assignment this node came from (the last one whose key is the path or a parent
  /// of it), or "" for a node of the file.
  std::string set_origin() const;
  /// Throws InputError(file, path, message + location); for a node from a --set the key reads
  /// "--set KEY=VALUE: path" and there is no location.
  [[noreturn]] void fail(const std::string& message) const;

  void require_map() const;
  void require_sequence() const;
  /// Rejects keys outside `allowed` (names the unknown key and lists the allowed ones).
  void only_keys(std::initializer_list<const char*> allowed) const;
  void only_keys(const std::vector<std::string>& allowed) const;
  /// Throws if the key is missing.
  YamlCursor required(const std::string& key) const;

  double as_double() const;        ///< a number; ±infinity as .inf / -.inf (limits), NaN rejected
  double as_finite() const;        ///< a finite number (infinity rejected too)
  int as_int() const;              ///< an integer
  bool as_bool() const;
  std::string as_string() const;   ///< a scalar
  /// A list of exactly n numbers, or (when broadcast) a single number used for all n.
  Eigen::VectorXd as_vector(int n, bool broadcast = true) const;
  /// A list of numbers of any length ≥ 1.
  std::vector<double> as_list() const;
};

/// Parses a file; syntax errors become InputError with the file, line and column.
YamlCursor load_yaml_file(const std::string& path);
/// Parses text (for --set overrides and tests); `name` is used as the file in messages.
YamlCursor load_yaml_string(const std::string& text, const std::string& name);

}  // namespace psmc::io
