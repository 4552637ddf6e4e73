// SPDX-License-Identifier: Apache-2.0
// The question the executive asks before it commands a hand pose: can the
// robot's arm put its hand there? (The paper's first failure mode: a plan the
// arm cannot follow because its kinematics were ignored.)
#pragma once

#include <Eigen/Geometry>
#include <string>

namespace gkplan::reach {

/// Answers whether a hand pose is reachable. Implementations may keep state
/// between calls (e.g. the last joint solution, to seed the next one), so one
/// object serves one caller; Check is not safe to call concurrently.
class Reachability {
 public:
  virtual ~Reachability() = default;

  /// True when the hand can be placed at X_W_hand (the pose of the hand's
  /// grasp frame in the world W; metres). When false and `why` is not null,
  /// `*why` says what is out of reach and by how much; when true, `*why` is
  /// left unchanged.
  virtual bool Check(const Eigen::Isometry3d& X_W_hand, std::string* why) = 0;
};

}  // namespace gkplan::reach
