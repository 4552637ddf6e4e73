// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/reach/reachability.h"

#include <cmath>

#include "core/gkgraph/types.h"
#include "core/util/format.h"

namespace gkplan::reach {

SphereReachability::SphereReachability(const Eigen::Vector3d& shoulder_W, double radius)
    : shoulder_W_(shoulder_W), radius_(radius) {
  if (!(radius > 0.0) || !std::isfinite(radius)) {
    throw InvalidArgument(Format("radius: {} (expected a finite reach > 0 m)", radius));
  }
  if (!shoulder_W.allFinite()) throw InvalidArgument("shoulder_W: not finite");
}

bool SphereReachability::Check(const Eigen::Isometry3d& X_W_hand, std::string* why) {
  const double d = (X_W_hand.translation() - shoulder_W_).norm();
  if (d <= radius_) return true;
  if (why != nullptr) *why = Format("{} m from the shoulder, beyond the {} m reach", d, radius_);
  return false;
}

OffsetReachability::OffsetReachability(Reachability& inner, const Eigen::Isometry3d& X_GH)
    : inner_(inner), X_GH_(X_GH) {
  if (!X_GH.matrix().allFinite()) throw InvalidArgument("X_GH: not finite");
  const Eigen::Matrix3d R = X_GH.linear();
  if (!(R.transpose() * R).isIdentity(1e-6) || !(R.determinant() > 0.0)) {
    throw InvalidArgument(Format("X_GH: not a rigid pose (det R = {}, expected a rotation)", R.determinant()));
  }
}

bool OffsetReachability::Check(const Eigen::Isometry3d& X_WG, std::string* why) {
  return inner_.Check(X_WG * X_GH_, why);
}

}  // namespace gkplan::reach
