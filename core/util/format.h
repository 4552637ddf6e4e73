// SPDX-License-Identifier: Apache-2.0
// A minimal "{}" formatter for error messages (core depends on Eigen only, and
// GCC 12 has no <format>).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <charconv>
#include <sstream>
#include <string>
#include <string_view>

namespace gkplan {

namespace internal {
inline void FormatRest(std::ostringstream& out, std::string_view fmt) { out << fmt; }

template <typename T, typename... Rest>
void FormatRest(std::ostringstream& out, std::string_view fmt, const T& first, const Rest&... rest) {
  const auto pos = fmt.find("{}");
  if (pos == std::string_view::npos) {
    out << fmt;
    return;
  }
  out << fmt.substr(0, pos) << first;
  FormatRest(out, fmt.substr(pos + 2), rest...);
}
}  // namespace internal

/// Replaces each "{}" in `fmt` with the next argument, streamed with the
/// default precision (6 significant digits).
template <typename... Args>
std::string Format(std::string_view fmt, const Args&... args) {
  std::ostringstream out;
  internal::FormatRest(out, fmt, args...);
  return out.str();
}

/// The shortest text that reads back as the same double ("0.1", "1.0000001",
/// "nan", "inf"), for the values in error messages: Format's 6 significant
/// digits would show an axis of norm 1.0000001 as "|axis| = 1".
inline std::string FormatDouble(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

/// The parts of a pose that are not finite, for error messages:
/// "translation (nan, 0, 0)", "rotation ((1, 0, 0), (0, inf, 0), (0, 0, 1))",
/// both separated by ", ", or "last row (…)" when only that row is.
inline std::string DescribeNonFinite(const Eigen::Isometry3d& X) {
  std::ostringstream out;
  const auto row = [&out](const auto& r) {
    out << '(';
    for (Eigen::Index k = 0; k < r.size(); ++k) out << (k > 0 ? ", " : "") << FormatDouble(r(k));
    out << ')';
  };
  const bool translation = !X.translation().allFinite();
  const bool rotation = !X.linear().allFinite();
  if (translation) {
    out << "translation ";
    row(X.translation());
  }
  if (rotation) {
    out << (translation ? ", rotation (" : "rotation (");
    for (int r = 0; r < 3; ++r) {
      if (r > 0) out << ", ";
      row(X.linear().row(r));
    }
    out << ')';
  }
  if (!translation && !rotation) {
    out << "last row ";
    row(X.matrix().row(3));
  }
  return out.str();
}

}  // namespace gkplan
