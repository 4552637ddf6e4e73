// SPDX-License-Identifier: Apache-2.0
// The policy of a PlanResponse as an SVG graph: BFS layers from node 0, a
// tidy-tree layout on the BFS tree (every subtree owns a band of columns, so
// boxes never overlap), the other outcomes drawn over it.
#include "client/render.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "client/policy_view.h"
#include "core/util/format.h"

namespace gkplan::client {
namespace {

// Geometry [px]. The node text is monospace so that widths can be estimated.
constexpr double kMargin = 28.0;
constexpr double kBoxW = 250.0;
constexpr double kBoxH = 104.0;
constexpr double kColumn = kBoxW + 46.0;  // horizontal pitch of the columns
constexpr double kLayer = kBoxH + 84.0;   // vertical pitch of the BFS layers
constexpr double kNodeFont = 13.0;
constexpr double kEdgeFont = 12.0;
constexpr double kMonoAdvance = 0.602;  // DejaVu Sans Mono advance per em
constexpr double kSansAdvance = 0.58;   // a generous DejaVu Sans average per em
constexpr double kBarH = 12.0;
constexpr double kBackEdgeRoom = 110.0;  // right of the graph for back-edge curves and labels

// Tableau 10: distinguishable, and stable per candidate index.
constexpr std::array<const char*, 10> kPalette = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2",
                                                  "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
                                                  "#9c755f", "#bab0ac"};

/// A coordinate for an attribute.
std::string Px(double value) { return Fixed(value, 1); }

std::string Escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // Control characters are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') {
          out += '?';
        } else {
          out += c;
        }
    }
  }
  return out;
}

/// `text` cut to `max_chars` (bytes; names are ASCII in practice) with "..".
std::string Fit(const std::string& text, std::size_t max_chars) {
  if (text.size() <= max_chars || max_chars < 3) return text;
  return text.substr(0, max_chars - 2) + "..";
}

double TextWidth(std::size_t chars, double font, double advance) {
  return static_cast<double>(chars) * font * advance;
}

const char* Kind(const v1::PolicyNode& node) {
  if (node.goal()) return "goal";
  if (node.dead_end()) return "dead-end";
  if (node.frontier()) return "frontier";
  return "inner";
}

class SvgRenderer {
 public:
  SvgRenderer(const v1::PlanResponse& response, const v1::PlanRequest* request,
              const RenderOptions& options)
      : response_(response),
        view_(response, request),
        max_depth_(std::max(0, options.max_depth)) {
    if (request != nullptr) candidates_ = request->problem().candidates_size();
    for (const v1::PolicyNode& node : response_.policy().nodes())
      candidates_ = std::max(candidates_, node.belief_size());
  }

  std::string Render() {
    const bool has_start = view_.Find(0) != nullptr;
    if (has_start) Layout();
    const std::vector<std::string> title = TitleLines(has_start);
    const double graph_width = std::max(0.0, columns_ * kColumn - (kColumn - kBoxW));
    double width = 2.0 * kMargin + graph_width + (back_edges_ ? 2.0 * kBackEdgeRoom : 0.0);
    width = std::max(width, 2.0 * kMargin + TextWidth(title[0].size(), 17.0, kSansAdvance));
    width = std::max(width, 2.0 * kMargin + TextWidth(title[1].size(), 13.0, kSansAdvance));
    width = std::max(width, 520.0);
    const double legend_bottom = LegendHeight(width) + 66.0;
    graph_top_ = legend_bottom + 24.0;
    graph_left_ = (width - graph_width) / 2.0;
    const double height = has_start ? graph_top_ + layers_ * kLayer - (kLayer - kBoxH) +
                                          (below_last_layer_ ? 56.0 : 0.0) + kMargin
                                    : graph_top_ + 40.0;

    out_ << R"(<?xml version="1.0" encoding="UTF-8"?>)" << '\n'
         << R"(<svg xmlns="http://www.w3.org/2000/svg" width=")" << Px(width) << R"(" height=")"
         << Px(height) << R"(" viewBox="0 0 )" << Px(width) << ' ' << Px(height) << R"(">)" << '\n';
    WriteDefs();
    out_ << R"(<rect width="100%" height="100%" fill="#ffffff"/>)" << '\n';
    out_ << R"(<text class="title" x=")" << Px(kMargin) << R"(" y="34">)" << Escape(title[0])
         << "</text>\n";
    out_ << R"(<text class="subtitle" x=")" << Px(kMargin) << R"(" y="56">)" << Escape(title[1])
         << "</text>\n";
    WriteLegend(width, 66.0);
    if (!has_start) {
      out_ << R"(<text class="note" x=")" << Px(kMargin) << R"(" y=")" << Px(graph_top_ + 16.0)
           << R"(">no start node (node 0) in the policy</text>)" << '\n';
    } else {
      out_ << "<g class=\"edges\">\n";
      for (std::uint32_t id : order_) WriteEdges(id);
      out_ << "</g>\n<g class=\"nodes\">\n";
      for (std::uint32_t id : order_) WriteNode(id);
      out_ << "</g>\n";
    }
    out_ << "</svg>\n";
    return out_.str();
  }

 private:
  struct Placed {
    int depth = 0;
    double column = 0.0;                  // centre, in columns
    std::vector<std::uint32_t> children;  // BFS tree children, outcome order
    int cut = 0;                          // outcomes below the depth limit
    std::vector<std::uint32_t> missing;   // outcome targets not in the policy
  };

  /// BFS from node 0 to `max_depth_`, then columns: a leaf of the BFS tree
  /// takes one column, an inner node centres over its children's band.
  void Layout() {
    std::deque<std::uint32_t> queue{0};
    placed_[0] = Placed{};
    while (!queue.empty()) {
      const std::uint32_t id = queue.front();
      queue.pop_front();
      order_.push_back(id);
      Placed& here = placed_[id];
      layers_ = std::max(layers_, here.depth + 1);
      for (const v1::Outcome& outcome : view_.Find(id)->outcomes()) {
        const std::uint32_t next = outcome.node();
        if (view_.Find(next) == nullptr) {
          here.missing.push_back(next);
          continue;
        }
        if (placed_.contains(next)) continue;
        if (here.depth >= max_depth_) {
          ++here.cut;
          continue;
        }
        Placed child;
        child.depth = here.depth + 1;
        here.children.push_back(next);
        placed_.emplace(next, std::move(child));
        queue.push_back(next);
      }
      if (here.cut > 0 || !here.missing.empty()) below_last_layer_ = true;
    }
    // Room for the arcs that leave the layers: same-layer arcs dip under the
    // last layer, back edges bulge right of the rightmost column.
    for (std::uint32_t id : order_) {
      for (const v1::Outcome& outcome : view_.Find(id)->outcomes()) {
        const auto it = placed_.find(outcome.node());
        if (it == placed_.end() || it->second.depth == placed_[id].depth + 1) continue;
        if (it->second.depth == placed_[id].depth && outcome.node() != id) {
          below_last_layer_ = below_last_layer_ || it->second.depth == layers_ - 1;
        } else {
          back_edges_ = true;
        }
      }
    }
    // Leaves per subtree, deepest first (reverse BFS order), then columns
    // top-down (BFS order).
    std::unordered_map<std::uint32_t, int> leaves;
    for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
      int n = 0;
      for (std::uint32_t child : placed_[*it].children) n += leaves[child];
      leaves[*it] = std::max(1, n);
    }
    columns_ = leaves[0];
    std::unordered_map<std::uint32_t, int> first_column{{0, 0}};
    for (std::uint32_t id : order_) {
      Placed& here = placed_[id];
      const int first = first_column[id];
      here.column = first + leaves[id] / 2.0;
      int next = first;
      for (std::uint32_t child : here.children) {
        first_column[child] = next;
        next += leaves[child];
      }
    }
  }

  double CentreX(std::uint32_t id) const {
    return graph_left_ + placed_.at(id).column * kColumn - (kColumn - kBoxW) / 2.0;
  }
  double TopY(std::uint32_t id) const { return graph_top_ + placed_.at(id).depth * kLayer; }

  std::vector<std::string> TitleLines(bool has_start) const {
    const v1::PlanStats& stats = response_.stats();
    std::string first =
        response_.request_id().empty() ? std::string("policy") : response_.request_id();
    first += Format(": {}, expected cost {}", v1::PlanStatus_Name(response_.status()),
                    Fixed(response_.expected_cost(), 3));
    std::string second =
        Format("{} expansions, {} SIM calls, solution size {}, {} ms", stats.expansions(),
               stats.sim_calls(), stats.solution_size(), Fixed(stats.planning_ms(), 1));
    if (has_start) {
      second += Format("  |  {} of {} nodes drawn, depth limit {}  |  moved = {} from node 0 [m]",
                       placed_.size(), response_.policy().nodes_size(), max_depth_,
                       view_.goal_vertex().empty() ? std::string("largest vertex move")
                                                   : "goal vertex " + view_.goal_vertex());
    }
    return {first, second};
  }

  /// The legend's items: one per candidate, then the box kinds.
  struct LegendItem {
    std::string label;
    double width;
  };
  std::vector<LegendItem> LegendItems() const {
    std::vector<LegendItem> items;
    for (int c = 0; c < candidates_; ++c) {
      const std::string name = Fit(view_.CandidateName(static_cast<std::uint32_t>(c)), 40);
      items.push_back({name, 22.0 + TextWidth(name.size(), kNodeFont, kMonoAdvance) + 20.0});
    }
    return items;
  }

  double LegendHeight(double width) const {
    double x = kMargin;
    int rows = 1;
    for (const LegendItem& item : LegendItems()) {
      if (x + item.width > width - kMargin && x > kMargin) {
        ++rows;
        x = kMargin;
      }
      x += item.width;
    }
    return rows * 22.0 + 24.0;  // + the row of box kinds
  }

  void WriteDefs() {
    out_ << "<defs>\n"
         << R"(<marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="8" )"
         << R"(markerHeight="8" markerUnits="userSpaceOnUse" orient="auto">)"
         << R"(<path d="M0,0 L10,5 L0,10 z" fill="#555555"/></marker>)" << '\n'
         << "<style>\n"
         << "text { font-family: 'DejaVu Sans', sans-serif; fill: #222222; }\n"
         << ".title { font-size: 17px; font-weight: bold; }\n"
         << ".subtitle, .note { font-size: 13px; fill: #444444; }\n"
         << ".mono, .legend-name, .legend-kind, .edge-label, .cut text, .missing text"
         << " { font-family: 'DejaVu Sans Mono', monospace; }\n"
         << ".mono { font-size: " << kNodeFont << "px; }\n"
         << ".legend-name, .legend-kind { font-size: " << kNodeFont << "px; }\n"
         << ".edge-label, .cut text, .missing text { font-size: " << kEdgeFont << "px; }\n"
         << ".head { font-weight: bold; }\n"
         << ".box { stroke-width: 1.5; }\n"
         << ".box.inner { fill: #ffffff; stroke: #444444; }\n"
         << ".box.goal { fill: #dff3df; stroke: #2e7d32; stroke-width: 2.5; }\n"
         << ".box.dead-end { fill: #fbe0e0; stroke: #c62828; stroke-width: 2.5; }\n"
         << ".box.frontier { fill: #eeeeee; stroke: #888888; stroke-dasharray: 6 4; }\n"
         << ".marker.goal { fill: #2e7d32; } .marker.dead-end { fill: #c62828; }\n"
         << ".marker.frontier { fill: #666666; }\n"
         << ".edge path { fill: none; stroke: #555555; }\n"
         << ".label-bg { fill: #ffffff; fill-opacity: 0.9; }\n"
         << ".cut line { stroke: #888888; stroke-dasharray: 3 3; stroke-width: 1.5; }\n"
         << ".missing text { fill: #c62828; }\n"
         << "</style>\n</defs>\n";
  }

  void WriteLegend(double width, double top) {
    double x = kMargin;
    double y = top;
    out_ << "<g class=\"legend\">\n";
    int c = 0;
    for (const LegendItem& item : LegendItems()) {
      if (x + item.width > width - kMargin && x > kMargin) {
        x = kMargin;
        y += 22.0;
      }
      out_ << R"(<rect x=")" << Px(x) << R"(" y=")" << Px(y) << R"(" width="14" height="14" )"
           << R"(fill=")" << kPalette[static_cast<std::size_t>(c) % kPalette.size()]
           << R"("/><text class="legend-name" x=")" << Px(x + 20.0) << R"(" y=")" << Px(y + 12.0)
           << R"(">)" << Escape(item.label) << "</text>\n";
      x += item.width;
      ++c;
    }
    y += 24.0;
    x = kMargin;
    struct Swatch {
      const char* kind;
      const char* text;
    };
    for (const Swatch& s : {Swatch{"goal", "GOAL"}, Swatch{"dead-end", "DEAD END"},
                            Swatch{"frontier", "frontier (not expanded)"}}) {
      out_ << R"(<rect class="box )" << s.kind << R"(" x=")" << Px(x) << R"(" y=")" << Px(y)
           << R"(" width="22" height="14" rx="4"/><text class="legend-kind" x=")" << Px(x + 28.0)
           << R"(" y=")" << Px(y + 12.0) << R"(">)" << s.text << "</text>\n";
      x += 28.0 + TextWidth(std::string_view(s.text).size(), kNodeFont, kMonoAdvance) + 24.0;
    }
    out_ << R"(<text class="legend-kind" x=")" << Px(x) << R"(" y=")" << Px(y + 12.0)
         << R"(">bar = belief over the candidates</text>)" << '\n';
    out_ << "</g>\n";
  }

  std::string OutcomeLabel(const v1::Outcome& outcome) const {
    constexpr int kShownNames = 3;
    std::string names;
    const int n = outcome.candidates_size();
    for (int k = 0; k < std::min(n, kShownNames); ++k) {
      names += (k == 0 ? "" : ", ") + view_.CandidateName(outcome.candidates(k));
    }
    if (n > kShownNames) names += Format(" +{}", n - kShownNames);
    const auto max_chars = static_cast<std::size_t>((kColumn - 16.0) / (kEdgeFont * kMonoAdvance));
    return Fit("p=" + Fixed(outcome.probability(), 3) + (names.empty() ? "" : " " + names),
               max_chars);
  }

  void WriteLabel(double x, double y, const std::string& label) {
    const double w = TextWidth(label.size(), kEdgeFont, kMonoAdvance) + 8.0;
    out_ << R"(<rect class="label-bg" x=")" << Px(x - w / 2.0) << R"(" y=")" << Px(y - 11.0)
         << R"(" width=")" << Px(w) << R"(" height="15" rx="3"/><text class="edge-label" x=")"
         << Px(x) << R"(" y=")" << Px(y) << R"(" text-anchor="middle">)" << Escape(label)
         << "</text>";
  }

  void WriteEdges(std::uint32_t id) {
    const Placed& here = placed_.at(id);
    const v1::PolicyNode& node = *view_.Find(id);
    const double ux = CentreX(id);
    const double uy = TopY(id);
    int down = 0;  // outcomes one layer down: their arrows leave spread along the bottom
    for (const v1::Outcome& outcome : node.outcomes()) {
      const auto it = placed_.find(outcome.node());
      if (it != placed_.end() && it->second.depth == here.depth + 1) ++down;
    }
    const double spread = down > 1 ? std::min(24.0, 0.7 * kBoxW / (down - 1)) : 0.0;
    int k = 0;
    for (const v1::Outcome& outcome : node.outcomes()) {
      const auto it = placed_.find(outcome.node());
      if (it == placed_.end()) continue;
      const std::uint32_t to = outcome.node();
      const double vx = CentreX(to);
      const double vy = TopY(to);
      const double stroke = 1.0 + 2.0 * std::clamp(outcome.probability(), 0.0, 1.0);
      out_ << R"(<g class="edge" data-from=")" << id << R"(" data-to=")" << to << R"(" data-p=")"
           << Fixed(outcome.probability(), 6) << R"("><path d=")";
      double lx = 0.0;
      double ly = 0.0;
      if (it->second.depth == here.depth + 1) {
        // Down one layer: straight; the label sits just above the child, where
        // the arrows of a fan are about a column apart.
        const double x0 = ux + (k - (down - 1) / 2.0) * spread;
        const double y0 = uy + kBoxH;
        ++k;
        out_ << "M" << Px(x0) << "," << Px(y0) << " L" << Px(vx) << "," << Px(vy);
        const double t = (vy - 24.0 - y0) / (vy - y0);
        lx = x0 + t * (vx - x0);
        ly = y0 + t * (vy - y0) + 4.0;
      } else if (it->second.depth == here.depth && to != id) {
        // Same layer: an arc under the boxes, off their centres, where the
        // arrows down leave; the gap above holds the labels of the arrows in.
        const double side = vx > ux ? 1.0 : -1.0;
        const double x0 = ux + side * 0.3 * kBoxW;
        const double x1 = vx - side * 0.3 * kBoxW;
        const double y0 = uy + kBoxH;
        const double dip = 40.0;
        out_ << "M" << Px(x0) << "," << Px(y0) << " C" << Px(x0) << "," << Px(y0 + dip) << " "
             << Px(x1) << "," << Px(y0 + dip) << " " << Px(x1) << "," << Px(y0);
        lx = (x0 + x1) / 2.0;
        ly = y0 + 0.75 * dip + 4.0;
      } else {
        // Back to an earlier layer, or to itself: a curve out to the right.
        const double x0 = ux + kBoxW / 2.0;
        const double y0 = uy + kBoxH * (to == id ? 0.3 : 0.5);
        const double x1 = vx + kBoxW / 2.0;
        const double y1 = vy + kBoxH * (to == id ? 0.7 : 0.5);
        const double bulge = to == id ? 40.0 : 34.0 + 8.0 * (here.depth - it->second.depth);
        const double cx = std::max(x0, x1) + bulge;
        out_ << "M" << Px(x0) << "," << Px(y0) << " C" << Px(cx) << "," << Px(y0) << " " << Px(cx)
             << "," << Px(y1) << " " << Px(x1) << "," << Px(y1);
        lx = (x0 + 3.0 * cx + 3.0 * cx + x1) / 8.0;
        ly = (y0 + y1) / 2.0 + 4.0;
        if (to == id) {
          // Beside its small loop, not over the box.
          lx +=
              4.0 + (TextWidth(OutcomeLabel(outcome).size(), kEdgeFont, kMonoAdvance) + 8.0) / 2.0;
        }
      }
      out_ << R"(" stroke-width=")" << Fixed(stroke, 2) << R"x(" marker-end="url(#arrow)"/>)x";
      WriteLabel(lx, ly, OutcomeLabel(outcome));
      out_ << "</g>\n";
    }
  }

  /// The node's displacement (PolicyView::Displacement), with its own text
  /// for a node that carries no vertices.
  std::string Displacement(const v1::PolicyNode& node) const {
    if (node.vertices().empty()) return "moved ? (no vertices)";
    return view_.Displacement(node);
  }

  void WriteText(double x, double y, const std::string& text, const char* extra = "") {
    out_ << R"(<text class="mono" x=")" << Px(x) << R"(" y=")" << Px(y) << '"' << extra << '>'
         << Escape(text) << "</text>\n";
  }

  void WriteNode(std::uint32_t id) {
    const Placed& here = placed_.at(id);
    const v1::PolicyNode& node = *view_.Find(id);
    const double x0 = CentreX(id) - kBoxW / 2.0;
    const double y0 = TopY(id);
    const double pad = 10.0;
    const auto chars = static_cast<std::size_t>((kBoxW - 2.0 * pad) / (kNodeFont * kMonoAdvance));
    out_ << R"(<g class="node" data-id=")" << id << R"(" data-kind=")" << Kind(node) << R"(">)"
         << '\n';
    out_ << R"(<rect class="box )" << Kind(node) << R"(" x=")" << Px(x0) << R"(" y=")" << Px(y0)
         << R"(" width=")" << Px(kBoxW) << R"(" height=")" << Px(kBoxH) << R"(" rx="10" ry="10"/>)"
         << '\n';
    out_ << R"(<text class="mono head" x=")" << Px(x0 + pad) << R"(" y=")" << Px(y0 + 20.0)
         << R"(">node )" << id << "</text>\n";
    const char* marker = node.goal()       ? "GOAL"
                         : node.dead_end() ? "DEAD END"
                         : node.frontier() ? "FRONTIER"
                                           : "";
    if (*marker != '\0') {
      out_ << R"(<text class="mono head marker )" << Kind(node) << R"(" x=")"
           << Px(x0 + kBoxW - pad) << R"(" y=")" << Px(y0 + 20.0) << R"(" text-anchor="end">)"
           << marker << "</text>\n";
    }
    WriteText(x0 + pad, y0 + 39.0,
              node.action() >= 0 ? Format("action {}", node.action()) : std::string("no action"));
    WriteText(x0 + kBoxW - pad, y0 + 39.0, "value " + Fixed(node.value(), 3),
              R"( text-anchor="end")");
    double row = y0 + 57.0;
    if (node.action() >= 0) {
      const v1::Vec3& f = node.force();
      WriteText(
          x0 + pad, row,
          Fit(Format("F ({}, {}, {})", Fixed(f.x(), 3), Fixed(f.y(), 3), Fixed(f.z(), 3)), chars));
      row += 18.0;
    }
    WriteText(x0 + pad, row, Fit(Displacement(node), chars));
    WriteBelief(node, x0 + pad, y0 + kBoxH - pad - kBarH, kBoxW - 2.0 * pad);
    out_ << "</g>\n";
    if (here.cut > 0 || !here.missing.empty()) WriteBelow(id, here, x0 + kBoxW / 2.0, y0 + kBoxH);
  }

  void WriteBelief(const v1::PolicyNode& node, double x, double y, double width) {
    double total = 0.0;
    for (double b : node.belief()) total += std::max(0.0, b);
    out_ << R"(<g class="belief">)";
    if (total > 0.0) {
      double at = x;
      for (int c = 0; c < node.belief_size(); ++c) {
        const double b = std::max(0.0, node.belief(c));
        if (b <= 0.0) continue;
        const double w = width * b / total;
        out_ << R"(<rect x=")" << Px(at) << R"(" y=")" << Px(y) << R"(" width=")" << Fixed(w, 2)
             << R"(" height=")" << Px(kBarH) << R"(" fill=")"
             << kPalette[static_cast<std::size_t>(c) % kPalette.size()] << R"("><title>)"
             << Escape(view_.CandidateName(static_cast<std::uint32_t>(c))) << ' ' << Fixed(b, 3)
             << "</title></rect>";
        at += w;
      }
    }
    out_ << R"(<rect x=")" << Px(x) << R"(" y=")" << Px(y) << R"(" width=")" << Px(width)
         << R"(" height=")" << Px(kBarH) << R"(" fill="none" stroke="#666666" stroke-width="0.8"/>)"
         << "</g>\n";
  }

  /// The ellipsis under a node whose outcomes are cut by the depth limit, and
  /// a red note for outcomes to nodes that the policy lacks.
  void WriteBelow(std::uint32_t id, const Placed& here, double x, double y) {
    double text_y = y + 40.0;
    if (here.cut > 0) {
      out_ << R"(<g class="cut" data-id=")" << id << R"("><line x1=")" << Px(x) << R"(" y1=")"
           << Px(y) << R"(" x2=")" << Px(x) << R"(" y2=")" << Px(y + 24.0) << R"("/><text x=")"
           << Px(x) << R"(" y=")" << Px(text_y) << R"(" text-anchor="middle">... )" << here.cut
           << " outcome" << (here.cut == 1 ? "" : "s") << " below depth " << max_depth_
           << "</text></g>\n";
      text_y += 16.0;
    }
    if (!here.missing.empty()) {
      std::string ids;
      for (std::uint32_t m : here.missing) ids += (ids.empty() ? "" : ", ") + std::to_string(m);
      out_ << R"(<g class="missing" data-id=")" << id << R"("><text x=")" << Px(x) << R"(" y=")"
           << Px(text_y) << R"(" text-anchor="middle">)"
           << Escape(Fit("outcome to missing node " + ids, 40)) << "</text></g>\n";
    }
  }

  const v1::PlanResponse& response_;
  PolicyView view_;
  int max_depth_;
  int candidates_ = 0;
  std::unordered_map<std::uint32_t, Placed> placed_;
  std::vector<std::uint32_t> order_;  // BFS order of the drawn nodes
  int layers_ = 0;
  int columns_ = 0;
  bool below_last_layer_ = false;  // something is drawn under the last layer
  bool back_edges_ = false;        // some arrow bulges right of its boxes
  double graph_top_ = 0.0;
  double graph_left_ = 0.0;
  std::ostringstream out_;
};

}  // namespace

std::string RenderPolicySvg(const v1::PlanResponse& response, const v1::PlanRequest* request,
                            const RenderOptions& options) {
  return SvgRenderer(response, request, options).Render();
}

}  // namespace gkplan::client
