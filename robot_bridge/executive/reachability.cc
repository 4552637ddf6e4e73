// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/reachability.h"

#include <cmath>

#include "core/gkgraph/types.h"
#include "core/util/format.h"

namespace gkplan::executive {

SphereReachability::SphereReachability(const Eigen::Vector3d& shoulder_W, double radius)
    : shoulder_W_(shoulder_W), radius_(radius) {
  if (!(radius > 0.0) || !std::isfinite(radius)) {
    throw InvalidArgument(Format("radius: {} (expected a finite reach > 0 m)", radius));
  }
  if (!shoulder_W.allFinite()) throw InvalidArgument("shoulder_W: not finite");
}

bool SphereReachability::Check(const Eigen::Isometry3d& X_W_hand, std::string* why) const {
  const double d = (X_W_hand.translation() - shoulder_W_).norm();
  if (d <= radius_) return true;
  if (why != nullptr) *why = Format("{} m from the shoulder, beyond the {} m reach", d, radius_);
  return false;
}

}  // namespace gkplan::executive
