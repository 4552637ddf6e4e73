// SPDX-License-Identifier: Apache-2.0
#include "core/gkgraph/gkgraph.h"

#include <cmath>
#include <algorithm>
#include <atomic>
#include <numeric>

// Boost Graph is header-only: core links nothing for it (docs/design.md §2).
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/biconnected_components.hpp>

#include "core/util/format.h"

namespace gkplan {
namespace {

// Parallel edges agree when their world axes are parallel within this angle
// [rad] and (revolute) their axis lines are within this distance [m]. Each
// edge carries its axis in its own `from` vertex frame, so marker noise moves
// the axes apart: the tolerances are at the scale of perception noise (a few
// mm, a degree), far below the gap between genuinely different axes (another
// side of a door, a slide versus a hinge).
constexpr double kAxisAngleTolerance = 0.05;
constexpr double kAxisDistanceTolerance = 0.02;
constexpr double kUnitTolerance = 1e-6;
constexpr const char* kVertexIdExpected = "expected the id of one of the problem's vertices";

bool Finite(const Eigen::Vector3d& v) { return v.allFinite(); }

bool FinitePose(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

// `path_of()` names the joint in a message; it is only called to throw
// (building paths for every valid joint cost a plan's graphs a few per cent).
template <typename PathOf>
void CheckJoint(const Joint& joint, const PathOf& path_of) {
  if (joint.type != JointType::kRigid) {
    if (!Finite(joint.axis)) {
      throw InvalidArgument(Format("{}.axis: not finite ({}, {}, {}) (expected a unit vector)", path_of(),
                                   FormatDouble(joint.axis.x()), FormatDouble(joint.axis.y()),
                                   FormatDouble(joint.axis.z())));
    }
    const double norm = joint.axis.norm();
    if (std::abs(norm - 1.0) > kUnitTolerance) {
      throw InvalidArgument(Format("{}.axis: not a unit vector (|axis| = {})", path_of(), FormatDouble(norm)));
    }
  }
  if (!Finite(joint.point)) {
    throw InvalidArgument(Format("{}.point: not finite ({}, {}, {}) (expected finite coordinates in metres)", path_of(),
                                 FormatDouble(joint.point.x()), FormatDouble(joint.point.y()),
                                 FormatDouble(joint.point.z())));
  }
  if (!std::isfinite(joint.lower)) {
    throw InvalidArgument(Format("{}.lower: not finite ({}) (expected a finite limit)", path_of(),
                                 FormatDouble(joint.lower)));
  }
  if (!std::isfinite(joint.upper)) {
    throw InvalidArgument(Format("{}.upper: not finite ({}) (expected a finite limit)", path_of(),
                                 FormatDouble(joint.upper)));
  }
  if (joint.lower > joint.upper) {
    throw InvalidArgument(Format("{}: lower > upper (lower = {}, upper = {}; expected lower <= upper)",
                                 path_of(), FormatDouble(joint.lower), FormatDouble(joint.upper)));
  }
}

// Signed rotation angle of R about the unit axis n, in (-π, π].
double AngleAbout(const Eigen::Matrix3d& R, const Eigen::Vector3d& n) {
  const Eigen::Vector3d vee(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * n.dot(vee), 0.5 * (R.trace() - 1.0));
}

// Disjoint sets of vertex indices in `parent`, each set's root its smallest
// member.
int FindSet(std::vector<int>& parent, int a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

void UniteSets(std::vector<int>& parent, int a, int b) {
  a = FindSet(parent, a);
  b = FindSet(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

// Starts `parent` with one set of all the fixed vertices and one per other
// vertex; returns the first fixed vertex (-1 when none is).
int SetsWithFixedJoined(const std::vector<char>& fixed, std::vector<int>& parent) {
  parent.resize(fixed.size());
  std::iota(parent.begin(), parent.end(), 0);
  int first_fixed = -1;
  for (int v = 0; v < static_cast<int>(fixed.size()); ++v) {
    if (!fixed[v]) continue;
    if (first_fixed < 0) first_fixed = v;
    UniteSets(parent, first_fixed, v);
  }
  return first_fixed;
}

}  // namespace

VertexTable::VertexTable(const std::vector<Vertex>& vertices) : vertices_(vertices) {
  if (vertices_.empty()) throw InvalidArgument("vertices: empty (expected at least one vertex)");
  bool any_fixed = false;
  for (std::size_t k = 0; k < vertices_.size(); ++k) {
    const Vertex& v = vertices_[k];
    if (v.id.empty()) throw InvalidArgument(Format("vertices[{}].id: empty (expected a vertex id)", k));
    if (!index_.emplace(v.id, static_cast<int>(k)).second) {
      throw InvalidArgument(Format("vertices[{}].id: duplicate vertex id '{}' (expected unique ids; vertices[{}] has "
                                   "it too)",
                                   k, v.id, index_.at(v.id)));
    }
    if (!FinitePose(v.pose)) {
      throw InvalidArgument(Format("vertices[{}].pose: not finite (vertex '{}', {}) (expected finite numbers)", k, v.id,
                                   DescribeNonFinite(v.pose)));
    }
    any_fixed = any_fixed || v.fixed;
  }
  if (!any_fixed) {
    throw InvalidArgument("vertices: no fixed vertex (expected at least one with fixed = true)");
  }
}

int VertexTable::Find(std::string_view id) const {
  const auto it = index_.find(std::string(id));
  return it == index_.end() ? -1 : it->second;
}

State VertexTable::start_state() const {
  State x;
  x.reserve(vertices_.size());
  for (const Vertex& v : vertices_) x.push_back(v.pose);
  return x;
}

GkGraph::GkGraph(const VertexTable& vertices, const Mechanism& mechanism, const std::string& path)
    : name_(mechanism.name), num_vertices_(vertices.size()) {
  static std::atomic<std::uint64_t> next_uid{1};
  uid_ = next_uid.fetch_add(1, std::memory_order_relaxed);
  fixed_.reserve(num_vertices_);
  for (const Vertex& v : vertices.vertices()) fixed_.push_back(v.fixed ? 1 : 0);
  if (mechanism.edges.empty()) {
    throw InvalidArgument(Format("{}.edges: empty (expected at least one edge)", path));
  }
  std::unordered_map<std::string, int> edge_index;
  for (std::size_t k = 0; k < mechanism.edges.size(); ++k) {
    const Edge& e = mechanism.edges[k];
    const auto epath = [&] { return Format("{}.edges[{}]", path, k); };
    if (e.id.empty()) throw InvalidArgument(Format("{}.id: empty (expected an edge id)", epath()));
    if (!edge_index.emplace(e.id, static_cast<int>(k)).second) {
      throw InvalidArgument(Format("{}.id: duplicate edge id '{}' (expected unique ids; edges[{}] has it too)", epath(),
                                   e.id, edge_index.at(e.id)));
    }
  }
  const State start = vertices.start_state();
  for (std::size_t k = 0; k < mechanism.edges.size(); ++k) {
    const Edge& e = mechanism.edges[k];
    const auto epath = [&] { return Format("{}.edges[{}]", path, k); };
    CompiledEdge c;
    c.id = e.id;
    c.from = vertices.Find(e.from);
    c.to = vertices.Find(e.to);
    if (c.from < 0) {
      throw InvalidArgument(Format("{}.from: unknown vertex '{}' ({})", epath(), e.from, kVertexIdExpected));
    }
    if (c.to < 0) throw InvalidArgument(Format("{}.to: unknown vertex '{}' ({})", epath(), e.to, kVertexIdExpected));
    if (c.from == c.to) {
      throw InvalidArgument(
          Format("{}.to: same vertex as from ('{}'; expected a vertex other than from)", epath(), e.to));
    }
    if (e.modes.empty()) throw InvalidArgument(Format("{}.modes: empty (expected at least one mode)", epath()));
    if (e.modes.size() > 1) state_dependent_ = true;
    for (std::size_t m = 0; m < e.modes.size(); ++m) {
      const EdgeMode& mode = e.modes[m];
      const auto mpath = [&] { return Format("{}.modes[{}]", epath(), m); };
      CheckJoint(mode.joint, [&] { return mpath() + ".joint"; });
      CompiledMode cm;
      cm.joint = mode.joint;
      if (cm.joint.type != JointType::kRigid) cm.joint.axis.normalize();
      if (!mode.when.empty()) state_dependent_ = true;
      for (std::size_t w = 0; w < mode.when.size(); ++w) {
        const Condition& cond = mode.when[w];
        const auto wpath = [&] { return Format("{}.when[{}]", mpath(), w); };
        const auto it = edge_index.find(cond.edge);
        if (it == edge_index.end()) {
          throw InvalidArgument(Format("{}.edge: unknown edge '{}' (expected the id of one of this candidate's edges)",
                                       wpath(), cond.edge));
        }
        if (!std::isfinite(cond.lower) || !std::isfinite(cond.upper)) {
          throw InvalidArgument(Format("{}: not finite (lower = {}, upper = {}; expected finite bounds)", wpath(),
                                       FormatDouble(cond.lower), FormatDouble(cond.upper)));
        }
        if (cond.lower > cond.upper) {
          throw InvalidArgument(Format("{}: lower > upper (lower = {}, upper = {}; expected lower <= upper)",
                                       wpath(), FormatDouble(cond.lower), FormatDouble(cond.upper)));
        }
        cm.when.push_back({it->second, cond.lower, cond.upper});
      }
      c.modes.push_back(std::move(cm));
    }
    if (e.reference) {
      if (!FinitePose(*e.reference)) {
        throw InvalidArgument(
            Format("{}.reference: not finite ({}) (expected finite numbers)", epath(), DescribeNonFinite(*e.reference)));
      }
      c.X_ij_ref = *e.reference;
    } else {
      c.X_ij_ref = start[c.from].inverse() * start[c.to];
    }
    edges_.push_back(std::move(c));
  }

  for (const CompiledEdge& edge : edges_) {
    for (const CompiledMode& mode : edge.modes) {
      for (const CompiledCondition& cond : mode.when) condition_edges_.push_back(cond.edge);
    }
  }
  std::sort(condition_edges_.begin(), condition_edges_.end());
  condition_edges_.erase(std::unique(condition_edges_.begin(), condition_edges_.end()), condition_edges_.end());

  BodyTreeResult result = BuildBodyTree(start, ActiveModes(start));
  if (result.error == TreeError::kDisconnected) {
    throw InvalidArgument(Format(
        "{}: not a tree of bodies rooted at the fixed body (vertex '{}' is not connected to a fixed vertex)",
        path, vertices.vertices()[result.culprit_vertex].id));
  }
  if (result.error == TreeError::kCycle) {
    throw InvalidArgument(Format(
        "{}: not a tree of bodies rooted at the fixed body (edge '{}' closes a loop of bodies)", path,
        edges_[result.culprit_edge].id));
  }
  if (!state_dependent_) static_tree_ = std::move(result.tree);
}

double GkGraph::JointCoordinate(int e, const Joint& joint, const State& x) const {
  const CompiledEdge& edge = edges_[e];
  const Eigen::Isometry3d X_ij = x[edge.from].inverse() * x[edge.to];
  switch (joint.type) {
    case JointType::kRigid:
      return 0.0;
    case JointType::kPrismatic:
      return joint.axis.dot(X_ij.translation() - edge.X_ij_ref.translation());
    case JointType::kRevolute:
      return AngleAbout(X_ij.linear() * edge.X_ij_ref.linear().transpose(), joint.axis);
  }
  return 0.0;
}

double GkGraph::JointCoordinate(int e, const State& x) const {
  for (const CompiledMode& mode : edges_[e].modes) {
    if (mode.joint.type != JointType::kRigid) return JointCoordinate(e, mode.joint, x);
  }
  return 0.0;
}

int GkGraph::ActiveMode(int e, const State& x) const {
  const auto& modes = edges_[e].modes;
  for (std::size_t m = 0; m < modes.size(); ++m) {
    bool holds = true;
    for (const CompiledCondition& cond : modes[m].when) {
      const double q = JointCoordinate(cond.edge, x);
      if (q < cond.lower || q > cond.upper) {
        holds = false;
        break;
      }
    }
    if (holds) return static_cast<int>(m);
  }
  return -1;
}

std::vector<int> GkGraph::ActiveModes(const State& x) const {
  std::vector<int> modes;
  ActiveModesInto(x, &modes);
  return modes;
}

template <typename CoordinateOf>
void GkGraph::SelectModes(const CoordinateOf& coordinate_of, std::vector<int>* modes) const {
  modes->resize(edges_.size());
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    // Single-mode edges without conditions need no evaluation.
    const auto& m = edges_[e].modes;
    if (m.size() == 1 && m[0].when.empty()) {
      (*modes)[e] = 0;
      continue;
    }
    int active = -1;
    for (std::size_t k = 0; k < m.size() && active < 0; ++k) {
      bool holds = true;
      for (const CompiledCondition& cond : m[k].when) {
        const double q = coordinate_of(cond.edge);
        if (q < cond.lower || q > cond.upper) {
          holds = false;
          break;
        }
      }
      if (holds) active = static_cast<int>(k);
    }
    (*modes)[e] = active;
  }
}

void GkGraph::ActiveModesInto(const State& x, std::vector<int>* modes) const {
  // Conditions of several edges often read one edge (a latch's handle): each
  // coordinate is computed once.
  thread_local std::vector<double> coordinate;
  thread_local std::vector<char> known;
  known.assign(edges_.size(), 0);
  coordinate.resize(edges_.size());
  SelectModes(
      [&](int e) {
        if (!known[e]) {
          coordinate[e] = JointCoordinate(e, x);
          known[e] = 1;
        }
        return coordinate[e];
      },
      modes);
}

void GkGraph::ActiveModesFromCoordinatesInto(const double* coordinate, std::vector<int>* modes) const {
  SelectModes([&](int e) { return coordinate[e]; }, modes);
}

const Joint& GkGraph::JointOf(int e, int mode) const {
  static const Joint kRigidJoint{};
  return mode < 0 ? kRigidJoint : edges_[e].modes[mode].joint;
}

BodyTreeResult GkGraph::BuildBodyTree(const State& x, const std::vector<int>& modes) const {
  BodyTreeResult result;
  BuildBodyTreeInto(x, modes, &result);
  return result;
}

void GkGraph::BuildBodyTreeInto(const State& x, const std::vector<int>& modes, BodyTreeResult* out) const {
  BodyTreeResult& result = *out;
  result.error = TreeError::kNone;
  result.culprit_vertex = -1;
  result.culprit_edge = -1;
  const int n = static_cast<int>(num_vertices_);
  // Scratch kept per thread: state-dependent SIM calls build trees often.
  thread_local std::vector<int> parent;
  const int first_fixed = SetsWithFixedJoined(fixed_, parent);
  auto find = [&](int a) { return FindSet(parent, a); };
  auto unite = [&](int a, int b) { UniteSets(parent, a, b); };
  thread_local std::vector<int> articulated;
  articulated.clear();
  for (int e = 0; e < static_cast<int>(edges_.size()); ++e) {
    const Joint& joint = JointOf(e, modes[e]);
    // A joint whose limits coincide cannot move: it is rigid.
    if (joint.type == JointType::kRigid || joint.lower == joint.upper) {
      unite(edges_[e].from, edges_[e].to);
    } else {
      articulated.push_back(e);
    }
  }

  auto world_axis = [&](int e) {
    const Joint& joint = JointOf(e, modes[e]);
    const Eigen::Isometry3d& X_wi = x[edges_[e].from];
    return std::pair<Eigen::Vector3d, Eigen::Vector3d>(X_wi.linear() * joint.axis, X_wi * joint.point);
  };
  auto agree = [&](int a, int b) {
    const Joint& ja = JointOf(a, modes[a]);
    const Joint& jb = JointOf(b, modes[b]);
    if (ja.type != jb.type) return false;
    const auto [na, ca] = world_axis(a);
    const auto [nb, cb] = world_axis(b);
    if (na.cross(nb).norm() > kAxisAngleTolerance) return false;
    if (ja.type == JointType::kRevolute && (cb - ca).cross(na).norm() > kAxisDistanceTolerance) return false;
    return true;
  };

  // Parallel edges between the same two bodies must agree; otherwise the bodies
  // are locked together. Locking merges bodies, which can create new parallel
  // pairs, so repeat until stable. `pairs` holds (lower body, upper body,
  // edge), sorted: runs of one body pair, edges ascending.
  struct PairEdge {
    int a, b, e;
    bool operator<(const PairEdge& o) const { return a != o.a ? a < o.a : b != o.b ? b < o.b : e < o.e; }
  };
  thread_local std::vector<PairEdge> pairs;
  for (bool changed = true; changed;) {
    changed = false;
    pairs.clear();
    for (int e : articulated) {
      const int a = find(edges_[e].from);
      const int b = find(edges_[e].to);
      if (a == b) continue;  // both ends in one body: held in place
      pairs.push_back({std::min(a, b), std::max(a, b), e});
    }
    std::sort(pairs.begin(), pairs.end());
    for (std::size_t i = 0; i < pairs.size() && !changed;) {
      std::size_t j = i + 1;
      while (j < pairs.size() && pairs[j].a == pairs[i].a && pairs[j].b == pairs[i].b) ++j;
      for (std::size_t k = i + 1; k < j; ++k) {
        if (!agree(pairs[i].e, pairs[k].e)) {
          unite(pairs[i].a, pairs[i].b);
          changed = true;
          break;
        }
      }
      i = j;
    }
  }

  BodyTree& tree = result.tree;
  thread_local std::vector<int> body_of_root;
  body_of_root.assign(static_cast<std::size_t>(n), -1);
  tree.num_bodies = 0;
  tree.body_of_vertex.assign(static_cast<std::size_t>(n), -1);
  for (int v = 0; v < n; ++v) {
    const int r = find(v);
    if (body_of_root[r] < 0) body_of_root[r] = tree.num_bodies++;
    tree.body_of_vertex[v] = body_of_root[r];
  }
  tree.world_body = tree.body_of_vertex[first_fixed];

  // Joint groups and their incidence on bodies (storage of earlier trees reused).
  thread_local std::vector<std::vector<int>> incident;
  const auto num_bodies = static_cast<std::size_t>(tree.num_bodies);
  if (incident.size() < num_bodies) incident.resize(num_bodies);
  for (int b = 0; b < tree.num_bodies; ++b) incident[b].clear();
  std::size_t num_groups = 0;
  for (std::size_t i = 0; i < pairs.size();) {
    std::size_t j = i + 1;
    while (j < pairs.size() && pairs[j].a == pairs[i].a && pairs[j].b == pairs[i].b) ++j;
    if (tree.groups.size() <= num_groups) tree.groups.emplace_back();
    JointGroup& group = tree.groups[num_groups];
    group.members.clear();
    group.type = JointOf(pairs[i].e, modes[pairs[i].e]).type;
    group.parent_body = group.child_body = -1;
    group.sign = 1;
    for (std::size_t k = i; k < j; ++k) group.members.push_back({pairs[k].e, modes[pairs[k].e], 1.0});
    incident[tree.body_of_vertex[edges_[pairs[i].e].from]].push_back(static_cast<int>(num_groups));
    incident[tree.body_of_vertex[edges_[pairs[i].e].to]].push_back(static_cast<int>(num_groups));
    ++num_groups;
    i = j;
  }
  tree.groups.resize(num_groups);

  // Breadth-first from the world body: parents, children, signs; a group that
  // reaches an already-visited body closes a loop.
  tree.parent_group.assign(static_cast<std::size_t>(tree.num_bodies), -1);
  thread_local std::vector<char> visited;
  thread_local std::vector<int> queue;
  visited.assign(static_cast<std::size_t>(tree.num_bodies), 0);
  queue.assign(1, tree.world_body);
  visited[tree.world_body] = 1;
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int body = queue[head];
    for (int g : incident[body]) {
      if (g == tree.parent_group[body]) continue;
      JointGroup& group = tree.groups[g];
      const CompiledEdge& rep = edges_[group.members[0].edge];
      const int fb = tree.body_of_vertex[rep.from];
      const int other = fb == body ? tree.body_of_vertex[rep.to] : fb;
      if (visited[other]) {
        result.error = TreeError::kCycle;
        result.culprit_edge = group.members[0].edge;
        return;
      }
      visited[other] = 1;
      tree.parent_group[other] = g;
      group.parent_body = body;
      group.child_body = other;
      queue.push_back(other);
    }
  }
  for (int v = 0; v < n; ++v) {
    if (!visited[tree.body_of_vertex[v]]) {
      result.error = TreeError::kDisconnected;
      result.culprit_vertex = v;
      return;
    }
  }

  for (JointGroup& group : tree.groups) {
    auto sign_of = [&](int e) { return tree.body_of_vertex[edges_[e].to] == group.child_body ? 1 : -1; };
    group.sign = sign_of(group.members[0].edge);
    const Eigen::Vector3d n_rep = world_axis(group.members[0].edge).first;
    for (JointMember& member : group.members) {
      const double rho = world_axis(member.edge).first.dot(n_rep) >= 0.0 ? 1.0 : -1.0;
      member.sigma = group.sign * sign_of(member.edge) * rho;
    }
  }

  tree.subtree_vertices.resize(tree.groups.size());
  for (auto& list : tree.subtree_vertices) list.clear();
  for (int v = 0; v < n; ++v) {
    for (int body = tree.body_of_vertex[v]; tree.parent_group[body] >= 0;) {
      const int g = tree.parent_group[body];
      tree.subtree_vertices[g].push_back(v);
      body = tree.groups[g].parent_body;
    }
  }
}

int GkGraph::CalcMaxChainLength(int vertex) const {
  if (static_tree_) {
    int length = 0;
    for (int body = static_tree_->body_of_vertex[vertex]; static_tree_->parent_group[body] >= 0; ++length) {
      body = static_tree_->groups[static_tree_->parent_group[body]].parent_body;
    }
    return length;
  }
  // Every state's bodies are unions of these (BuildBodyTreeInto only ever
  // unites more), and each joint group of a state's chain holds an edge that
  // can articulate between two of them: so a chain of L groups is a simple
  // path of L such edges between these bodies, from the fixed one to the
  // vertex's.
  const int n = static_cast<int>(num_vertices_);
  std::vector<int> parent;
  const int first_fixed = SetsWithFixedJoined(fixed_, parent);
  auto find = [&](int a) { return FindSet(parent, a); };
  auto can_articulate = [](const CompiledEdge& edge) {
    return std::any_of(edge.modes.begin(), edge.modes.end(), [](const CompiledMode& mode) {
      return mode.joint.type != JointType::kRigid && mode.joint.lower < mode.joint.upper;
    });
  };
  for (const CompiledEdge& edge : edges_) {
    if (!can_articulate(edge)) UniteSets(parent, edge.from, edge.to);
  }
  const int world = find(first_fixed);
  const int target = find(vertex);
  if (target == world) return 0;
  // The bodies on some simple path from the world body to the target are
  // those of the biconnected component that holds an added edge between the
  // two (each lies on a cycle through it); a simple path visits each once.
  using BodyGraph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS, boost::no_property,
                                          boost::property<boost::edge_index_t, std::size_t>>;
  BodyGraph bodies(static_cast<std::size_t>(n));
  std::size_t num_edges = 0;
  boost::add_edge(world, target, num_edges++, bodies);
  for (const CompiledEdge& edge : edges_) {
    const int a = find(edge.from);
    const int b = find(edge.to);
    if (a != b) boost::add_edge(a, b, num_edges++, bodies);
  }
  std::vector<std::size_t> component(num_edges);
  boost::biconnected_components(
      bodies, boost::make_iterator_property_map(component.begin(), boost::get(boost::edge_index, bodies)));
  std::vector<char> on_path(static_cast<std::size_t>(n), 0);
  int count = 0;
  for (const auto& e : boost::make_iterator_range(boost::edges(bodies))) {
    if (component[boost::get(boost::edge_index, bodies, e)] != component[0]) continue;
    for (const auto v : {boost::source(e, bodies), boost::target(e, bodies)}) {
      if (!on_path[v]) {
        on_path[v] = 1;
        ++count;
      }
    }
  }
  return count - 1;
}

bool SameState(const State& a, const State& b, double position_tolerance, double orientation_tolerance) {
  if (a.size() != b.size()) return false;
  // Positions first: they reject almost every pair, and cheaply.
  const double pos2 = position_tolerance * position_tolerance;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if ((a[k].translation() - b[k].translation()).squaredNorm() > pos2) return false;
  }
  // The angle θ between two rotations satisfies trace(R_aᵀ R_b) = 1 + 2 cos θ.
  const double min_trace = 1.0 + 2.0 * std::cos(std::min(orientation_tolerance, 3.14159265358979323846));
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double trace = (a[k].linear().transpose() * b[k].linear()).trace();
    if (trace < min_trace - 1e-12) return false;
  }
  return true;
}

}  // namespace gkplan
