// SPDX-License-Identifier: Apache-2.0
// The robot and its camera as the executive sees them (docs/design.md §1): observe
// the markers and the hand, execute one end-effector command. Implemented by
// the in-process kinematic world (kinematic_world.h), the Bullet simulated
// world and the DDS bridge to a real robot.
//
// Frames: W is the world; X_WV the pose of vertex V in W; X_WE the pose of the
// end effector E in W (while grasped it is the grasp vertex's pose).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gkplan::executive {

/// One GK-Graph vertex (a marker, or the grasp point) as the camera saw it.
struct VertexObservation {
  std::string id;
  Eigen::Isometry3d X_WV = Eigen::Isometry3d::Identity();  ///< meaningful only when `visible`
  bool visible = true;  ///< false: out of view or occluded in this observation
};

struct WorldObservation {
  /// The command this observation answers (EeCommand::seq); 0 for an
  /// observation taken before any command.
  std::uint64_t seq = 0;
  std::vector<VertexObservation> vertices;
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();  ///< end-effector pose
  bool grasped = true;  ///< the hand holds the grasp point
};

/// "Push the grasp point with `force`": the hand's set point moves by
/// `step` × `force` [m] and the world settles.
struct EeCommand {
  std::uint64_t seq = 0;  ///< increases by one per command, starting at 1
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< W frame [unit force]
  double step = 0.05;  ///< [m] travel per unit force along the motion the object allows
};

/// A world that cannot answer (a dropped link, a controller fault). The
/// executive stops with the message.
class WorldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class World {
 public:
  virtual ~World() = default;
  /// What the camera and the arm see now.
  /// @throws WorldError when the world cannot be observed.
  virtual WorldObservation Observe() = 0;
  /// Executes `command` and returns the observation after it settled, with
  /// `seq` = `command.seq`.
  /// @throws WorldError when the command cannot be executed.
  virtual WorldObservation Execute(const EeCommand& command) = 0;
};

}  // namespace gkplan::executive
