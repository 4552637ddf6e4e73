// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/true_candidate.h"

#include <cmath>
#include <optional>

#include "robot_bridge/executive/render.h"

namespace gkplan::executive {

std::string TrueCandidateByAxis(const WorldSpec& world, const Problem& problem, const TruthTolerance& tolerance) {
  const std::optional<AxisLine> truth = FirstAxis(world.truth, world.vertices);
  for (const Mechanism& candidate : problem.candidates) {
    const std::optional<AxisLine> axis = FirstAxis(candidate, problem.vertices);
    if (!truth || !axis) {
      if (!truth && !axis) return candidate.name;
      continue;
    }
    if (truth->revolute != axis->revolute) continue;
    const Eigen::Vector3d a = truth->axis_W.normalized();
    if (std::abs(a.dot(axis->axis_W.normalized())) < std::cos(tolerance.axis_angle)) continue;
    if (truth->revolute && (axis->point_W - truth->point_W).cross(a).norm() > tolerance.point_distance) continue;
    return candidate.name;
  }
  return {};
}

}  // namespace gkplan::executive
