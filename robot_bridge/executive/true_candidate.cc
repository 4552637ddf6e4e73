// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/true_candidate.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace gkplan::executive {

std::optional<AxisLine> DoorAxis(const Mechanism& mechanism, const std::vector<Vertex>& vertices) {
  std::set<std::string> read;  // edges some condition reads: latch handles
  for (const Edge& e : mechanism.edges) {
    for (const EdgeMode& mode : e.modes) {
      for (const Condition& c : mode.when) read.insert(c.edge);
    }
  }
  return FirstAxis(mechanism, vertices, read);
}

bool IsLatched(const Mechanism& mechanism) {
  for (const Edge& e : mechanism.edges) {
    for (const EdgeMode& mode : e.modes) {
      if (!mode.when.empty()) return true;
    }
  }
  return false;
}

std::string TrueCandidateByAxis(const WorldSpec& world, const Problem& problem, const TruthTolerance& tolerance) {
  const std::optional<AxisLine> truth = DoorAxis(world.truth, world.vertices);
  const bool latched = IsLatched(world.truth);
  for (const Mechanism& candidate : problem.candidates) {
    const std::optional<AxisLine> axis = DoorAxis(candidate, problem.vertices);
    if (!truth || !axis) {
      if (!truth && !axis) return candidate.name;
      continue;
    }
    if (IsLatched(candidate) != latched || truth->revolute != axis->revolute) continue;
    const Eigen::Vector3d a = truth->axis_W.normalized();
    if (std::abs(a.dot(axis->axis_W.normalized())) < std::cos(tolerance.axis_angle)) continue;
    if (truth->revolute && (axis->point_W - truth->point_W).cross(a).norm() > tolerance.point_distance) continue;
    return candidate.name;
  }
  return {};
}

}  // namespace gkplan::executive
