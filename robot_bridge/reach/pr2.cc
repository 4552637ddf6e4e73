// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/reach/pr2.h"

#include <numbers>

#include "core/gkgraph/types.h"
#include "core/util/format.h"

namespace gkplan::reach {

Eigen::Isometry3d CalcTorsoPose(const Pr2Stance& stance) {
  if (!stance.X_W_footprint.matrix().allFinite()) throw InvalidArgument("stance.X_W_footprint: not finite");
  if (!(stance.torso_lift >= 0.0 && stance.torso_lift <= kPr2TorsoLiftMax)) {
    throw InvalidArgument(
        Format("stance.torso_lift: {} m, expected within [0, {}] m", stance.torso_lift, kPr2TorsoLiftMax));
  }
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
  X_FT.translation() = Eigen::Vector3d(kPr2BaseToTorsoX, 0.0, kPr2FootprintToBase + kPr2BaseToTorsoZ + stance.torso_lift);
  return stance.X_W_footprint * X_FT;
}

Pr2Stance DefaultPr2Stance() {
  Pr2Stance s;
  s.X_W_footprint = Eigen::Translation3d(kDefaultStanceX, 0.0, 0.0) *
                    Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ());
  s.torso_lift = kDefaultTorsoLift;
  return s;
}

}  // namespace gkplan::reach
