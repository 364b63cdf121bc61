#include "psmc/io/json.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace psmc::io {

std::string json_string(const std::string& s) {
  std::string r = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': r += "\\\""; break;
      case '\\': r += "\\\\"; break;
      case '\n': r += "\\n"; break;
      case '\t': r += "\\t"; break;
      case '\r': r += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          r += buf;
        } else {
          r += c;
        }
    }
  }
  return r + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  if (v == 0.0) return "0";  // no "-0"

  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

void JsonWriter::newline() {
  if (indent_ <= 0) return;
  out_ << '\n' << std::string(static_cast<std::size_t>(indent_) * stack_.size(), ' ');
}

void JsonWriter::before_value() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!stack_.empty()) {
    if (!stack_.back().first) out_ << ',';
    stack_.back().first = false;
    newline();
  }
}

JsonWriter& JsonWriter::begin_object() {
  before_value();
  out_ << '{';
  stack_.push_back({false, true});
  return *this;
}
JsonWriter& JsonWriter::end_object() {
  const bool empty = stack_.back().first;
  stack_.pop_back();
  if (!empty) newline();
  out_ << '}';
  if (stack_.empty()) out_ << '\n';
  return *this;
}
JsonWriter& JsonWriter::begin_array() {
  before_value();
  out_ << '[';
  stack_.push_back({true, true});
  return *this;
}
JsonWriter& JsonWriter::end_array() {
  const bool empty = stack_.back().first;
  stack_.pop_back();
  if (!empty) newline();
  out_ << ']';
  return *this;
}
JsonWriter& JsonWriter::key(const std::string& k) {
  before_value();
  out_ << json_string(k) << (indent_ > 0 ? ": " : ":");
  after_key_ = true;
  return *this;
}
JsonWriter& JsonWriter::value(double v) { before_value(); out_ << json_number(v); return *this; }
JsonWriter& JsonWriter::value(int v) { before_value(); out_ << v; return *this; }
JsonWriter& JsonWriter::value(long v) { before_value(); out_ << v; return *this; }
JsonWriter& JsonWriter::value(bool v) { before_value(); out_ << (v ? "true" : "false"); return *this; }
JsonWriter& JsonWriter::value(const std::string& v) { before_value(); out_ << json_string(v); return *this; }
JsonWriter& JsonWriter::null() { before_value(); out_ << "null"; return *this; }

JsonWriter& JsonWriter::value(const Eigen::VectorXd& v) {
  // short numeric arrays stay on one line
  before_value();
  out_ << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) out_ << (i ? ", " : "") << json_number(v[i]);
  out_ << ']';
  return *this;
}

JsonWriter& JsonWriter::value(const Eigen::MatrixXd& m) {
  begin_array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) value(Eigen::VectorXd(m.row(r).transpose()));
  return end_array();
}

}  // namespace psmc::io
