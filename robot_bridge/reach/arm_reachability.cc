// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/reach/arm_reachability.h"

#include <utility>

namespace gkplan::reach {

Eigen::Isometry3d HandPoseAtGrasp(const Eigen::Isometry3d& X_WV) {
  // Columns: the hand's x, y, z in V.
  Eigen::Matrix3d R_VH;
  R_VH.col(0) = -Eigen::Vector3d::UnitZ();
  R_VH.col(1) = Eigen::Vector3d::UnitY();
  R_VH.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d X_VH = Eigen::Isometry3d::Identity();
  X_VH.linear() = R_VH;
  return X_WV * X_VH;
}

ArmReachability::ArmReachability(ArmModel model, IkOptions options)
    : model_(std::move(model)), options_(options) {
  // Solve checks them on every call; checking here reports a bad
  // configuration when the bridge starts, not at the first hand pose.
  ValidateIkOptions(options_);
}

bool ArmReachability::Check(const Eigen::Isometry3d& X_W_hand, std::string* why) {
  Reach r = model_.Solve(X_W_hand, seed_, options_);
  if (r.reachable) {
    seed_.q = r.q;
  } else if (why != nullptr) {
    *why = r.message;
  }
  last_ = std::move(r);
  return last_->reachable;
}

}  // namespace gkplan::reach
