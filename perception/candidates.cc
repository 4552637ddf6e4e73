// SPDX-License-Identifier: Apache-2.0
#include "perception/candidates.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <boost/pending/disjoint_sets.hpp>
#include <cmath>
#include <limits>
#include <iterator>
#include <optional>
#include <queue>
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

/// The rigid links that make each side of a cut one body. The vertex graph
/// (`pairs`) is connected as a whole, but a side of a cut need not be: two
/// markers far apart on a tall door (farther than the radius) may each hang
/// on the frame by their own cut edge, and a door split so is two bodies, of
/// which the push moves only the grasped one. For each side, its parts
/// joined by `pairs` edges within it (the fixed vertices, one body anyway,
/// count as joined) are linked by their shortest pairs (Kruskal over the
/// side's pairs by distance), as the whole graph's minimum spanning tree
/// joins far groups. Empty when each side is one part already.
std::vector<NeighbourPair> SideLinks(const std::vector<Eigen::Vector3d>& positions,
                                     const std::vector<NeighbourPair>& pairs, const std::vector<bool>& moving,
                                     const std::vector<bool>& fixed) {
  const std::size_t n = positions.size();
  boost::disjoint_sets_with_storage<> parts(n);
  int first_fixed = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (!fixed[i] || moving[i]) continue;
    if (first_fixed < 0) {
      first_fixed = static_cast<int>(i);
    } else {
      parts.union_set(first_fixed, static_cast<int>(i));
    }
  }
  for (const NeighbourPair& p : pairs) {
    if (moving[p.i] == moving[p.j]) parts.union_set(p.i, p.j);
  }
  std::vector<NeighbourPair> side_pairs;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if (moving[i] != moving[j]) continue;
      side_pairs.push_back({static_cast<int>(i), static_cast<int>(j), (positions[i] - positions[j]).norm()});
    }
  }
  std::stable_sort(side_pairs.begin(), side_pairs.end(),
                   [](const NeighbourPair& a, const NeighbourPair& b) { return a.distance < b.distance; });
  std::vector<NeighbourPair> links;
  for (const NeighbourPair& p : side_pairs) {
    if (parts.find_set(p.i) == parts.find_set(p.j)) continue;
    parts.union_set(p.i, p.j);
    links.push_back(p);
  }
  return links;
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

/// A depth pixel standing on the grasped panel: its point and pixel.
struct HandlePixel {
  Eigen::Vector3d p;  ///< p_C [m]
  int u = 0, v = 0;   ///< [px]
};

/// The q-quantile (0..1) of `values` (copied, partially sorted).
double Quantile(std::vector<double> values, double q) {
  const auto k = static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

int GraspedRectangle(const std::vector<Rectangle>& rects, const Eigen::Vector3d& grasp,
                     const CandidateOptions& options) {
  int grasped = -1;
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rects.size(); ++i) {
    const double height = (grasp - rects[i].center).dot(rects[i].normal);
    if (Over(rects[i], grasp, options) && height < lowest) {
      lowest = height;
      grasped = static_cast<int>(i);
    }
  }
  return grasped;
}

std::optional<Lever> DetectLever(const cv::Mat& depth, const Intrinsics& K, const std::vector<Rectangle>& rects,
                                 const Eigen::Vector3d& grasp, const Eigen::Vector3d& down_C,
                                 const LatchOptions& latch, const CandidateOptions& options) {
  if (!latch.enabled) return std::nullopt;
  if (depth.type() != CV_16UC1 || depth.cols != K.width || depth.rows != K.height) {
    throw InvalidArgument("depth: " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
                          " (type " + std::to_string(depth.type()) + "): expected 16UC1 of " +
                          std::to_string(K.width) + "x" + std::to_string(K.height));
  }
  const int r = GraspedRectangle(rects, grasp, options);
  if (r < 0 || !(grasp.z() > 0.0)) return std::nullopt;
  const Rectangle& rect = rects[static_cast<std::size_t>(r)];
  const Eigen::Vector3d& n = rect.normal;

  // The window of the image that can hold a handle point within the search
  // radius: a handle stands up to grasp_standoff nearer the camera than the grasp.
  const Eigen::Vector2d g = K.Project(grasp);
  const double nearest_z = std::max(0.05, grasp.z() - options.grasp_standoff);
  const double reach = latch.search_radius * std::max(K.fx, K.fy) / nearest_z;
  const int u0 = std::max(0, static_cast<int>(std::floor(g.x() - reach)));
  const int u1 = std::min(depth.cols - 1, static_cast<int>(std::ceil(g.x() + reach)));
  const int v0 = std::max(0, static_cast<int>(std::floor(g.y() - reach)));
  const int v1 = std::min(depth.rows - 1, static_cast<int>(std::ceil(g.y() + reach)));
  if (u0 > u1 || v0 > v1) return std::nullopt;

  // Pixels standing in front of the panel near the grasp.
  const int w = u1 - u0 + 1;
  std::vector<int> index(static_cast<std::size_t>(w * (v1 - v0 + 1)), -1);
  std::vector<HandlePixel> pixels;
  int nearest = -1;
  double nearest_distance = std::numeric_limits<double>::infinity();
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const uint16_t d = depth.at<uint16_t>(v, u);
      if (d == 0) continue;
      const Eigen::Vector3d p = K.Unproject(u, v, d * K.depth_scale);
      const double height = (p - rect.center).dot(n);
      if (height < latch.min_height || height > options.grasp_standoff) continue;
      const Eigen::Vector3d off = p - grasp;
      if ((off - off.dot(n) * n).norm() > latch.search_radius) continue;
      index[static_cast<std::size_t>((v - v0) * w + (u - u0))] = static_cast<int>(pixels.size());
      if (off.norm() < nearest_distance) {
        nearest_distance = off.norm();
        nearest = static_cast<int>(pixels.size());
      }
      pixels.push_back({p, u, v});
    }
  }
  if (nearest < 0 || nearest_distance > latch.grasp_gap) return std::nullopt;

  // The handle: the 8-connected blob of those pixels around the one nearest
  // the grasp; neighbours more than 2 cm apart in space (a depth step) split.
  constexpr double kStep = 0.02;  // [m]
  std::vector<char> in_blob(pixels.size(), 0);
  std::vector<int> blob;
  std::queue<int> open;
  open.push(nearest);
  in_blob[static_cast<std::size_t>(nearest)] = 1;
  while (!open.empty()) {
    const int k = open.front();
    open.pop();
    blob.push_back(k);
    const HandlePixel& a = pixels[static_cast<std::size_t>(k)];
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const int uu = a.u + du, vv = a.v + dv;
        if ((du == 0 && dv == 0) || uu < u0 || uu > u1 || vv < v0 || vv > v1) continue;
        const int j = index[static_cast<std::size_t>((vv - v0) * w + (uu - u0))];
        if (j < 0 || in_blob[static_cast<std::size_t>(j)] ||
            (pixels[static_cast<std::size_t>(j)].p - a.p).norm() > kStep) {
          continue;
        }
        in_blob[static_cast<std::size_t>(j)] = 1;
        open.push(j);
      }
    }
  }
  if (static_cast<int>(blob.size()) < latch.min_pixels) return std::nullopt;

  // Its principal direction in the panel's plane, and its extent along and across it.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> q;
  for (int k : blob) {
    const Eigen::Vector3d off = pixels[static_cast<std::size_t>(k)].p - grasp;
    q.emplace_back(off.dot(rect.u), off.dot(rect.v));
    mean += q.back();
  }
  mean /= static_cast<double>(q.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector2d& x : q) cov += (x - mean) * (x - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d e1 = eig.eigenvectors().col(1), e2 = eig.eigenvectors().col(0);
  std::vector<double> along, across;
  for (const Eigen::Vector2d& x : q) {
    along.push_back(x.dot(e1));
    across.push_back(x.dot(e2));
  }
  // Quantiles, so that a few noisy pixels at the rim do not stretch it.
  const double s0 = Quantile(along, 0.01), s1 = Quantile(along, 0.99);
  const double width = Quantile(across, 0.99) - Quantile(across, 0.01);
  const double length = s1 - s0;
  // The grasp is the origin of q: its place along the handle is 0.
  const double to_start = -s0, to_end = s1;
  if (!(length > 0.0) || width > latch.max_width) return std::nullopt;
  if (std::min(to_start, to_end) > latch.end_fraction * length) return std::nullopt;  // grasped in the middle
  const double reach_to_pivot = std::max(to_start, to_end);
  if (reach_to_pivot < latch.min_length) return std::nullopt;

  const Eigen::Vector3d dir = (e1.x() * rect.u + e1.y() * rect.v).normalized() * (to_end > to_start ? 1.0 : -1.0);
  Lever lever;
  lever.pivot = grasp + reach_to_pivot * dir;
  lever.length = reach_to_pivot;
  lever.width = width;
  lever.rectangle = r;
  lever.pixels = static_cast<int>(blob.size());
  // Pushed down: a positive turn moves the grasped end (pivot − reach·dir)
  // along down's part across the lever in the panel's plane.
  const Eigen::Vector3d across_dir = n.cross(dir).normalized();
  double push = down_C.dot(across_dir);
  if (std::abs(push) < 0.5 * down_C.norm()) push = Eigen::Vector3d::UnitY().dot(across_dir);
  lever.axis = n;
  const Eigen::Vector3d tip_velocity = n.cross(grasp - lever.pivot);
  if (tip_velocity.dot(across_dir) * push < 0.0) lever.axis = -n;
  return lever;
}

void CheckLatchOptions(const LatchOptions& latch) {
  if (!(latch.lever_travel > 0.0 && latch.lever_travel <= M_PI)) {
    throw InvalidArgument("lever_travel: " + std::to_string(latch.lever_travel) + ": expected 0 < travel <= pi [rad]");
  }
  if (!(latch.release > 0.0 && latch.release <= latch.lever_travel)) {
    throw InvalidArgument("release: " + std::to_string(latch.release) + ": expected 0 < release <= lever_travel (" +
                          std::to_string(latch.lever_travel) + ") [rad]");
  }
}

void AddLatchedCandidates(CandidateSet& set, const Lever& lever, const LatchOptions& latch) {
  CheckLatchOptions(latch);
  auto pose_of = [&](const std::string& id) -> const Eigen::Isometry3d* {
    for (const Vertex& v : set.vertices) {
      if (v.id == id) return &v.pose;
    }
    return nullptr;
  };
  std::vector<Mechanism> candidates;
  std::vector<int> axis_of;
  for (std::size_t c = 0; c < set.candidates.size(); ++c) {
    const Mechanism& plain = set.candidates[c];
    Mechanism m = plain;
    m.name = "latched-" + plain.name;
    bool has_grasp = false;
    for (Edge& e : m.edges) {
      if (e.id != "e-grasp") continue;
      const Eigen::Isometry3d* X_CF = pose_of(e.from);
      if (X_CF == nullptr) break;
      const Eigen::Isometry3d X_FC = X_CF->inverse();
      Joint handle;
      handle.type = JointType::kRevolute;
      handle.axis = (X_FC.linear() * lever.axis).normalized();
      handle.point = X_FC * lever.pivot;
      handle.lower = 0.0;
      handle.upper = latch.lever_travel;
      e.id = "handle";
      e.modes = {Always(handle)};
      has_grasp = true;
    }
    if (has_grasp) {
      // The door's own joints: held by the latch until the lever is past `release`.
      const EdgeMode held{{Condition{"handle", -M_PI, latch.release}}, Joint{}};
      for (Edge& e : m.edges) {
        if (e.id == "handle") continue;
        const bool articulated = std::any_of(e.modes.begin(), e.modes.end(),
                                             [](const EdgeMode& mode) { return mode.joint.type != JointType::kRigid; });
        if (articulated) e.modes.insert(e.modes.begin(), held);
      }
      candidates.push_back(std::move(m));
      axis_of.push_back(c < set.axis_of.size() ? set.axis_of[c] : -1);
    }
    candidates.push_back(plain);
    axis_of.push_back(c < set.axis_of.size() ? set.axis_of[c] : -1);
  }
  set.candidates = std::move(candidates);
  set.axis_of = std::move(axis_of);
}

Mechanism LockedCandidate(const Mechanism& like) {
  Mechanism m;
  m.name = "locked";
  for (const Edge& e : like.edges) {
    Edge rigid;
    rigid.id = e.id;
    rigid.from = e.from;
    rigid.to = e.to;
    rigid.reference = e.reference;
    rigid.modes = {EdgeMode{}};
    m.edges.push_back(std::move(rigid));
  }
  return m;
}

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
  const int grasped = GraspedRectangle(rects, grasp, options);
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
  // Each side of each cut one body: rigid links, numbered on after the
  // graph's edges, before the grasp's.
  for (std::size_t c = 0; c < kept.size(); ++c) {
    std::vector<Edge>& edges = out.candidates[c].edges;
    std::size_t next = pairs.size();
    for (const NeighbourPair& p : SideLinks(positions, pairs, kept[c].moving, fixed)) {
      Edge e;
      e.id = "e" + std::to_string(next++);
      e.from = markers[p.i].id;
      e.to = markers[p.j].id;
      e.modes.push_back(Always(Joint{}));
      edges.insert(edges.end() - 1, std::move(e));
    }
  }
  return out;
}

}  // namespace gkplan::perception
