// SPDX-License-Identifier: Apache-2.0
// Reachability (robot_bridge/reach/reachability.h) answered by an ArmModel's
// inverse kinematics, and the hand pose that grasps a GK-Graph vertex.
//
// Frames: W the world; V a grasp vertex (core/scenarios: +z out of the
// surface); H the hand's tool frame (+x the approach direction, the fingers
// closing along y). X_AB is the pose of B in A; metres and radians.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "robot_bridge/reach/arm_model.h"
#include "robot_bridge/reach/reachability.h"

namespace gkplan::reach {

/// X_WH of a hand grasping vertex V: the tool frame at the vertex's origin,
/// approaching along −z_V (into the surface), fingers closing along y_V (for
/// a front-face vertex of the bundled scenarios, W +z: a horizontal bar is
/// pinched from above and below). Turning the hand about its approach axis
/// (a vertical bar) is the wrist roll, a continuous joint whose axis is the
/// approach axis, so it changes the joint vector but never the answer.
Eigen::Isometry3d HandPoseAtGrasp(const Eigen::Isometry3d& X_WV);

/// Checks hand poses with the arm's IK. Each reachable answer's joint vector
/// seeds the next query, so a sequence of nearby poses (a hand following a
/// handle) gets a continuous joint path. Default options: orientation kFull,
/// because a hand that pulls a handle keeps the orientation of its grasp;
/// kPositionOnly is for a grip that lets the hand turn freely about the
/// handle (docs/reachability.md).
class ArmReachability : public Reachability {
 public:
  /// @throws InvalidArgument when `options` are out of range (as ArmModel::Solve).
  explicit ArmReachability(ArmModel model, IkOptions options = {});

  /// True when the arm reaches X_W_hand within the options' tolerances and
  /// joint limits; otherwise `*why` (if not null) gets the solver's message,
  /// naming the pose and what failed.
  /// @throws InvalidArgument when X_W_hand is not finite or not a rigid pose.
  bool Check(const Eigen::Isometry3d& X_W_hand, std::string* why) override;

  /// The full answer of the last Check (empty before the first).
  const std::optional<Reach>& last() const { return last_; }
  /// Forgets the previous solution: the next Check starts from the default seeds.
  void ResetSeed() { seed_.q.resize(0); }

  const ArmModel& model() const { return model_; }
  const IkOptions& options() const { return options_; }

 private:
  ArmModel model_;
  IkOptions options_;
  Seed seed_;
  std::optional<Reach> last_;
};

}  // namespace gkplan::reach
