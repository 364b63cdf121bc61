#pragma once
// A small streaming JSON writer (objects, arrays, numbers, strings, null) for CLI output
// and metrics files. Non-finite numbers are written as null (JSON has no NaN).
#include <Eigen/Core>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace psmc::io {

class JsonWriter {
 public:
  explicit JsonWriter(std::ostream& out, int indent = 2) : out_(out), indent_(indent) {}
  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(const std::string& k);
  JsonWriter& value(double v);
  JsonWriter& value(int v);
  JsonWriter& value(long v);
  JsonWriter& value(bool v);
  JsonWriter& value(const std::string& v);
  JsonWriter& value(const char* v) { return value(std::string(v)); }
  JsonWriter& null();
  /// The number (or other value) held, or null when empty (a metric that is undefined).
  template <class T>
  JsonWriter& value(const std::optional<T>& v) { return v ? value(*v) : null(); }
  JsonWriter& value(const Eigen::VectorXd& v);   ///< array of numbers
  JsonWriter& value(const Eigen::MatrixXd& m);   ///< array of rows
  template <class T>
  JsonWriter& field(const std::string& k, const T& v) { key(k); return value(v); }

 private:
  void before_value();
  void newline();
  std::ostream& out_;
  int indent_;
  struct Level { bool array; bool first; };
  std::vector<Level> stack_;
  bool after_key_ = false;
};

/// Escapes a string for JSON (quotes included).
std::string json_string(const std::string& s);
/// Shortest round-trip decimal of a double ("null" if not finite).
std::string json_number(double v);

}  // namespace psmc::io
