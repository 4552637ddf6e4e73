// SPDX-License-Identifier: Apache-2.0
// Rigid bodies and the tree of joints between them, for one GK-Graph state.
#pragma once

#include <vector>

#include "core/gkgraph/types.h"

namespace gkplan {

/// One edge of a joint group; `sigma` maps the group's coordinate change to
/// this edge's: dq_edge = sigma * dq_group.
struct JointMember {
  int edge = -1;
  int mode = -1;
  double sigma = 1.0;
};

/// The articulated edges between one parent body and one child body. Parallel
/// edges that agree (same type, same world axis) move together; members[0] is
/// the representative whose frame defines the axis.
struct JointGroup {
  std::vector<JointMember> members;
  JointType type = JointType::kRigid;
  int parent_body = -1;
  int child_body = -1;
  /// +1 when the child body holds the representative edge's `to` vertex, so a
  /// positive coordinate change moves the child by +q about/along the axis.
  int sign = 1;
};

struct BodyTree {
  std::vector<int> body_of_vertex;
  int num_bodies = 0;
  int world_body = 0;
  std::vector<int> parent_group;  ///< per body; -1 for the world body
  std::vector<JointGroup> groups;
  std::vector<std::vector<int>> subtree_vertices;  ///< per group: vertices it moves
};

enum class TreeError { kNone, kDisconnected, kCycle };

struct BodyTreeResult {
  BodyTree tree;
  TreeError error = TreeError::kNone;
  int culprit_vertex = -1;  ///< kDisconnected: a vertex not connected to a fixed vertex
  int culprit_edge = -1;    ///< kCycle: an edge that closes a loop of bodies
};

}  // namespace gkplan
