// SPDX-License-Identifier: Apache-2.0
// Where the PR2 arm of deploy/robots/pr2_arm.urdf is mounted: the robot's
// base footprint on the floor and its torso height give X_W_torso, the pose
// of the chain's base link (torso_lift_link) that ArmModel::Load takes.
//
// Frames: W the world (z up); F the PR2's base_footprint (on the floor, x
// forward, y left, z up); T the torso_lift_link. Offsets from the PR2's
// published description (pr2_description: base_v0, robots/pr2.urdf.xacro,
// torso_v0). Lengths in metres, angles in radians.
#pragma once

#include <Eigen/Geometry>

namespace gkplan::reach {

inline constexpr double kPr2FootprintToBase = 0.051;      ///< [m] base_link above base_footprint
inline constexpr double kPr2BaseToTorsoX = -0.05;         ///< [m] torso_lift_link behind base_link at lift 0
inline constexpr double kPr2BaseToTorsoZ = 0.739675;      ///< [m] torso_lift_link above base_link at lift 0
inline constexpr double kPr2TorsoLiftMax = 0.33;          ///< [m] travel of torso_lift_joint, from 0
inline constexpr double kPr2BaseHalfWidth = 0.325;        ///< [m] half the base's 0.65 m square footprint
inline constexpr char kPr2ArmBaseLink[] = "torso_lift_link";
inline constexpr char kPr2ArmTipLink[] = "tool_frame";

/// Where a PR2 stands and how high its torso is.
struct Pr2Stance {
  Eigen::Isometry3d X_W_footprint = Eigen::Isometry3d::Identity();  ///< base_footprint in W
  double torso_lift = 0.0;  ///< [m] torso_lift_joint, in [0, kPr2TorsoLiftMax]
};

/// X_WT: the torso_lift_link's pose in W for `stance`.
/// @throws InvalidArgument naming "stance.torso_lift" when it is outside
///   [0, kPr2TorsoLiftMax], and "stance.X_W_footprint" when it is not finite.
Eigen::Isometry3d CalcTorsoPose(const Pr2Stance& stance);

/// A PR2 facing the bundled objects (core/scenarios): the base footprint at
/// W (x, y) = (kDefaultStanceX, 0) on the floor, turned to face −x (yaw = π),
/// torso raised by kDefaultTorsoLift. docs/reachability.md explains the numbers.
Pr2Stance DefaultPr2Stance();

inline constexpr double kDefaultStanceX = 0.75;     ///< [m] footprint centre in front of the object's face x = 0
inline constexpr double kDefaultTorsoLift = 0.2;   ///< [m]

}  // namespace gkplan::reach
