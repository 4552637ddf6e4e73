// SPDX-License-Identifier: Apache-2.0
// A minimal "{}" formatter for error messages (core depends on Eigen only, and
// GCC 12 has no <format>).
#pragma once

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

}  // namespace gkplan
