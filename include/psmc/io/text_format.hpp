#pragma once
// Small text helpers shared by the report writers (report.md tables, shell commands).
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

namespace psmc::io {

/// printf-style formatting into a std::string (at most 255 characters).
template <class... A>
std::string fmt(const char* f, A... a) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a...);
  return buf;
}

/// A table cell: "—" for non-finite, integers from 100 up, else 3 significant digits.
inline std::string num(double v) {
  if (!std::isfinite(v)) return "—";
  if (std::abs(v) >= 100.0) return fmt("%.0f", v);
  return fmt("%.3g", v);
}

/// An optional value as a cell ("—" when absent), scaled first.
inline std::string opt(const std::optional<double>& v, double scale = 1.0) { return v ? num(*v * scale) : "—"; }
inline std::string opt(const std::optional<int>& v) { return v ? std::to_string(*v) : "—"; }

/// Single-quoted for /bin/sh.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q.append(c == '\'' ? std::string("'\\''") : std::string(1, c));
  q.push_back('\'');
  return q;
}

}  // namespace psmc::io
