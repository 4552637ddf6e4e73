// SPDX-License-Identifier: Apache-2.0
#include "perception/candidates.h"

#include <algorithm>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <cmath>
#include <limits>
#include <iterator>
#include <set>

#include "core/gkgraph/neighbours.h"

namespace gkplan::perception {
namespace {

using Traits = boost::adjacency_list_traits<boost::vecS, boost::vecS, boost::directedS>;
using FlowGraph = boost::adjacency_list<
    boost::vecS, boost::vecS, boost::directedS,
    boost::property<boost::vertex_index_t, long,
                    boost::property<boost::vertex_color_t, boost::default_color_type,
                                    boost::property<boost::vertex_distance_t, long,
                                                    boost::property<boost::vertex_predecessor_t,
                                                                    Traits::edge_descriptor>>>>,
    boost::property<boost::edge_capacity_t, double,
                    boost::property<boost::edge_residual_capacity_t, double,
                                    boost::property<boost::edge_reverse_t, Traits::edge_descriptor>>>>;

double Weight(const Eigen::Vector3d& xi, const Eigen::Vector3d& xj, const Axis& axis, const CandidateOptions& o) {
  const double d = (xi - xj).norm();
  double kinematic = 0.0;
  if (axis.type == JointType::kPrismatic) {
    kinematic = d > 1e-9 ? std::abs((xi - xj).dot(axis.direction)) / d : 0.0;
  } else {
    auto lever = [&](const Eigen::Vector3d& x) {
      const Eigen::Vector3d r = x - axis.point;
      return Eigen::Vector3d(r - r.dot(axis.direction) * axis.direction);
    };
    const Eigen::Vector3d ri = lever(xi), rj = lever(xj);
    const double n = ri.norm() * rj.norm();
    kinematic = n > 1e-12 ? std::min(1.0, ri.cross(rj).norm() / n) : 0.0;
  }
  return std::exp(-(o.alpha * d + o.beta * kinematic));
}

/// Minimum s–t cut: true for the vertices that end on the sink (moving) side.
std::vector<bool> MinCut(int n, const std::vector<NeighbourPair>& pairs, const std::vector<double>& weight,
                         const std::vector<bool>& source, const std::vector<bool>& sink) {
  FlowGraph g(static_cast<std::size_t>(n + 2));
  const auto s = static_cast<Traits::vertex_descriptor>(n);
  const auto t = static_cast<Traits::vertex_descriptor>(n + 1);
  auto capacity = boost::get(boost::edge_capacity, g);
  auto reverse = boost::get(boost::edge_reverse, g);
  auto add = [&](Traits::vertex_descriptor a, Traits::vertex_descriptor b, double forward, double backward) {
    const auto e1 = boost::add_edge(a, b, g).first;
    const auto e2 = boost::add_edge(b, a, g).first;
    capacity[e1] = forward;
    capacity[e2] = backward;
    reverse[e1] = e2;
    reverse[e2] = e1;
  };
  // Terminal links outweigh every possible cut of real edges (each w ≤ 1).
  const double infinite = 1.0 + static_cast<double>(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    add(static_cast<Traits::vertex_descriptor>(pairs[k].i), static_cast<Traits::vertex_descriptor>(pairs[k].j),
        weight[k], weight[k]);
  }
  for (int i = 0; i < n; ++i) {
    if (source[i]) add(s, static_cast<Traits::vertex_descriptor>(i), infinite, 0.0);
    if (sink[i]) add(static_cast<Traits::vertex_descriptor>(i), t, infinite, 0.0);
  }
  boost::boykov_kolmogorov_max_flow(g, s, t);
  auto color = boost::get(boost::vertex_color, g);
  std::vector<bool> moving(static_cast<std::size_t>(n));
  // Black: reachable from the source in the residual graph, i.e. the source side.
  for (int i = 0; i < n; ++i) moving[i] = boost::get(color, static_cast<Traits::vertex_descriptor>(i)) != boost::black_color;
  return moving;
}

Joint JointIn(const Vertex& from, const Axis& axis) {
  Joint j;
  j.type = axis.type;
  const Eigen::Isometry3d X_VC = from.pose.inverse();
  j.axis = (X_VC.linear() * axis.direction).normalized();
  j.point = axis.type == JointType::kRevolute ? Eigen::Vector3d(X_VC * axis.point) : Eigen::Vector3d::Zero();
  j.lower = axis.lower;
  j.upper = axis.upper;
  return j;
}

EdgeMode Always(const Joint& joint) {
  EdgeMode m;
  m.joint = joint;
  return m;
}

/// Whether p lies over the rectangle: inside its outline (grown by margin)
/// and at most `standoff` [m] in front of it, as a handle on a panel does.
bool Over(const Rectangle& rect, const Eigen::Vector3d& p, const CandidateOptions& o) {
  const Eigen::Vector3d r = p - rect.center;
  const double height = r.dot(rect.normal);
  return std::abs(r.dot(rect.u)) <= rect.half_u + o.margin && std::abs(r.dot(rect.v)) <= rect.half_v + o.margin &&
         height > -o.plane_tolerance && height < o.grasp_standoff;
}

}  // namespace

std::vector<Axis> ProposeAxes(const Rectangle& rect, int index, const AxisOptions& options) {
  std::vector<Axis> axes;
  const auto corners = rect.Corners();
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d a = corners[k], b = corners[(k + 1) % 4];
    Axis axis;
    axis.type = JointType::kRevolute;
    axis.point = 0.5 * (a + b);
    axis.direction = (b - a).normalized();
    // Opening toward the camera: rotating the rectangle's centre about the
    // axis by a positive angle must move it along +normal.
    if (axis.direction.cross(rect.center - axis.point).dot(rect.normal) < 0.0) axis.direction = -axis.direction;
    axis.lower = 0.0;
    axis.upper = options.revolute_upper;
    axis.rectangle = index;
    axis.name = "rect" + std::to_string(index) + "-hinge-" + std::to_string(k);
    axes.push_back(axis);
  }
  Axis slide;
  slide.type = JointType::kPrismatic;
  slide.direction = rect.normal;
  slide.point = rect.center;
  slide.lower = 0.0;
  slide.upper = options.prismatic_travel;
  slide.rectangle = index;
  slide.name = "rect" + std::to_string(index) + "-slide";
  axes.push_back(slide);
  return axes;
}

CandidateSet BuildCandidates(const std::vector<Vertex>& markers, const std::vector<Rectangle>& rects,
                             const std::vector<Axis>& axes, const Eigen::Vector3d& grasp,
                             const CandidateOptions& options) {
  std::set<std::string> ids;
  for (std::size_t i = 0; i < markers.size(); ++i) {
    if (markers[i].id == "grasp" || !ids.insert(markers[i].id).second) {
      throw InvalidArgument("markers[" + std::to_string(i) + "].id: \"" + markers[i].id +
                            "\" repeats or is reserved, expected unique ids other than \"grasp\"");
    }
  }
  CandidateSet out;
  out.vertices = markers;
  const int n = static_cast<int>(markers.size());
  Vertex g;
  g.id = "grasp";
  g.pose = Eigen::Isometry3d::Identity();
  g.pose.translation() = grasp;
  if (n == 0) {
    out.vertices.push_back(g);
    return out;
  }

  int nearest = 0;
  for (int i = 1; i < n; ++i) {
    if ((markers[i].pose.translation() - grasp).norm() < (markers[nearest].pose.translation() - grasp).norm()) {
      nearest = i;
    }
  }
  out.vertices.push_back(g);

  std::vector<Eigen::Vector3d> positions;
  for (const Vertex& m : markers) positions.push_back(m.pose.translation());
  const std::vector<NeighbourPair> pairs = ConnectNeighbours(positions, options.radius);
  // A grasp over a panel says which panel the task moves: only its axes are
  // candidates then (otherwise a strip of frame beside the door proposes
  // hinges that swing the frame and the handle with it).
  // When it is over several (a door and the frame ring around it), the
  // frontmost one — the grasp's height above it is smallest — is the panel.
  int grasped = -1;
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rects.size(); ++i) {
    const double height = (grasp - rects[i].center).dot(rects[i].normal);
    if (Over(rects[i], grasp, options) && height < lowest) {
      lowest = height;
      grasped = static_cast<int>(i);
    }
  }
  struct Kept {
    std::vector<bool> moving;
    int attach;
    const Axis* axis;
  };
  std::vector<Kept> kept;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    const Axis& axis = axes[a];
    if (axis.rectangle < 0 || axis.rectangle >= static_cast<int>(rects.size())) continue;
    if (grasped >= 0 && axis.rectangle != grasped) continue;
    const Rectangle& rect = rects[static_cast<std::size_t>(axis.rectangle)];
    // Source: off the rectangle's plane (the fixed side); sink: on the
    // rectangle; the cut settles the rest (coplanar, outside the rectangle).
    std::vector<bool> source(n, false), sink(n, false);
    bool any_source = false, any_sink = false;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p = markers[i].pose.translation();
      source[i] = std::abs((p - rect.center).dot(rect.normal)) > options.plane_tolerance;
      sink[i] = rect.Contains(p, options.plane_tolerance, options.margin);
      any_source = any_source || source[i];
      any_sink = any_sink || sink[i];
    }
    if (!any_sink || !any_source) continue;
    std::vector<double> w;
    for (const NeighbourPair& p : pairs) w.push_back(Weight(markers[p.i].pose.translation(), markers[p.j].pose.translation(), axis, options));
    const std::vector<bool> moving = MinCut(n, pairs, w, source, sink);
    // The grasp joins its nearest marker (the paper) — but a grasp over the
    // panel (a handle stands a few cm proud of it) belongs to the panel even
    // when a frame marker happens to be nearer.
    int attach = nearest;
    if (Over(rect, grasp, options)) {
      attach = -1;
      for (int i = 0; i < n; ++i) {
        if (moving[i] && (attach < 0 || (markers[i].pose.translation() - grasp).norm() <
                                            (markers[attach].pose.translation() - grasp).norm())) {
          attach = i;
        }
      }
    }
    if (attach < 0 || !moving[attach]) continue;  // the grasp would hang on the fixed side

    bool duplicate = false;
    for (const Kept& k : kept) {
      if (k.moving != moving || k.attach != attach || k.axis->type != axis.type) continue;
      const double angle = std::acos(std::min(1.0, std::abs(k.axis->direction.dot(axis.direction))));
      const Eigen::Vector3d off = axis.point - k.axis->point;
      const double line = (off - off.dot(k.axis->direction) * k.axis->direction).norm();
      if (angle < options.duplicate_angle && (axis.type == JointType::kPrismatic || line < 0.02)) duplicate = true;
    }
    if (duplicate) continue;
    kept.push_back({moving, attach, &axis});

    Mechanism m;
    m.name = axis.name;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      Edge e;
      e.id = "e" + std::to_string(k);
      int from = pairs[k].i, to = pairs[k].j;
      Joint joint;  // rigid
      if (moving[from] != moving[to]) {
        if (moving[from]) std::swap(from, to);
        joint = JointIn(markers[from], axis);
      }
      e.from = markers[from].id;
      e.to = markers[to].id;
      e.modes.push_back(Always(joint));
      m.edges.push_back(std::move(e));
    }
    Edge ge;
    ge.id = "e-grasp";
    ge.from = markers[attach].id;
    ge.to = g.id;
    ge.modes.push_back(Always(Joint{}));
    m.edges.push_back(std::move(ge));
    out.candidates.push_back(std::move(m));
    out.axis_of.push_back(static_cast<int>(a));
  }
  // Fixed: on the fixed side of every candidate, so that no candidate moves a
  // vertex the planner holds still. When no vertex is, the first candidate's
  // fixed side wins and the candidates that would move it go: the planner
  // needs one fixed body shared by all of them.
  auto fixed_in_all = [&]() {
    std::vector<bool> f(static_cast<std::size_t>(n), !kept.empty());
    for (const Kept& k : kept) {
      for (int i = 0; i < n; ++i) f[i] = f[i] && !k.moving[i];
    }
    return f;
  };
  std::vector<bool> fixed = fixed_in_all();
  if (!kept.empty() && std::find(fixed.begin(), fixed.end(), true) == fixed.end()) {
    const std::vector<bool> anchor = kept.front().moving;
    std::vector<Kept> keep;
    std::vector<Mechanism> mechanisms;
    std::vector<int> axis_of;
    for (std::size_t c = 0; c < kept.size(); ++c) {
      bool moves_anchor = false;
      for (int i = 0; i < n; ++i) moves_anchor = moves_anchor || (!anchor[i] && kept[c].moving[i]);
      if (moves_anchor) continue;
      keep.push_back(kept[c]);
      mechanisms.push_back(std::move(out.candidates[c]));
      axis_of.push_back(out.axis_of[c]);
    }
    kept = std::move(keep);
    out.candidates = std::move(mechanisms);
    out.axis_of = std::move(axis_of);
    fixed = fixed_in_all();
  }
  for (int i = 0; i < n; ++i) out.vertices[static_cast<std::size_t>(i)].fixed = fixed[i];
  return out;
}

}  // namespace gkplan::perception
