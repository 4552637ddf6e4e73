// SPDX-License-Identifier: Apache-2.0
// SimWorld: the simulated robot world of gkplan-simworld, without transport.
// It holds the Bullet truth of a world file (bullet::MechanismWorld),
// executes end-effector commands with the compliant hand, and renders RGB-D
// frames of the world's boxes and markers through SyntheticCamera. The true
// mechanism never leaves it except through the accessors marked for tests
// and logs; a node (DDS) wraps Execute, ee_state and Render.
#pragma once

#include <cstdint>
#include <memory>

#include "bullet/mechanism_world.h"
#include "core/scenarios/world.h"
#include "robot_bridge/simworld/camera.h"

namespace gkplan::simworld {

/// An end-effector command: move the hand's set point by `step` × `force`
/// from the current grasp position.
struct EeCommand {
  std::uint64_t sequence = 0;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< direction and size [unit force, W]
  double step = 0.05;                              ///< [m] per unit force
};

/// What the hand reports after a command.
struct EeState {
  std::uint64_t sequence = 0;  ///< the last command answered (0: none yet)
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();  ///< end-effector (grasp) pose in W
  bool grasped = true;   ///< the hand still holds the grasp vertex
  bool settled = true;   ///< the last command settled before the time cap
  double time = 0.0;     ///< [s] physics time integrated since the start
};

class SimWorld {
 public:
  /// @throws InvalidArgument (paths relative to the world, as ValidateWorld)
  ///   for an invalid world, or one whose truth Bullet cannot model.
  explicit SimWorld(const WorldSpec& world);
  ~SimWorld();
  SimWorld(SimWorld&&) noexcept;
  SimWorld& operator=(SimWorld&&) noexcept;

  /// Executes `command` and returns the achieved end-effector state. While
  /// the hand holds the grasp the object moves as the true mechanism lets it;
  /// once it let go (physics.grasp_break_force) only the hand moves.
  /// @throws InvalidArgument for a non-finite force (path `force`) or a step
  ///   that is not finite and > 0 (path `step`); the world is unchanged.
  EeState Execute(const EeCommand& command);
  /// The end-effector state after the last command.
  const EeState& ee_state() const { return ee_; }
  /// Takes hold of the grasp vertex again where it is now.
  void Regrasp();

  /// Frame `frame_index` of the camera: the scene at the current true state,
  /// noise drawn from (camera.noise_seed, frame_index), so the same world,
  /// commands and index give the same frame.
  RgbdFrame Render(std::uint64_t frame_index) const;
  /// [s] between frames (1 / camera.frame_rate).
  double frame_period() const;
  /// Vertex ids in the order of true_state().
  std::vector<std::string> vertex_ids() const;

  /// For tests and logs only: the true vertex poses now.
  const State& true_state() const;
  /// For tests and logs only: the world with its true mechanism.
  const WorldSpec& world_for_tests() const { return world_; }

 private:
  WorldSpec world_;
  std::unique_ptr<GkGraph> truth_;
  std::unique_ptr<bullet::MechanismWorld> physics_;
  SyntheticCamera camera_;
  int grasp_ = -1;
  EeState ee_;
};

}  // namespace gkplan::simworld
