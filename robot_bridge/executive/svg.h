// SPDX-License-Identifier: Apache-2.0
// What every hand-written SVG picture here shares (the episode's in
// render.cc, the study's in robot_bridge/study/study_render.cc): the colour
// cycle, XML escaping of text and the document's opening.
#pragma once

#include <array>
#include <iomanip>
#include <sstream>
#include <string>

namespace gkplan::executive {

/// The colour cycle of series, candidates and strategies: series k takes
/// kSvgColours[k % kSvgColours.size()].
inline constexpr std::array<const char*, 8> kSvgColours{"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                                        "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};

/// `text` with &, <, > and " escaped, for element text and attribute values.
inline std::string SvgEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// A stream holding the XML declaration, the opening `<svg>` of a
/// `width` × `height` [px] picture (sans-serif, 12 px) and a white
/// background; numbers are written with two decimals. The caller closes it
/// with `</svg>`.
inline std::ostringstream SvgDocument(double width, double height) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2);
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
      << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  return out;
}

}  // namespace gkplan::executive
