// SPDX-License-Identifier: Apache-2.0
// The bundled objects (core/scenarios/scenarios.h).
//
// World frame W: z up, the object's front faces +x, the robot stands at +x
// looking toward -x, so "left" as the robot sees it is -y. Every fixed front
// face (carcass, door casing) lies in the plane x = 0; a door or drawer front
// is a panel in front of it whose outer face is at x = thickness. Lengths in
// metres, angles in radians.
//
// Candidates are built the way perception would build them (docs/design.md §7):
// rigid edges inside each body, the candidate's joint on every frame–door
// pair of markers within 0.5 m, the grasp vertex attached to its nearest door
// marker. Every edge carries an explicit reference (the relative pose in the
// scenario's start state), so joint coordinates, limits and the latch
// condition stay absolute when a caller replans from a later snapshot.
#include "core/scenarios/scenarios.h"

#include "core/gkgraph/neighbours.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>

#include "core/util/format.h"

namespace gkplan {
namespace {

constexpr double kNeighbourRadius = 0.5;   // [m] the paper's vertex connection radius
constexpr double kRevoluteUpper = 1.75;    // [rad] default opening range of a hinge
constexpr double kPrismaticUpper = 0.5;    // [m] default travel of a slide
constexpr double kMinTag = 0.05;           // [m] edge of the smallest tag
constexpr double kMaxTag = 0.08;           // [m] edge of the largest tag
constexpr double kTagGap = 0.01;           // [m] clearance between tags and panel borders
constexpr double kDoorEdgeStrip = 0.04;    // [m] door border kept free of tags (rectangle fitting needs it)
constexpr int kMaxPlacementTries = 10000;  // rejection sampling; the regions are far from full

/// An axis-aligned rectangle in a plane x = const: y in [y0, y1], z in [z0, z1] [m].
struct Rect {
  double y0 = 0.0, y1 = 0.0, z0 = 0.0, z1 = 0.0;
  double width() const { return y1 - y0; }
  double height() const { return z1 - z0; }
  Rect Grown(double d) const { return {y0 - d, y1 + d, z0 - d, z1 + d}; }
  bool Overlaps(const Rect& o) const { return y0 < o.y1 && o.y0 < y1 && z0 < o.z1 && o.z0 < z1; }
  bool Contains(const Rect& o) const { return o.y0 >= y0 && o.y1 <= y1 && o.z0 >= z0 && o.z1 <= z1; }
};

Rect SquareAt(double y, double z, double size) { return {y - size / 2, y + size / 2, z - size / 2, z + size / 2}; }

/// Uniform in [0, 1) from the top 53 bits, so the scenarios are the same with
/// every standard library (std::uniform_real_distribution is not portable).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double Uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * Uniform01(rng); }

/// R_WV of a vertex on a front face: +z along the outward normal (+x in W),
/// +x along W +y, +y along W +z.
Eigen::Matrix3d FrontFacing() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(1) = Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  return R;
}

Eigen::Isometry3d FrontPose(const Eigen::Vector3d& p_W) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = FrontFacing();
  X.translation() = p_W;
  return X;
}

/// A joint with its axis and point in W, before it is expressed in an edge's
/// `from` frame.
struct WorldJoint {
  JointType type = JointType::kRigid;
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitX();
  Eigen::Vector3d point_W = Eigen::Vector3d::Zero();
  double lower = 0.0;
  double upper = 0.0;
};

struct WorldMode {
  std::vector<Condition> when;
  WorldJoint joint;
};

Joint ToFromFrame(const Eigen::Isometry3d& X_WF, const WorldJoint& j) {
  Joint out;
  out.type = j.type;
  out.lower = j.lower;
  out.upper = j.upper;
  if (j.type == JointType::kRigid) return out;
  out.axis = (X_WF.linear().transpose() * j.axis_W).normalized();
  if (j.type == JointType::kRevolute) out.point = X_WF.inverse() * j.point_W;
  return out;
}

/// The five axes perception proposes for a rectangle (docs/design.md §7), opening
/// toward the robot: a hinge along each side with axis r × n_out (r from the
/// axis to the centre), and a slide along the outward normal +x.
struct RectangleAxes {
  WorldJoint left, right, top, bottom, slide;
};

RectangleAxes AxesOf(const Rect& r, double x_face, double slide_upper) {
  const Eigen::Vector3d n_out = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d centre(x_face, (r.y0 + r.y1) / 2, (r.z0 + r.z1) / 2);
  auto hinge = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    WorldJoint j;
    j.type = JointType::kRevolute;
    j.point_W = a;
    const Eigen::Vector3d along = (b - a).normalized();
    // Lever from the axis to the centre: the centre minus its projection on the axis.
    const Eigen::Vector3d lever = (centre - a) - (centre - a).dot(along) * along;
    j.axis_W = lever.cross(n_out).normalized();
    j.lower = 0.0;
    j.upper = kRevoluteUpper;
    return j;
  };
  RectangleAxes axes;
  axes.left = hinge({x_face, r.y0, r.z0}, {x_face, r.y0, r.z1});
  axes.right = hinge({x_face, r.y1, r.z0}, {x_face, r.y1, r.z1});
  axes.top = hinge({x_face, r.y0, r.z1}, {x_face, r.y1, r.z1});
  axes.bottom = hinge({x_face, r.y0, r.z0}, {x_face, r.y1, r.z0});
  axes.slide.type = JointType::kPrismatic;
  axes.slide.axis_W = n_out;
  axes.slide.lower = 0.0;
  axes.slide.upper = slide_upper;
  return axes;
}

/// Which vertices form which body, and which vertex pairs carry edges. The
/// same topology serves every candidate of a scenario (perception's vertex
/// graph does not depend on the axis); only the joints differ.
struct Topology {
  std::vector<std::pair<int, int>> rigid;        ///< inside a body
  std::vector<std::pair<int, int>> articulated;  ///< frame -> door
  std::pair<int, int> grasp{-1, -1};             ///< door marker -> grasp; (-1, -1) = none
  std::string grasp_edge_id;                     ///< id of the grasp edge; empty = "<from>-<to>"
};

double Distance(const std::vector<Vertex>& v, int a, int b) {
  return (v[a].pose.translation() - v[b].pose.translation()).norm();
}

/// Rigid edges of one body: every pair within the neighbour radius, plus the
/// minimum spanning tree so a body whose markers lie far apart stays one body.
void AddBodyEdges(const std::vector<Vertex>& v, const std::vector<int>& body,
                  std::vector<std::pair<int, int>>& edges) {
  std::vector<Eigen::Vector3d> points;
  for (int k : body) points.push_back(v[k].pose.translation());
  for (const NeighbourPair& p : ConnectNeighbours(points, kNeighbourRadius)) {
    edges.emplace_back(body[p.i], body[p.j]);
  }
}

/// Frame–door pairs within the neighbour radius. At least `min_pairs` (the
/// nearest ones) are kept so that the door is always attached, and so that a
/// candidate can lock it with two disagreeing joints.
std::vector<std::pair<int, int>> FrameDoorPairs(const std::vector<Vertex>& v, const std::vector<int>& frame,
                                                const std::vector<int>& door, std::size_t min_pairs) {
  std::vector<std::pair<double, std::pair<int, int>>> all;
  for (int f : frame) {
    for (int d : door) all.push_back({Distance(v, f, d), {f, d}});
  }
  std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<int, int>> out;
  for (std::size_t k = 0; k < all.size(); ++k) {
    if (all[k].first <= kNeighbourRadius || k < min_pairs) out.push_back(all[k].second);
  }
  return out;
}

std::string EdgeId(const std::vector<Vertex>& v, int from, int to) { return v[from].id + "-" + v[to].id; }

Edge MakeEdge(const std::vector<Vertex>& v, int from, int to, std::string id, const std::vector<WorldMode>& modes) {
  Edge e;
  e.id = std::move(id);
  e.from = v[from].id;
  e.to = v[to].id;
  for (const WorldMode& m : modes) e.modes.push_back({m.when, ToFromFrame(v[from].pose, m.joint)});
  e.reference = v[from].pose.inverse() * v[to].pose;
  return e;
}

std::vector<WorldMode> Single(const WorldJoint& j) { return {WorldMode{{}, j}}; }

/// A candidate over `topology`: rigid bodies, `articulated(k)` on the k-th
/// frame–door edge and `grasp` on the grasp edge.
Mechanism MakeMechanism(std::string name, const std::vector<Vertex>& v, const Topology& topology,
                        const std::function<std::vector<WorldMode>(std::size_t)>& articulated,
                        const std::vector<WorldMode>& grasp) {
  Mechanism m;
  m.name = std::move(name);
  const std::vector<WorldMode> rigid = Single(WorldJoint{});
  for (const auto& [a, b] : topology.rigid) m.edges.push_back(MakeEdge(v, a, b, EdgeId(v, a, b), rigid));
  for (std::size_t k = 0; k < topology.articulated.size(); ++k) {
    const auto [a, b] = topology.articulated[k];
    m.edges.push_back(MakeEdge(v, a, b, EdgeId(v, a, b), articulated(k)));
  }
  if (topology.grasp.first >= 0) {
    const auto [a, b] = topology.grasp;
    m.edges.push_back(
        MakeEdge(v, a, b, topology.grasp_edge_id.empty() ? EdgeId(v, a, b) : topology.grasp_edge_id, grasp));
  }
  return m;
}

/// The white border the camera draws around a tag36h11's black square: one
/// cell, and the black square is 8 cells (robot_bridge/simworld/camera.cc
/// draws the family's total_width = 10 cells, width_at_border = 8).
constexpr double kTagBlackCells = 8.0;
constexpr double kTagBorderCells = 1.0;

/// A tag on a front face: centre (y, z) [m] and edge length of the black square [m].
struct PlacedTag {
  double y = 0.0, z = 0.0, size = 0.0;
  /// [m] the white border outside the black square.
  double border() const { return size * kTagBorderCells / kTagBlackCells; }
  /// The black square with its white border: what the tag covers of the face.
  Rect Footprint() const { return SquareAt(y, z, size + 2 * border()); }
};

/// Places `count` tags inside `region` (a face rectangle) by rejection
/// sampling: each tag's footprint (black square and white border) inside the
/// region, kTagGap clear of `keep_out`, and kTagGap clear of the footprints
/// of `same_face` (tags already on the face) and of each other, so that
/// every tag keeps its quiet zone for the detector.
std::vector<PlacedTag> PlaceTags(std::mt19937_64& rng, int count, const Rect& region, const std::vector<Rect>& keep_out,
                                 const std::vector<PlacedTag>& same_face = {}) {
  std::vector<PlacedTag> tags;
  for (int tries = 0; static_cast<int>(tags.size()) < count; ++tries) {
    if (tries >= kMaxPlacementTries) {
      // The regions are fixed by the builders below and leave ample room; this
      // is a bug in a builder, not bad input.
      throw std::logic_error("scenario: could not place the markers");
    }
    PlacedTag t;
    t.size = Uniform(rng, kMinTag, kMaxTag);
    const double half = t.size / 2 + t.border();
    t.y = Uniform(rng, region.y0 + half, region.y1 - half);
    t.z = Uniform(rng, region.z0 + half, region.z1 - half);
    const Rect footprint = t.Footprint();
    const Rect padded = footprint.Grown(kTagGap);
    bool ok = region.Contains(footprint);
    for (const Rect& k : keep_out) ok = ok && !padded.Overlaps(k);
    for (const PlacedTag& o : same_face) ok = ok && !padded.Overlaps(o.Footprint());
    for (const PlacedTag& o : tags) ok = ok && !padded.Overlaps(o.Footprint());
    if (ok) tags.push_back(t);
  }
  return tags;
}

SceneBox FaceBox(std::string name, const Rect& r, double x0, double x1, std::string attached_to) {
  SceneBox b;
  b.name = std::move(name);
  b.X_WB.translation() = Eigen::Vector3d((x0 + x1) / 2, (r.y0 + r.y1) / 2, (r.z0 + r.z1) / 2);
  b.size = Eigen::Vector3d(x1 - x0, r.width(), r.height());
  b.attached_to = std::move(attached_to);
  return b;
}

Problem BaseProblem(const std::string& goal_vertex, double displacement) {
  Problem p;
  p.goal.vertex = goal_vertex;
  p.goal.kind = Goal::Kind::kDisplacement;
  p.goal.displacement = displacement;
  p.actions.vertex = goal_vertex;
  p.actions.sphere_samples = 20;
  p.actions.step = 0.05;
  return p;
}

void SetUniformBelief(Problem& p) {
  p.belief.assign(p.candidates.size(), 1.0 / static_cast<double>(p.candidates.size()));
}

// ---------------------------------------------------------------------------
// drawer: the paper's Fig. 2.

Scenario MakeDrawer(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Scenario s;
  s.name = "drawer";
  s.description =
      "The paper's Fig. 2: a drawer pulled out 0.1 m from a cabinet, 8 vertices (v1-v6 on the cabinet, v7 and v8 "
      "on the drawer front, v7 the handle) and 10 edges (v4->v7 and v5->v8 prismatic). Candidates: the slide and "
      "the four hinges along the drawer front's sides. Open it 0.3 m at v7.";

  const Rect carcass{-0.35, 0.35, 0.54, 0.96};  // cabinet front face, x = 0
  const Rect front{-0.22, 0.22, 0.66, 0.84};    // drawer front
  constexpr double kOpen = 0.1;                  // [m] how far the drawer is out
  constexpr double kThickness = 0.02;            // [m] drawer front panel
  constexpr double kDepth = 0.45;                // [m] carcass depth
  const double x_front = kOpen + kThickness;

  // v1-v3 on the top rail, v4 and v5 on the stiles beside the drawer, v6 on the
  // bottom rail; the seed moves each within its strip.
  const Rect top_rail{carcass.y0, carcass.y1, front.z1, carcass.z1};
  const Rect bottom_rail{carcass.y0, carcass.y1, carcass.z0, front.z0};
  const Rect left_stile{carcass.y0, front.y0, carcass.z0, carcass.z1};
  const Rect right_stile{front.y1, carcass.y1, carcass.z0, carcass.z1};
  const Rect drawer_gap = front.Grown(kTagGap);
  auto third = [&](int k) {
    const double w = top_rail.width() / 3;
    return Rect{top_rail.y0 + k * w, top_rail.y0 + (k + 1) * w, top_rail.z0, top_rail.z1};
  };
  const std::array<Rect, 6> regions{third(0), third(1), third(2), left_stile, right_stile, bottom_rail};
  std::vector<PlacedTag> tags;
  for (const Rect& region : regions) {
    tags.push_back(PlaceTags(rng, 1, region.Grown(-kTagGap), {drawer_gap}, tags).front());
  }
  // v7 in the middle of the front above the handle bar, which runs along the
  // front's bottom border; v8 on the front's right part, inside its border.
  const double v7_size = Uniform(rng, kMinTag, kMaxTag);
  const Rect bar{-0.08, 0.08, front.z0 + 0.01, front.z0 + 0.03};
  const Rect inner = front.Grown(-kDoorEdgeStrip);
  const Rect v8_region{0.06, inner.y1, inner.z0, inner.z1};
  const PlacedTag v8 = PlaceTags(rng, 1, v8_region, {bar}, {PlacedTag{0.0, 0.75, v7_size}}).front();

  std::vector<Vertex> v;
  for (int k = 0; k < 6; ++k) {
    v.push_back({Format("v{}", k + 1), FrontPose({0.0, tags[k].y, tags[k].z}), true});
    s.markers.push_back({v.back().id, k + 1, tags[k].size});
  }
  v.push_back({"v7", FrontPose({x_front, 0.0, 0.75}), false});
  s.markers.push_back({"v7", 7, v7_size});
  v.push_back({"v8", FrontPose({x_front, v8.y, v8.z}), false});
  s.markers.push_back({"v8", 8, v8.size});

  // Fig. 2's edges: a rigid net over the cabinet, v7-v8 rigid, and the two
  // cabinet-to-drawer edges that carry the joint (indices are v<k> - 1).
  Topology topology;
  topology.rigid = {{0, 1}, {1, 2}, {0, 3}, {2, 4}, {3, 5}, {4, 5}, {1, 5}, {6, 7}};
  topology.articulated = {{3, 6}, {4, 7}};

  const RectangleAxes axes = AxesOf(front, x_front, kPrismaticUpper);
  WorldJoint slide = axes.slide;
  // Part-open: q = 0 is the start, so pushing it in by one step is allowed.
  slide.lower = -kOpen;
  slide.upper = 0.4;
  auto on_joint = [](const WorldJoint& j) {
    return [j](std::size_t) { return Single(j); };
  };
  s.problem = BaseProblem("v7", 0.3);
  s.problem.vertices = v;
  const std::vector<Vertex>& vv = s.problem.vertices;
  s.problem.candidates.push_back(MakeMechanism("slide", vv, topology, on_joint(slide), {}));
  s.problem.candidates.push_back(MakeMechanism("hinge-left", vv, topology, on_joint(axes.left), {}));
  s.problem.candidates.push_back(MakeMechanism("hinge-right", vv, topology, on_joint(axes.right), {}));
  s.problem.candidates.push_back(MakeMechanism("hinge-top", vv, topology, on_joint(axes.top), {}));
  s.problem.candidates.push_back(MakeMechanism("hinge-bottom", vv, topology, on_joint(axes.bottom), {}));
  SetUniformBelief(s.problem);
  s.truth = 0;

  s.boxes.push_back(FaceBox("wall", {-1.5, 1.5, 0.0, 2.5}, -kDepth - 0.1, -kDepth, ""));
  s.boxes.push_back(FaceBox("carcass", carcass, -kDepth, 0.0, ""));
  s.boxes.push_back(FaceBox("drawer-front", front, kOpen, x_front, "v7"));
  s.boxes.push_back(FaceBox("drawer-box", front.Grown(-0.02), kOpen - 0.4, kOpen, "v7"));
  s.boxes.push_back(FaceBox("handle", bar, x_front, x_front + 0.03, "v7"));
  return s;
}

// ---------------------------------------------------------------------------
// Hinged objects: a door panel in front of a fixed face.

enum class Side { kLeft, kRight, kTop, kBottom, kCentre };

struct DoorLayout {
  Rect frame;               ///< fixed front face (carcass or casing), x = 0
  double frame_depth = 0.5;  ///< [m] extent of the fixed box into -x
  double slide_upper = kPrismaticUpper;  ///< [m] travel of the slide candidate: the depth, at most 0.5
  Rect door;                ///< door panel
  double thickness = 0.02;  ///< [m] door panel; its outer face is at x = thickness
  int frame_tags = 3;
  int door_tags = 3;
  double handle_height = 0.0;  ///< [m] z of the handle for a side handle
  bool lever = false;          ///< a latch lever instead of a bar
};

struct DoorScene {
  std::vector<Vertex> vertices;
  std::vector<int> frame, door;
  int grasp = -1;
  Topology topology;
  RectangleAxes axes;
  std::vector<SceneBox> boxes;
  std::vector<SceneMarker> markers;
  WorldJoint handle_joint;  ///< the lever joint (lever layouts only)
};

constexpr double kHandleInset = 0.05;    // [m] handle centre from the door's free edge
constexpr double kHandleStandoff = 0.04;  // [m] bar handle centre in front of the door face
constexpr double kLeverLength = 0.1;      // [m] lever pivot to the grasp point
constexpr double kLeverUpper = 0.8;       // [rad] lever travel

/// Builds the vertices, topology and boxes of a door whose handle sits near
/// side `handle_side` of the panel (the side opposite the true hinge).
DoorScene BuildDoor(std::mt19937_64& rng, const DoorLayout& L, Side handle_side) {
  DoorScene d;
  const double xf = L.thickness;
  const double cy = (L.door.y0 + L.door.y1) / 2;
  const double cz = (L.door.z0 + L.door.z1) / 2;
  const double z_side = L.handle_height > 0 ? L.handle_height : cz;

  // Handle pivot (lever) or bar centre, on the door face.
  Eigen::Vector3d handle_at(xf, cy, cz);
  switch (handle_side) {
    case Side::kLeft: handle_at = {xf, L.door.y0 + kHandleInset, z_side}; break;
    case Side::kRight: handle_at = {xf, L.door.y1 - kHandleInset, z_side}; break;
    case Side::kTop: handle_at = {xf, cy, L.door.z1 - kHandleInset}; break;
    case Side::kBottom: handle_at = {xf, cy, L.door.z0 + kHandleInset}; break;
    case Side::kCentre: break;
  }
  Eigen::Vector3d grasp_W = handle_at + Eigen::Vector3d(kHandleStandoff, 0, 0);
  Rect keep_out = SquareAt(handle_at.y(), handle_at.z(), 0.06);
  SceneBox handle_box;
  if (L.lever) {
    // The lever points from its pivot toward the door's middle, horizontally;
    // the grasp is its end. Pushing the end down turns it: the axis is
    // d × (-z), along the door normal.
    const double toward = handle_at.y() > cy ? -1.0 : 1.0;
    const Eigen::Vector3d dir(0, toward, 0);
    const Eigen::Vector3d pivot = handle_at + Eigen::Vector3d(0.06, 0, 0);
    grasp_W = pivot + kLeverLength * dir;
    d.handle_joint.type = JointType::kRevolute;
    d.handle_joint.axis_W = dir.cross(-Eigen::Vector3d::UnitZ()).normalized();
    d.handle_joint.point_W = pivot;
    d.handle_joint.lower = 0.0;
    d.handle_joint.upper = kLeverUpper;
    const double ymid = (pivot.y() + grasp_W.y()) / 2;
    keep_out = Rect{ymid - 0.1, ymid + 0.1, pivot.z() - 0.06, pivot.z() + 0.06};
    handle_box = FaceBox("handle", {std::min(pivot.y(), grasp_W.y()), std::max(pivot.y(), grasp_W.y()),
                                    pivot.z() - 0.01, pivot.z() + 0.01},
                         pivot.x() - 0.01, pivot.x() + 0.01, "grasp");
  } else {
    const bool vertical = handle_side == Side::kLeft || handle_side == Side::kRight;
    const Rect bar = vertical ? Rect{grasp_W.y() - 0.01, grasp_W.y() + 0.01, grasp_W.z() - 0.08, grasp_W.z() + 0.08}
                              : Rect{grasp_W.y() - 0.08, grasp_W.y() + 0.08, grasp_W.z() - 0.01, grasp_W.z() + 0.01};
    keep_out = bar.Grown(0.03);
    handle_box = FaceBox("handle", bar, grasp_W.x() - 0.01, grasp_W.x() + 0.01, "grasp");
  }

  // Frame tags on the fixed face around the door; door tags inside the door's
  // border strip, clear of the handle.
  const std::vector<PlacedTag> frame_tags = PlaceTags(rng, L.frame_tags, L.frame.Grown(-kTagGap), {L.door.Grown(kTagGap)});
  const std::vector<PlacedTag> door_tags = PlaceTags(rng, L.door_tags, L.door.Grown(-kDoorEdgeStrip), {keep_out});

  int tag = 0;
  for (const PlacedTag& t : frame_tags) {
    d.frame.push_back(static_cast<int>(d.vertices.size()));
    d.vertices.push_back({Format("tag{}", tag), FrontPose({0.0, t.y, t.z}), true});
    d.markers.push_back({d.vertices.back().id, tag, t.size});
    ++tag;
  }
  for (const PlacedTag& t : door_tags) {
    d.door.push_back(static_cast<int>(d.vertices.size()));
    d.vertices.push_back({Format("tag{}", tag), FrontPose({xf, t.y, t.z}), false});
    d.markers.push_back({d.vertices.back().id, tag, t.size});
    ++tag;
  }
  d.grasp = static_cast<int>(d.vertices.size());
  d.vertices.push_back({"grasp", FrontPose(grasp_W), false});

  AddBodyEdges(d.vertices, d.frame, d.topology.rigid);
  AddBodyEdges(d.vertices, d.door, d.topology.rigid);
  d.topology.articulated = FrameDoorPairs(d.vertices, d.frame, d.door, 2);
  int nearest = d.door.front();
  for (int k : d.door) {
    if (Distance(d.vertices, k, d.grasp) < Distance(d.vertices, nearest, d.grasp)) nearest = k;
  }
  d.topology.grasp = {nearest, d.grasp};
  if (L.lever) d.topology.grasp_edge_id = "handle";

  d.axes = AxesOf(L.door, xf, L.slide_upper);

  d.boxes.push_back(FaceBox("wall", L.frame.Grown(1.0), -L.frame_depth - 0.1, -L.frame_depth, ""));
  d.boxes.push_back(FaceBox(L.lever ? "frame" : "carcass", L.frame, -L.frame_depth, 0.0, ""));
  d.boxes.push_back(FaceBox("door", L.door, 0.0, xf, d.vertices[d.door.front()].id));
  d.boxes.push_back(handle_box);
  return d;
}

Side HandleOpposite(Side hinge) {
  switch (hinge) {
    case Side::kLeft: return Side::kRight;
    case Side::kRight: return Side::kLeft;
    case Side::kTop: return Side::kBottom;
    case Side::kBottom: return Side::kTop;
    case Side::kCentre: return Side::kCentre;
  }
  return Side::kCentre;
}

const WorldJoint& AxisFor(const RectangleAxes& a, int k) {
  switch (k) {
    case 0: return a.left;
    case 1: return a.right;
    case 2: return a.top;
    case 3: return a.bottom;
    default: return a.slide;
  }
}

constexpr std::array<const char*, 5> kAxisNames{"hinge-left", "hinge-right", "hinge-top", "hinge-bottom", "slide"};
constexpr std::array<Side, 5> kAxisSides{Side::kLeft, Side::kRight, Side::kTop, Side::kBottom, Side::kCentre};

/// The five-axis candidate set of a door (in kAxisNames order), optionally
/// followed by a locked (all rigid) candidate.
// The door scene as the scenario's geometry, and a problem over its vertices
// with the grasp goal: callers add the candidates, then SetUniformBelief.
void TakeDoorScene(Scenario& s, const DoorScene& d, double displacement) {
  s.problem = BaseProblem("grasp", displacement);
  s.problem.vertices = d.vertices;
  s.boxes = d.boxes;
  s.markers = d.markers;
}

void AddAxisCandidates(Problem& p, const DoorScene& d) {
  for (int k = 0; k < 5; ++k) {
    const WorldJoint j = AxisFor(d.axes, k);
    p.candidates.push_back(MakeMechanism(kAxisNames[k], p.vertices, d.topology,
                                         [&](std::size_t) { return Single(j); }, Single(WorldJoint{})));
  }
}

Mechanism LockedCandidate(const Problem& p, const DoorScene& d) {
  return MakeMechanism("locked", p.vertices, d.topology, [](std::size_t) { return Single(WorldJoint{}); },
                       Single(WorldJoint{}));
}

/// Two joints on alternate frame–door edges: the parallel edges disagree, so
/// the door is locked to the frame (docs/design.md §3).
Mechanism DisagreeingCandidate(std::string name, const Problem& p, const DoorScene& d, const WorldJoint& even,
                               const WorldJoint& odd) {
  return MakeMechanism(std::move(name), p.vertices, d.topology,
                       [&](std::size_t k) { return Single(k % 2 == 0 ? even : odd); }, Single(WorldJoint{}));
}

DoorLayout CabinetLayout() {
  DoorLayout L;
  L.frame = {-0.345, 0.345, 0.28, 1.02};
  L.door = {-0.225, 0.225, 0.4, 0.9};
  L.frame_depth = 0.5;
  L.thickness = 0.02;
  return L;
}

Scenario MakeCabinet(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Scenario s;
  s.name = "cabinet";
  s.truth = static_cast<std::uint32_t>(rng() % 2);  // hinge left or right
  s.description = Format(
      "A cabinet door (0.45 m x 0.5 m) hinged on its {} side, handle on the other. Candidates: the five axes of "
      "the door rectangle. Open it 0.3 m at the handle.",
      s.truth == 0 ? "left" : "right");
  const DoorScene d = BuildDoor(rng, CabinetLayout(), HandleOpposite(kAxisSides[s.truth]));
  TakeDoorScene(s, d, 0.3);
  AddAxisCandidates(s.problem, d);
  SetUniformBelief(s.problem);
  return s;
}

Scenario MakeFridge(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Scenario s;
  s.name = "fridge";
  s.truth = static_cast<std::uint32_t>(rng() % 2);
  s.description = Format(
      "A fridge door (0.6 m x 1.7 m) hinged on its {} side, a vertical bar handle on the other. Candidates: the "
      "five axes of the door rectangle. Open it 0.4 m at the handle.",
      s.truth == 0 ? "left" : "right");
  DoorLayout L;
  L.frame = {-0.42, 0.42, 0.0, 1.9};
  L.door = {-0.3, 0.3, 0.1, 1.8};
  L.frame_depth = 0.65;
  L.thickness = 0.04;
  L.frame_tags = 4;
  L.door_tags = 4;
  L.handle_height = 1.0;
  const DoorScene d = BuildDoor(rng, L, HandleOpposite(kAxisSides[s.truth]));
  TakeDoorScene(s, d, 0.4);
  AddAxisCandidates(s.problem, d);
  SetUniformBelief(s.problem);
  return s;
}

constexpr double kLatchReleased = 0.5;   // [rad] lever angle past which the latch lets the hinge turn
constexpr double kLatchedDoorGoal = 0.3;  // [m] travel of the lever's end

Scenario MakeLatchedDoor(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Scenario s;
  s.name = "latched-door";
  s.truth = static_cast<std::uint32_t>(rng() % 2);
  s.description = Format(
      "A room door (0.8 m x 2 m) hinged on its {} side whose latch holds it shut until the lever handle is pushed "
      "down past 0.5 rad. Candidates: the five axes of the door, each latched by the lever. Open it 0.3 m at the "
      "lever's end.",
      s.truth == 0 ? "left" : "right");
  DoorLayout L;
  L.frame = {-0.52, 0.52, 0.0, 2.12};
  L.door = {-0.4, 0.4, 0.0, 2.0};
  L.frame_depth = 0.15;
  L.thickness = 0.04;
  L.frame_tags = 4;
  L.door_tags = 4;
  L.handle_height = 1.0;
  L.lever = true;
  const DoorScene d = BuildDoor(rng, L, HandleOpposite(kAxisSides[s.truth]));
  // 0.3 m opens the door far enough to walk the hand round it. The hinge on
  // the handle's side (0.16 m from the lever's end, so at most about 0.25 m
  // of swing) cannot reach it: the planner's reachability bound over the
  // relaxed joints proves that branch a dead end from the start
  // (docs/planner.md, "Heuristic").
  TakeDoorScene(s, d, kLatchedDoorGoal);
  for (int k = 0; k < 5; ++k) {
    const WorldJoint j = AxisFor(d.axes, k);
    const WorldMode latched{{Condition{"handle", -10.0, kLatchReleased}}, WorldJoint{}};
    const WorldMode released{{}, j};
    s.problem.candidates.push_back(
        MakeMechanism(Format("latched-{}", kAxisNames[k]), s.problem.vertices, d.topology,
                      [&](std::size_t) { return std::vector<WorldMode>{latched, released}; }, Single(d.handle_joint)));
  }
  SetUniformBelief(s.problem);
  return s;
}

Scenario MakeLockedCabinet(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Scenario s;
  s.name = "locked-cabinet";
  s.description =
      "A cabinet door that is locked. Candidates: locked (rigid), two hinges on different sides, a slide and a "
      "hinge together; none of them lets the door move. Planning must report it infeasible at once.";
  const DoorScene d = BuildDoor(rng, CabinetLayout(), Side::kRight);
  TakeDoorScene(s, d, 0.3);
  s.problem.candidates.push_back(LockedCandidate(s.problem, d));
  s.problem.candidates.push_back(DisagreeingCandidate("hinges-left-right", s.problem, d, d.axes.left, d.axes.right));
  s.problem.candidates.push_back(DisagreeingCandidate("slide-and-hinge-top", s.problem, d, d.axes.slide, d.axes.top));
  SetUniformBelief(s.problem);
  s.truth = 0;
  return s;
}

Scenario MakeMaybeLockedCabinet(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Scenario s;
  s.name = "maybe-locked-cabinet";
  s.truth = static_cast<std::uint32_t>(rng() % 6);
  s.description = Format(
      "A cabinet door that may be locked. Candidates: the five axes of the door rectangle and a locked (rigid) "
      "one; the truth is '{}'. Open it 0.3 m at the knob in its middle, or find out it is locked.",
      s.truth < 5 ? kAxisNames[s.truth] : "locked");
  // A knob in the middle of the door, whatever the truth: then every unlocked
  // candidate can open it the full 0.3 m (a side handle would leave the hinge
  // on its own side unable to), and the lock is the only dead end.
  const DoorScene d = BuildDoor(rng, CabinetLayout(), Side::kCentre);
  TakeDoorScene(s, d, 0.3);
  AddAxisCandidates(s.problem, d);
  s.problem.candidates.push_back(LockedCandidate(s.problem, d));
  SetUniformBelief(s.problem);
  return s;
}

struct Entry {
  const char* name;
  Scenario (*make)(std::uint64_t);
};

constexpr std::array<Entry, 6> kScenarios{{
    {"drawer", MakeDrawer},
    {"cabinet", MakeCabinet},
    {"latched-door", MakeLatchedDoor},
    {"fridge", MakeFridge},
    {"locked-cabinet", MakeLockedCabinet},
    {"maybe-locked-cabinet", MakeMaybeLockedCabinet},
}};

}  // namespace

std::vector<std::string> ScenarioNames() {
  std::vector<std::string> names;
  for (const Entry& e : kScenarios) names.emplace_back(e.name);
  return names;
}

Scenario MakeScenario(std::string_view name, std::uint64_t seed) {
  for (const Entry& e : kScenarios) {
    if (name == e.name) return e.make(seed);
  }
  std::string known;
  for (const Entry& e : kScenarios) known += (known.empty() ? "" : ", ") + std::string(e.name);
  throw InvalidArgument(Format("name: unknown scenario '{}' (known: {})", name, known));
}

}  // namespace gkplan
