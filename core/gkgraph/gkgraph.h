// SPDX-License-Identifier: Apache-2.0
// The compiled, validated GK-Graph of one candidate mechanism (paper §III,
// docs/design.md §3). Immutable once built, so concurrent solves can share it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/gkgraph/body_tree.h"
#include "core/gkgraph/types.h"

namespace gkplan {

struct CompiledCondition {
  int edge = -1;  ///< index into GkGraph::edges()
  double lower = 0.0;
  double upper = 0.0;
};

struct CompiledMode {
  std::vector<CompiledCondition> when;
  Joint joint;  ///< axis normalised, in the `from` vertex frame
};

struct CompiledEdge {
  std::string id;
  int from = -1;  ///< vertex index
  int to = -1;    ///< vertex index
  std::vector<CompiledMode> modes;
  Eigen::Isometry3d X_ij_ref = Eigen::Isometry3d::Identity();  ///< X_from,to at q = 0
};

/// Vertex ids of a problem, resolved once. Throws InvalidArgument on an empty
/// or duplicate id (path `vertices[k].id`), a non-finite pose, or no fixed
/// vertex.
class VertexTable {
 public:
  explicit VertexTable(const std::vector<Vertex>& vertices);
  /// Index of `id`, or -1.
  int Find(std::string_view id) const;
  std::size_t size() const { return vertices_.size(); }
  const std::vector<Vertex>& vertices() const { return vertices_; }
  /// The vertex poses as a state.
  State start_state() const;

 private:
  std::vector<Vertex> vertices_;
  std::unordered_map<std::string, int> index_;
};

/// One candidate mechanism, compiled against a VertexTable.
class GkGraph {
 public:
  /// Validates `mechanism` against `vertices` and compiles it. `path` prefixes
  /// every error message, e.g. "candidates[2]".
  /// @throws InvalidArgument for an empty or duplicate edge id, an edge naming a
  ///   missing vertex, an edge without modes, a non-unit axis, NaN, limits with
  ///   lower > upper, a condition on an unknown edge, or a graph whose bodies
  ///   are not a tree rooted at the fixed body in its start state.
  GkGraph(const VertexTable& vertices, const Mechanism& mechanism, const std::string& path);

  const std::string& name() const { return name_; }
  const std::vector<CompiledEdge>& edges() const { return edges_; }
  std::size_t num_vertices() const { return num_vertices_; }
  const std::vector<char>& fixed() const { return fixed_; }
  /// True when some edge has more than one mode (the G in GK).
  bool state_dependent() const { return state_dependent_; }
  /// A number no other graph built in this process has (a copy shares its
  /// original's): graphs are immutable, so it names their content, which an
  /// address does not (a graph freed and another built in its place).
  std::uint64_t uid() const { return uid_; }

  /// Joint coordinate q of edge `e` in state `x` for the joint `joint`, measured
  /// from the edge reference: metres (prismatic) or radians (revolute, in
  /// (-π, π]); 0 for rigid.
  double JointCoordinate(int e, const Joint& joint, const State& x) const;
  /// Joint coordinate of edge `e` along its first non-rigid mode's joint (0 if
  /// every mode is rigid). Used by conditions, which name an edge, not a mode.
  double JointCoordinate(int e, const State& x) const;
  /// Index of the mode of edge `e` that applies in state `x`, or -1 when none
  /// does (the edge is then rigid).
  int ActiveMode(int e, const State& x) const;
  /// The active mode of every edge in state `x`.
  std::vector<int> ActiveModes(const State& x) const;
  /// ActiveModes into `*modes`, reusing its storage.
  void ActiveModesInto(const State& x, std::vector<int>* modes) const;
  /// The modes ActiveModesInto gives for a state in which every edge e that a
  /// condition reads has the joint coordinate `coordinate[e]` (one entry per
  /// edge; the others are not read) [m or rad]. For a caller that tracks those
  /// coordinates as the joints move instead of measuring them from the poses.
  void ActiveModesFromCoordinatesInto(const double* coordinate, std::vector<int>* modes) const;
  /// The edges some mode's condition reads, ascending, each once.
  const std::vector<int>& condition_edges() const { return condition_edges_; }
  /// The joint of edge `e` under mode `mode` (-1 = rigid).
  const Joint& JointOf(int e, int mode) const;

  /// Bodies and the joint tree in state `x` under `modes`.
  BodyTreeResult BuildBodyTree(const State& x, const std::vector<int>& modes) const;
  /// BuildBodyTree into `*out`, reusing its storage.
  void BuildBodyTreeInto(const State& x, const std::vector<int>& modes, BodyTreeResult* out) const;
  /// The body tree when it cannot change (no state-dependent edge), else null.
  const BodyTree* static_tree() const { return static_tree_ ? &*static_tree_ : nullptr; }
  /// The most joint groups any state's body tree can put between the fixed
  /// body and vertex `vertex` (the chain the SIM moves when forces apply
  /// there). Exact for a graph without state-dependent edges (its static
  /// tree's chain). Otherwise an upper bound: bodies that no state splits are
  /// joined by edges rigid in every mode, and the bound is the number of such
  /// bodies lying on some path of the other edges from the fixed body to the
  /// vertex, minus one (where those edges form a tree, the number of them on
  /// its path).
  int CalcMaxChainLength(int vertex) const;

 private:
  // The first mode of each edge whose conditions hold, reading coordinates
  // through `coordinate_of(edge)`.
  template <typename CoordinateOf>
  void SelectModes(const CoordinateOf& coordinate_of, std::vector<int>* modes) const;

  std::string name_;
  std::vector<CompiledEdge> edges_;
  std::size_t num_vertices_ = 0;
  std::vector<char> fixed_;
  bool state_dependent_ = false;
  std::optional<BodyTree> static_tree_;
  std::uint64_t uid_ = 0;
  std::vector<int> condition_edges_;
};

/// Two states are equal when every position agrees within `position_tolerance`
/// [m] and every orientation within `orientation_tolerance` [rad].
bool SameState(const State& a, const State& b, double position_tolerance,
               double orientation_tolerance);

}  // namespace gkplan
