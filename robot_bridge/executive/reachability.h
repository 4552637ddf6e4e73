// SPDX-License-Identifier: Apache-2.0
// Can the arm put its hand there? (DESIGN.md §9, the paper's failure mode 1.)
// The executive asks before every command; the arm-IK model (KDL) implements
// it for a real arm.
#pragma once

#include <Eigen/Geometry>
#include <string>

namespace gkplan::executive {

class Reachability {
 public:
  virtual ~Reachability() = default;
  /// True when the hand can reach pose `X_W_hand` (W frame). When false,
  /// `*why` (if not null) says why, e.g. "0.93 m from the shoulder, beyond
  /// the 0.85 m reach".
  virtual bool Check(const Eigen::Isometry3d& X_W_hand, std::string* why) const = 0;
};

/// Everything is reachable: the executive's default.
class AlwaysReachable final : public Reachability {
 public:
  bool Check(const Eigen::Isometry3d& X_W_hand, std::string* why) const override { return true; }
};

/// The crudest arm model: the hand reaches every pose whose position lies
/// within `radius` [m] of `shoulder_W` (W frame [m]), in any orientation.
class SphereReachability final : public Reachability {
 public:
  /// @throws InvalidArgument (path `radius`) unless radius > 0 and finite.
  SphereReachability(const Eigen::Vector3d& shoulder_W, double radius);
  bool Check(const Eigen::Isometry3d& X_W_hand, std::string* why) const override;

 private:
  Eigen::Vector3d shoulder_W_;
  double radius_;
};

}  // namespace gkplan::executive
