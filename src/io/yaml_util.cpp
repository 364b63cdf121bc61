#include "psmc/io/yaml_util.hpp"

#include <cmath>
#include <filesystem>
#include <optional>

#include "psmc/io/paths.hpp"

namespace psmc::io {

YamlCursor YamlCursor::operator[](const std::string& key) const {
  YAML::Node child;
  if (node.IsMap()) child = node[key];
  return {child, file, path.empty() ? key : path + "." + key, sets};
}

YamlCursor YamlCursor::operator[](std::size_t i) const {
  return {node[i], file, path + "[" + std::to_string(i) + "]", sets};
}

bool YamlCursor::has(const std::string& key) const { return node.IsMap() && node[key].IsDefined(); }

std::string YamlCursor::set_origin() const {
  if (!sets) return "";
  // the cursor's path with list indices as dotted parts, as a --set key spells them
  std::string dotted;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (path[i] == '[') dotted += '.';
    else if (path[i] != ']') dotted += path[i];
  }
  for (auto it = sets->rbegin(); it != sets->rend(); ++it) {
    const std::string key = it->substr(0, it->find('='));
    if (dotted == key || (dotted.size() > key.size() && dotted.compare(0, key.size(), key) == 0 && dotted[key.size()] == '.'))
      return *it;
  }
  return "";
}

std::string YamlCursor::where() const {
  if (!node.IsDefined() || !set_origin().empty()) return "";
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return "";
  return " (line " + std::to_string(m.line + 1) + ", column " + std::to_string(m.column + 1) + ")";
}

void YamlCursor::fail(const std::string& message) const {
  const std::string origin = set_origin();
  if (!origin.empty()) throw InputError(file, "--set " + origin + (path.empty() ? "" : ": " + path), message);
  throw InputError(file, path, message + where());
}

void YamlCursor::require_map() const {
  if (!node.IsDefined() || node.IsNull()) fail("missing; expected a mapping of keys");
  if (!node.IsMap()) fail("expected a mapping (key: value), got a " + std::string(node.IsSequence() ? "list" : "scalar"));
}

void YamlCursor::require_sequence() const {
  if (!node.IsDefined() || !node.IsSequence()) fail("expected a list");
}

void YamlCursor::only_keys(std::initializer_list<const char*> allowed) const {
  only_keys(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void YamlCursor::only_keys(const std::vector<std::string>& allowed) const {
  require_map();
  for (const auto& kv : node) {
    // a key that is itself a list or a mapping (`[a, b]: 1`, `? {a: 1}`) is rejected, not converted
    if (!kv.first.IsScalar() && !kv.first.IsNull())
      YamlCursor{kv.first, file, path, sets}.fail(std::string("expected a key name, got a ") +
                                             (kv.first.IsSequence() ? "list" : "mapping") + " as a key");
    const std::string key = kv.first.as<std::string>();
    bool ok = false;
    for (const auto& a : allowed) ok = ok || key == a;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      YamlCursor c{kv.first, file, path.empty() ? key : path + "." + key, sets};
      c.fail("unknown key '" + key + "'; expected one of: " + list);
    }
  }
}

YamlCursor YamlCursor::required(const std::string& key) const {
  require_map();
  if (!has(key)) fail("missing required key '" + key + "'");
  return (*this)[key];
}

double YamlCursor::as_double() const {
  if (!node.IsDefined() || !node.IsScalar()) fail("expected a number");
  const std::string s = node.Scalar();
  // accept the YAML spellings of infinity; reject NaN and anything non-numeric
  if (s == ".inf" || s == "inf" || s == "+.inf" || s == "Inf") return INFINITY;
  if (s == "-.inf" || s == "-inf" || s == "-Inf") return -INFINITY;
  double v = 0.0;
  std::size_t used = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    fail("expected a number, got '" + s + "'");
  }
  if (used != s.size()) fail("expected a number, got '" + s + "'");
  if (std::isnan(v)) fail("expected a number, got NaN");
  return v;
}

double YamlCursor::as_finite() const {
  const double v = as_double();
  if (!std::isfinite(v)) fail("expected a finite number, got " + node.Scalar());
  return v;
}

int YamlCursor::as_int() const {
  const double v = as_double();
  if (!std::isfinite(v) || v != std::floor(v) || std::fabs(v) > 2e9) fail("expected an integer");
  return static_cast<int>(v);
}

bool YamlCursor::as_bool() const {
  if (!node.IsDefined() || !node.IsScalar()) fail("expected true or false");
  const std::string s = node.Scalar();
  if (s == "true" || s == "yes" || s == "on") return true;
  if (s == "false" || s == "no" || s == "off") return false;
  fail("expected true or false, got '" + s + "'");
}

std::string YamlCursor::as_string() const {
  if (!node.IsDefined() || !node.IsScalar()) fail("expected a string");
  return node.Scalar();
}

Eigen::VectorXd YamlCursor::as_vector(int n, bool broadcast) const {
  if (node.IsDefined() && node.IsScalar() && broadcast) return Eigen::VectorXd::Constant(n, as_double());
  if (!node.IsDefined() || !node.IsSequence())
    fail(broadcast ? "expected a number or a list of " + std::to_string(n) + " numbers"
                   : "expected a list of " + std::to_string(n) + " numbers");
  if (static_cast<int>(node.size()) != n)
    // the broadcastable vectors are the per-joint ones; a point or an interval is not
    fail("expected " + std::to_string(n) + " values" + (broadcast ? " (one per joint)" : "") + ", got " +
         std::to_string(node.size()));
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = (*this)[static_cast<std::size_t>(i)].as_double();
  return v;
}

std::vector<double> YamlCursor::as_list() const {
  if (node.IsDefined() && node.IsScalar()) return {as_double()};
  if (!node.IsDefined() || !node.IsSequence() || node.size() == 0) fail("expected a list of numbers");
  std::vector<double> v;
  for (std::size_t i = 0; i < node.size(); ++i) v.push_back((*this)[i].as_double());
  return v;
}

namespace {
YamlCursor parse(const std::string& text, const std::string& name) {
  try {
    return {YAML::Load(text), name, "", nullptr};
  } catch (const YAML::Exception& e) {
    throw InputError(name, "", "YAML syntax error at line " + std::to_string(e.mark.line + 1) + ", column " +
                                   std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}
}  // namespace

YamlCursor load_yaml_file(const std::string& path) {
  // a directory opens as a stream on Linux but reads nothing: name it for what it is
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, "", "is a directory; expected a YAML file");
  const std::optional<std::string> text = read_text_file(path);
  if (!text) throw InputError(path, "", "cannot open file");
  if (text->find_first_not_of(" \t\r\n") == std::string::npos) throw InputError(path, "", "the file is empty");
  return parse(*text, path);
}

YamlCursor load_yaml_string(const std::string& text, const std::string& name) { return parse(text, name); }

}  // namespace psmc::io
