// SPDX-License-Identifier: Apache-2.0
// The question the executive asks before it commands a hand pose: can the
// robot's arm put its hand there? (The paper's first failure mode: a plan the
// arm cannot follow because its kinematics were ignored; docs/design.md §9.)
// The one Reachability interface: the executive (robot_bridge/executive)
// calls it, the KDL arm model (arm_reachability.h) and the simple models
// below implement it.
#pragma once

#include <Eigen/Geometry>
#include <string>

namespace gkplan::reach {

/// Answers whether a hand pose is reachable. Implementations may keep state
/// between calls (e.g. the last joint solution, to seed the next one), so
/// Check is not const, one object serves one caller, and Check is not safe to
/// call concurrently.
class Reachability {
 public:
  virtual ~Reachability() = default;

  /// True when the hand can be placed at X_W_hand (the pose of the hand's
  /// grasp frame in the world W; metres). When false and `why` is not null,
  /// `*why` says what is out of reach and by how much; when true, `*why` is
  /// left unchanged.
  virtual bool Check(const Eigen::Isometry3d& X_W_hand, std::string* why) = 0;
};

/// Everything is reachable: the executive's default.
class AlwaysReachable final : public Reachability {
 public:
  bool Check(const Eigen::Isometry3d& /*X_W_hand*/, std::string* /*why*/) override { return true; }
};

/// The crudest arm model: the hand reaches every pose whose position lies
/// within `radius` [m] of `shoulder_W` (W frame [m]), in any orientation.
class SphereReachability final : public Reachability {
 public:
  /// @throws InvalidArgument (path `radius`) unless radius > 0 and finite,
  ///   (path `shoulder_W`) unless the shoulder is finite.
  SphereReachability(const Eigen::Vector3d& shoulder_W, double radius);
  bool Check(const Eigen::Isometry3d& X_W_hand, std::string* why) override;

 private:
  Eigen::Vector3d shoulder_W_;
  double radius_;
};

/// Another model asked about a frame held at a fixed offset: Check(X_WG) asks
/// `inner` about X_WG · X_GH. For a caller whose poses are those of a grasp
/// frame G (the executive commands the grasp vertex's frame) and an arm whose
/// tool frame H holds G rigidly, X_GH being the tool frame in G (for the
/// bundled grasp vertices HandPoseAtGrasp's offset, arm_reachability.h).
/// `inner` must outlive this object; its messages pass through unchanged.
class OffsetReachability final : public Reachability {
 public:
  /// @throws InvalidArgument (path `X_GH`) unless X_GH is finite and rigid.
  OffsetReachability(Reachability& inner, const Eigen::Isometry3d& X_GH);
  bool Check(const Eigen::Isometry3d& X_WG, std::string* why) override;

  const Eigen::Isometry3d& X_GH() const { return X_GH_; }

 private:
  Reachability& inner_;
  Eigen::Isometry3d X_GH_;
};

}  // namespace gkplan::reach
