// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/render.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "robot_bridge/executive/svg.h"

extern char** environ;

namespace gkplan::executive {
namespace {

constexpr double kWidth = 640.0;   // [px]
constexpr double kHeight = 400.0;  // [px]
constexpr double kMargin = 50.0;   // [px]

std::ostringstream Svg() { return SvgDocument(kWidth, kHeight); }

}  // namespace

std::string RenderBeliefSvg(const EpisodeResult& r) {
  std::ostringstream out = Svg();
  // Column 0: the prior of the first plan; column k: the belief after step k - 1.
  std::vector<BeliefEntries> columns;
  if (!r.plans.empty()) columns.push_back(r.plans.front().belief);
  for (const StepRecord& s : r.steps) columns.push_back(s.belief);
  const std::size_t n = columns.empty() ? 0 : columns.front().size();
  const double plot_w = kWidth - 2 * kMargin - 120.0;
  const double plot_h = kHeight - 2 * kMargin;
  const double dx = columns.size() > 1 ? plot_w / static_cast<double>(columns.size() - 1) : 0.0;
  auto px = [&](std::size_t k) { return kMargin + dx * static_cast<double>(k); };
  auto py = [&](double p) { return kMargin + plot_h * (1.0 - p); };
  out << "<text x=\"" << kMargin << "\" y=\"24\" font-size=\"14\">belief per candidate over the steps ("
      << SvgEscape(r.success ? "success" : "stopped") << ", " << r.actions << " actions, " << r.replans
      << " replans)</text>\n";
  out << "<g class=\"axes\" stroke=\"black\"><line x1=\"" << kMargin << "\" y1=\"" << py(0) << "\" x2=\""
      << kMargin + plot_w << "\" y2=\"" << py(0) << "\"/><line x1=\"" << kMargin << "\" y1=\"" << py(0)
      << "\" x2=\"" << kMargin << "\" y2=\"" << py(1) << "\"/></g>\n";
  for (double p : {0.0, 0.5, 1.0}) {
    out << "<text x=\"" << kMargin - 8 << "\" y=\"" << py(p) + 4 << "\" text-anchor=\"end\">" << p << "</text>\n";
  }
  out << "<text x=\"" << kMargin + plot_w / 2 << "\" y=\"" << kHeight - 12 << "\" text-anchor=\"middle\">step</text>\n";
  // Step numbers under the axis: column k is after step k (0 = the prior),
  // at most about ten of them.
  const std::size_t stride = std::max<std::size_t>(1, (columns.size() + 9) / 10);
  for (std::size_t k = 0; k < columns.size(); k += stride) {
    out << "<text class=\"step-tick\" data-step=\"" << k << "\" x=\"" << px(k) << "\" y=\"" << py(0) + 16
        << "\" text-anchor=\"middle\">" << k << "</text>\n";
  }
  for (const StepRecord& s : r.steps) {
    if (!s.replanned) continue;
    out << "<line class=\"replan\" data-step=\"" << s.index << "\" x1=\"" << px(s.index + 1) << "\" y1=\"" << py(0)
        << "\" x2=\"" << px(s.index + 1) << "\" y2=\"" << py(1)
        << "\" stroke=\"#999\" stroke-dasharray=\"4,3\"/>\n";
  }
  for (std::size_t i = 0; i < n; ++i) {
    const char* colour = kSvgColours[i % kSvgColours.size()];
    out << "<polyline class=\"belief\" data-candidate=\"" << SvgEscape(columns.front()[i].first)
        << "\" fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"2\" points=\"";
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const double p = i < columns[k].size() ? columns[k][i].second : 0.0;
      out << px(k) << "," << py(p) << (k + 1 < columns.size() ? " " : "");
    }
    out << "\"/>\n";
    const double ly = kMargin + 18.0 * static_cast<double>(i);
    out << "<rect x=\"" << kWidth - kMargin - 110 << "\" y=\"" << ly - 9 << "\" width=\"10\" height=\"10\" fill=\""
        << colour << "\"/><text class=\"legend-name\" x=\"" << kWidth - kMargin - 95 << "\" y=\"" << ly << "\">"
        << SvgEscape(columns.front()[i].first) << "</text>\n";
  }
  out << "</svg>\n";
  return out.str();
}

std::optional<AxisLine> FirstAxis(const Mechanism& mechanism, const std::vector<Vertex>& vertices,
                                  const std::set<std::string>& skip) {
  for (const Edge& e : mechanism.edges) {
    if (skip.count(e.id) > 0) continue;
    for (const EdgeMode& mode : e.modes) {
      if (mode.joint.type == JointType::kRigid) continue;
      const auto from = std::find_if(vertices.begin(), vertices.end(), [&](const Vertex& v) { return v.id == e.from; });
      if (from == vertices.end()) return std::nullopt;
      AxisLine a;
      a.revolute = mode.joint.type == JointType::kRevolute;
      a.axis_W = (from->pose.linear() * mode.joint.axis).normalized();
      a.point_W = from->pose * mode.joint.point;
      a.label = mechanism.name;
      return a;
    }
  }
  return std::nullopt;
}

std::vector<std::optional<AxisLine>> BelievedAxes(const EpisodeResult& result, const Problem& problem) {
  std::vector<std::optional<AxisLine>> axes;
  for (const PlanRecord& plan : result.plans) {
    std::optional<AxisLine> axis;
    for (const Mechanism& c : problem.candidates) {
      if (c.name == plan.believed) {
        axis = FirstAxis(c, problem.vertices);
        break;
      }
    }
    axes.push_back(axis);
  }
  return axes;
}

std::string RenderPathSvg(const EpisodeResult& r, const std::optional<AxisLine>& true_axis,
                          const std::vector<std::optional<AxisLine>>& believed_axes) {
  // Seen from above: W y to the right, W x up the page.
  std::vector<Eigen::Vector2d> path{{r.grasp_start_W.y(), r.grasp_start_W.x()}};
  for (const StepRecord& s : r.steps) path.emplace_back(s.grasp_W.y(), s.grasp_W.x());
  Eigen::Vector2d lo = path.front();
  Eigen::Vector2d hi = path.front();
  auto grow = [&](const Eigen::Vector2d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const auto& p : path) grow(p);
  auto axis_points = [&](const std::optional<AxisLine>& a) {
    if (a && a->revolute) grow({a->point_W.y(), a->point_W.x()});
  };
  axis_points(true_axis);
  for (const auto& a : believed_axes) axis_points(a);
  const double pad = 0.05;  // [m]
  lo -= Eigen::Vector2d(pad, pad);
  hi += Eigen::Vector2d(pad, pad);
  const double plot = kHeight - 2 * kMargin;
  const double scale = plot / std::max(hi.x() - lo.x(), hi.y() - lo.y());  // [px/m]
  auto px = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(kMargin + (p.x() - lo.x()) * scale, kHeight - kMargin - (p.y() - lo.y()) * scale);
  };

  std::ostringstream out = Svg();
  out << "<text x=\"" << kMargin << "\" y=\"24\" font-size=\"14\">grasp path from above (W y right, W x up), "
      << std::setprecision(0) << scale / 10.0 << std::setprecision(2) << " px/cm</text>\n";
  auto draw_axis = [&](const AxisLine& a, const char* kind, int plan, const char* colour, const char* dash) {
    out << "<g class=\"axis\" data-kind=\"" << kind << "\" data-plan=\"" << plan << "\" stroke=\"" << colour
        << "\" fill=\"none\" stroke-width=\"2\"" << dash << ">";
    const Eigen::Vector2d d(a.axis_W.y(), a.axis_W.x());
    if (!a.revolute) {
      const Eigen::Vector2d p0 = px(path.front());
      const Eigen::Vector2d p1 = px(path.front() + 0.1 * d);
      out << "<line x1=\"" << p0.x() << "\" y1=\"" << p0.y() << "\" x2=\"" << p1.x() << "\" y2=\"" << p1.y() << "\"/>";
    } else if (d.norm() < 0.3) {
      // A vertical hinge is a point from above.
      const Eigen::Vector2d c = px({a.point_W.y(), a.point_W.x()});
      out << "<circle cx=\"" << c.x() << "\" cy=\"" << c.y() << "\" r=\"6\"/>";
    } else {
      const Eigen::Vector2d c(a.point_W.y(), a.point_W.x());
      const Eigen::Vector2d u = d.normalized();
      const double span = std::max(hi.x() - lo.x(), hi.y() - lo.y());
      const Eigen::Vector2d p0 = px(c - span * u);
      const Eigen::Vector2d p1 = px(c + span * u);
      out << "<line x1=\"" << p0.x() << "\" y1=\"" << p0.y() << "\" x2=\"" << p1.x() << "\" y2=\"" << p1.y() << "\"/>";
    }
    out << "<title>" << SvgEscape(a.label) << "</title></g>\n";
  };
  if (true_axis) draw_axis(*true_axis, "true", -1, "#2ca02c", "");
  for (std::size_t k = 0; k < believed_axes.size(); ++k) {
    if (believed_axes[k]) {
      draw_axis(*believed_axes[k], "believed", static_cast<int>(k), kSvgColours[(k + 1) % kSvgColours.size()],
                " stroke-dasharray=\"5,3\"");
    }
  }
  out << "<polyline class=\"path\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\" points=\"";
  for (std::size_t k = 0; k < path.size(); ++k) {
    const Eigen::Vector2d p = px(path[k]);
    out << p.x() << "," << p.y() << (k + 1 < path.size() ? " " : "");
  }
  out << "\"/>\n";
  for (std::size_t k = 1; k < path.size(); ++k) {
    const Eigen::Vector2d p = px(path[k]);
    const bool replanned = r.steps[k - 1].replanned;
    out << "<circle class=\"step\" data-step=\"" << k - 1 << "\" cx=\"" << p.x() << "\" cy=\"" << p.y()
        << "\" r=\"3\" fill=\"" << (replanned ? "#d62728" : "black") << "\"/>\n";
  }
  out << "<text x=\"" << kWidth - kMargin << "\" y=\"" << kHeight - 12
      << "\" text-anchor=\"end\">green: true axis; dashed: believed at each plan; red dots: replans</text>\n";
  out << "</svg>\n";
  return out.str();
}

void WriteSvgAndPng(const std::string& svg, const std::string& svg_path, const std::string& png_path) {
  {
    std::ofstream file(svg_path, std::ios::binary | std::ios::trunc);
    file << svg;
    if (!file.good()) throw std::runtime_error(svg_path + ": cannot be written");
  }
  std::vector<std::string> args{"rsvg-convert", "-f", "png", "-o", png_path, svg_path};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // rsvg-convert's complaint goes into the exception, not onto our stderr.
  const std::string err_path = png_path + ".rsvg-stderr";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, "rsvg-convert", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    throw std::runtime_error(png_path + ": cannot run rsvg-convert (" + std::strerror(spawned) +
                             "; install the Debian package librsvg2-bin)");
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error(png_path + ": waiting for rsvg-convert: " + std::strerror(errno));
  }
  std::string complaint;
  {
    std::ifstream err(err_path);
    std::getline(err, complaint);
  }
  std::remove(err_path.c_str());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error(png_path + ": rsvg-convert failed: " + complaint);
  }
}

}  // namespace gkplan::executive
