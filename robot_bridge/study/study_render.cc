// SPDX-License-Identifier: Apache-2.0
// The study's figures as SVG (hand-written XML, as robot_bridge/executive/
// render.cc draws the episode pictures); WriteStudy converts them to PNG.
#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "robot_bridge/executive/svg.h"
#include "robot_bridge/study/study.h"

namespace gkplan::study {
namespace {

using executive::kSvgColours;
using executive::SvgEscape;

std::ostringstream Svg(double width, double height) { return executive::SvgDocument(width, height); }

/// A tick step of 1, 2 or 5 times a power of ten giving about 5 ticks up to `top`.
double TickStep(double top) {
  if (!(top > 0.0)) return 1.0;
  const double raw = top / 5.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10.0 * p;
}

std::string Label(double v) {
  std::ostringstream out;
  if (std::abs(v - std::round(v)) < 1e-9) {
    out << static_cast<long long>(std::llround(v));
  } else {
    out << std::setprecision(3) << v;
  }
  return out.str();
}

/// A plotting area: data (x, y) to pixels, y from 0 up to y_max, or on a
/// log scale from y_min (> 0) to y_max.
struct Panel {
  double left, top, width, height;
  double x_min, x_max, y_max;
  bool log = false;
  double y_min = 1.0;
  double X(double x) const { return left + (x_max > x_min ? (x - x_min) / (x_max - x_min) : 0.5) * width; }
  double Y(double y) const {
    if (log) {
      const double f = (std::log10(std::max(y, y_min)) - std::log10(y_min)) / (std::log10(y_max) - std::log10(y_min));
      return top + height - f * height;
    }
    return top + height - (y_max > 0.0 ? y / y_max : 0.0) * height;
  }
};

/// Axes, the y grid and labels, the title.
void DrawAxes(std::ostringstream& out, const Panel& p, const std::string& title, const std::string& x_label,
              const std::string& y_label) {
  out << "<text x=\"" << p.left + p.width / 2 << "\" y=\"" << p.top - 12
      << "\" text-anchor=\"middle\" font-size=\"14\">" << SvgEscape(title) << "</text>\n";
  std::vector<double> ticks;
  if (p.log) {
    for (double y = p.y_min; y <= p.y_max * 1.0001; y *= 10.0) ticks.push_back(y);
  } else {
    const double step = TickStep(p.y_max);
    for (double y = 0.0; y <= p.y_max + 1e-9; y += step) ticks.push_back(y);
  }
  for (double y : ticks) {
    out << "<line x1=\"" << p.left << "\" y1=\"" << p.Y(y) << "\" x2=\"" << p.left + p.width << "\" y2=\"" << p.Y(y)
        << "\" stroke=\"#ddd\"/>\n"
        << "<text x=\"" << p.left - 6 << "\" y=\"" << p.Y(y) + 4 << "\" text-anchor=\"end\">" << Label(y)
        << "</text>\n";
  }
  out << "<line x1=\"" << p.left << "\" y1=\"" << p.top + p.height << "\" x2=\"" << p.left + p.width << "\" y2=\""
      << p.top + p.height << "\" stroke=\"black\"/>\n"
      << "<line x1=\"" << p.left << "\" y1=\"" << p.top << "\" x2=\"" << p.left << "\" y2=\"" << p.top + p.height
      << "\" stroke=\"black\"/>\n"
      << "<text x=\"" << p.left + p.width / 2 << "\" y=\"" << p.top + p.height + 34
      << "\" text-anchor=\"middle\">" << SvgEscape(x_label) << "</text>\n"
      << "<text transform=\"translate(" << p.left - 44 << "," << p.top + p.height / 2
      << ") rotate(-90)\" text-anchor=\"middle\">" << SvgEscape(y_label) << "</text>\n";
}

struct Stat {
  double mean = 0.0;
  double sd = 0.0;
  int n = 0;
};

Stat StatOf(const std::vector<double>& v) {
  Stat s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= s.n;
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = s.n > 1 ? std::sqrt(s.sd / (s.n - 1)) : 0.0;
  return s;
}

/// The objects and strategies in the order they first appear.
std::vector<std::string> Objects(const StudyResult& r) {
  std::vector<std::string> out;
  for (const EpisodeRow& e : r.episodes) {
    if (std::find(out.begin(), out.end(), e.object) == out.end()) out.push_back(e.object);
  }
  return out;
}
std::vector<std::string> Strategies(const StudyResult& r) {
  std::vector<std::string> out;
  for (const EpisodeRow& e : r.episodes) {
    if (std::find(out.begin(), out.end(), e.strategy) == out.end()) out.push_back(e.strategy);
  }
  return out;
}

/// Grouped bars: one group per object, one bar per strategy, with optional
/// ±1 s.d. whiskers and a value label on each bar.
std::string GroupedBars(const StudyResult& r, const std::string& title, const std::string& y_label,
                        const std::string& css_class, const std::map<std::pair<std::string, std::string>, Stat>& values,
                        bool whiskers, double fixed_top, const std::string& unit) {
  const std::vector<std::string> objects = Objects(r);
  const std::vector<std::string> strategies = Strategies(r);
  const double width = 140.0 + 60.0 * static_cast<double>(objects.size() * (strategies.size() + 1));
  std::ostringstream out = Svg(std::max(width, 560.0), 420.0);
  double top = fixed_top;
  if (!(top > 0.0)) {
    for (const auto& [key, s] : values) top = std::max(top, s.mean + (whiskers ? s.sd : 0.0));
    top = top > 0.0 ? top * 1.15 : 1.0;
  }
  Panel p{70.0, 50.0, std::max(width, 560.0) - 230.0, 300.0, 0.0, 1.0, top};
  DrawAxes(out, p, title, "object", y_label);
  const double group = p.width / static_cast<double>(std::max<std::size_t>(1, objects.size()));
  const double bar = group / static_cast<double>(strategies.size() + 1);
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const double x0 = p.left + group * static_cast<double>(o) + bar / 2;
    out << "<text x=\"" << p.left + group * (static_cast<double>(o) + 0.5) << "\" y=\"" << p.top + p.height + 16
        << "\" text-anchor=\"middle\">" << SvgEscape(objects[o]) << "</text>\n";
    for (std::size_t k = 0; k < strategies.size(); ++k) {
      const auto it = values.find({objects[o], strategies[k]});
      if (it == values.end()) continue;
      const Stat& s = it->second;
      const double x = x0 + bar * static_cast<double>(k);
      out << "<rect class=\"" << css_class << "\" data-object=\"" << SvgEscape(objects[o]) << "\" data-strategy=\""
          << SvgEscape(strategies[k]) << "\" data-value=\"" << s.mean << "\" x=\"" << x + 2 << "\" y=\"" << p.Y(s.mean)
          << "\" width=\"" << bar - 4 << "\" height=\"" << p.Y(0) - p.Y(s.mean) << "\" fill=\""
          << kSvgColours[k % kSvgColours.size()] << "\"/>\n";
      if (whiskers && s.n > 1) {
        const double cx = x + bar / 2;
        out << "<line x1=\"" << cx << "\" y1=\"" << p.Y(std::max(0.0, s.mean - s.sd)) << "\" x2=\"" << cx
            << "\" y2=\"" << p.Y(s.mean + s.sd) << "\" stroke=\"black\"/>\n";
      }
      out << "<text x=\"" << x + bar / 2 << "\" y=\"" << p.Y(s.mean) - 4
          << "\" text-anchor=\"middle\" font-size=\"10\">" << std::setprecision(s.mean < 10 ? 1 : 0) << s.mean
          << unit << "</text>\n"
          << std::setprecision(2);
    }
  }
  const double lx = p.left + p.width + 20;
  for (std::size_t k = 0; k < strategies.size(); ++k) {
    const double ly = p.top + 18.0 * static_cast<double>(k);
    out << "<rect x=\"" << lx << "\" y=\"" << ly << "\" width=\"12\" height=\"12\" fill=\""
        << kSvgColours[k % kSvgColours.size()] << "\"/><text x=\"" << lx + 18 << "\" y=\"" << ly + 10 << "\">"
        << SvgEscape(strategies[k]) << "</text>\n";
  }
  out << "</svg>\n";
  return out.str();
}

}  // namespace

std::string RenderFig6Svg(const StudyResult& r) {
  // Per (object, strategy) series and replan number: the plans' values.
  struct Series {
    std::string object, strategy;
    std::map<int, std::vector<double>> ms, expansions;
  };
  std::vector<Series> series;
  for (const std::string& strategy : {std::string("gkplan"), std::string("value-iteration")}) {
    for (const std::string& object : Objects(r)) {
      Series s{object, strategy, {}, {}};
      for (const PlanRow& p : r.plans) {
        if (p.object != object || p.strategy != strategy) continue;
        s.ms[p.replan].push_back(p.planning_ms);
        s.expansions[p.replan].push_back(static_cast<double>(p.expansions));
      }
      if (!s.ms.empty()) series.push_back(std::move(s));
    }
  }
  int max_replan = 0;
  // Log scales: value iteration's plans are orders of magnitude above LAO*'s.
  double top_ms = 1.0, top_exp = 1.0, low_ms = 1e9, low_exp = 1e9;
  for (const Series& s : series) {
    max_replan = std::max(max_replan, s.ms.rbegin()->first);
    for (const auto& [k, v] : s.ms) {
      top_ms = std::max(top_ms, StatOf(v).mean + StatOf(v).sd);
      low_ms = std::min(low_ms, StatOf(v).mean);
    }
    for (const auto& [k, v] : s.expansions) {
      top_exp = std::max(top_exp, StatOf(v).mean + StatOf(v).sd);
      low_exp = std::min(low_exp, StatOf(v).mean);
    }
  }
  auto decade_below = [](double v) { return std::pow(10.0, std::floor(std::log10(std::max(v, 1e-3)))); };
  auto decade_above = [](double v) { return std::pow(10.0, std::ceil(std::log10(std::max(v, 1e-3)) + 1e-9)); };
  std::ostringstream out = Svg(980.0, 440.0);
  const double x_max = std::max(1, max_replan) + 0.5;
  std::array<Panel, 2> panels{Panel{80.0, 50.0, 330.0, 300.0, -0.5, x_max, decade_above(top_ms)},
                              Panel{530.0, 50.0, 330.0, 300.0, -0.5, x_max, decade_above(top_exp)}};
  panels[0].log = panels[1].log = true;
  panels[0].y_min = std::min(decade_below(low_ms), panels[0].y_max / 10.0);
  panels[1].y_min = std::min(std::max(1.0, decade_below(low_exp)), panels[1].y_max / 10.0);
  DrawAxes(out, panels[0], "planning time per plan (mean ± 1 s.d.)", "replan number", "planning time [ms], log scale");
  DrawAxes(out, panels[1], "expansions per plan (mean ± 1 s.d.)", "replan number", "belief states expanded, log scale");
  for (const Panel& p : panels) {
    for (int k = 0; k <= max_replan; ++k) {
      out << "<text x=\"" << p.X(k) << "\" y=\"" << p.top + p.height + 16 << "\" text-anchor=\"middle\">" << k
          << "</text>\n";
    }
  }
  const std::vector<std::string> objects = Objects(r);
  for (std::size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    const std::size_t colour =
        static_cast<std::size_t>(std::find(objects.begin(), objects.end(), s.object) - objects.begin());
    const bool vi = s.strategy == "value-iteration";
    // Side by side at each replan number, so error bars do not overlap.
    const double shift = (static_cast<double>(i) - 0.5 * static_cast<double>(series.size() - 1)) * 0.08;
    for (int panel = 0; panel < 2; ++panel) {
      const Panel& p = panels[static_cast<std::size_t>(panel)];
      const auto& data = panel == 0 ? s.ms : s.expansions;
      std::ostringstream points;
      points << std::fixed << std::setprecision(2);
      for (const auto& [k, v] : data) points << p.X(k + shift) << "," << p.Y(StatOf(v).mean) << " ";
      out << "<polyline class=\"series\" data-object=\"" << SvgEscape(s.object) << "\" data-strategy=\""
          << SvgEscape(s.strategy) << "\" data-panel=\"" << (panel == 0 ? "ms" : "expansions") << "\" points=\""
          << points.str() << "\" fill=\"none\" stroke=\"" << kSvgColours[colour % kSvgColours.size()]
          << "\" stroke-width=\"2\"" << (vi ? " stroke-dasharray=\"6,4\"" : "") << "/>\n";
      for (const auto& [k, v] : data) {
        const Stat st = StatOf(v);
        const double x = p.X(k + shift);
        out << "<circle class=\"point\" data-replan=\"" << k << "\" data-n=\"" << st.n << "\" cx=\"" << x
            << "\" cy=\"" << p.Y(st.mean) << "\" r=\"3\" fill=\"" << kSvgColours[colour % kSvgColours.size()] << "\"/>\n"
            << "<line class=\"error\" x1=\"" << x << "\" y1=\"" << p.Y(std::max(0.0, st.mean - st.sd)) << "\" x2=\""
            << x << "\" y2=\"" << p.Y(st.mean + st.sd) << "\" stroke=\"" << kSvgColours[colour % kSvgColours.size()]
            << "\"/>\n";
      }
    }
  }
  for (std::size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    const std::size_t colour =
        static_cast<std::size_t>(std::find(objects.begin(), objects.end(), s.object) - objects.begin());
    const double lx = 880.0, ly = 60.0 + 18.0 * static_cast<double>(i);
    out << "<line x1=\"" << lx << "\" y1=\"" << ly << "\" x2=\"" << lx + 16 << "\" y2=\"" << ly << "\" stroke=\""
        << kSvgColours[colour % kSvgColours.size()] << "\" stroke-width=\"2\""
        << (s.strategy == "value-iteration" ? " stroke-dasharray=\"6,4\"" : "") << "/><text x=\"" << lx + 20
        << "\" y=\"" << ly + 4 << "\" font-size=\"10\">" << SvgEscape(s.object) << (s.strategy == "gkplan" ? "" : " VI")
        << "</text>\n";
  }
  out << "<text x=\"490\" y=\"425\" text-anchor=\"middle\" font-size=\"11\">solid: gkplan (LAO*); dashed: value "
         "iteration on the same belief MDP; a point needs one plan with that replan number</text>\n";
  out << "</svg>\n";
  return out.str();
}

std::string RenderActionsSvg(const StudyResult& r) {
  std::map<std::pair<std::string, std::string>, std::vector<double>> actions;
  for (const EpisodeRow& e : r.episodes) {
    if (e.success) actions[{e.object, e.strategy}].push_back(e.actions);
  }
  std::map<std::pair<std::string, std::string>, Stat> values;
  for (const auto& [key, v] : actions) values[key] = StatOf(v);
  return GroupedBars(r, "actions to success (mean ± 1 s.d., successful episodes)", "actions", "actions", values,
                     true, 0.0, "");
}

std::string RenderSuccessSvg(const StudyResult& r) {
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> counts;
  for (const EpisodeRow& e : r.episodes) {
    auto& c = counts[{e.object, e.strategy}];
    c.first += e.success ? 1 : 0;
    ++c.second;
  }
  std::map<std::pair<std::string, std::string>, Stat> values;
  for (const auto& [key, c] : counts) values[key] = Stat{100.0 * c.first / c.second, 0.0, c.second};
  return GroupedBars(r, "success rate", "episodes that succeeded [%]", "success", values, false, 110.0, "%");
}

}  // namespace gkplan::study
