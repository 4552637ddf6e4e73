// SPDX-License-Identifier: Apache-2.0
// A GK-Graph mechanism simulated in Bullet (docs/design.md §4, the bullet backend),
// and the BULLET backend of SIM. Bullet stays inside bullet/*.cc: this header
// speaks core types only.
//
// The multibody: the fixed body is the base; every other rigid body (vertices
// glued by rigid edges, core/gkgraph/body_tree.h) is a link, hung on its
// parent body by a prismatic or revolute Bullet joint with a limit constraint
// and a friction motor. Bodies are nominal: each moving body has mass
// `body_mass` at the centroid of its vertices and an isotropic inertia. A
// state-dependent edge is a joint whose limits collapse to its current
// coordinate while its active mode is rigid: the latch holds the hinge until
// the handle has turned, re-evaluated after every physics step.
//
// The hand is compliant (Cartesian impedance, as a PR2 arm in its usual
// controller): Push moves the hand's set point from the current position of
// the grasped vertex by step × f, and a spring-damper force
// F = K (set point − p) − D ṗ pulls the vertex there. The world integrates
// with a fixed time step, single-threaded, until every vertex is slower than
// `settle_speed` for 10 consecutive steps or `max_settle_time` has passed.
// Same mechanism, state and pushes give the same states, bit for bit.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/gkgraph/gkgraph.h"
#include "core/scenarios/world.h"
#include "core/sim/simulator.h"

namespace gkplan::bullet {

/// What one push achieved.
struct PushResult {
  State state;                 ///< X_WV of every vertex after the push
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();  ///< the pushed vertex after the push
  Eigen::Vector3d hand_force = Eigen::Vector3d::Zero();    ///< [N] last force the hand applied, W
  Eigen::Vector3d set_point = Eigen::Vector3d::Zero();     ///< [m] the hand's set point, W
  int steps = 0;               ///< physics steps integrated
  bool settled = true;         ///< false when max_settle_time ran out first
  bool released = false;       ///< the hand let go (|force| > grasp_break_force)
};

/// Checks that Bullet can model `graph`: every edge's articulated modes must
/// share one joint (type, axis and, for a hinge, axis line; limits may
/// differ), since a Bullet link has one joint whose limits the modes switch.
/// @throws InvalidArgument naming `path`.edges[e].modes[m].joint.
void CheckMechanism(const GkGraph& graph, const std::string& path);

class MechanismWorld {
 public:
  /// Builds the multibody of `graph` in state `x` (one pose per vertex).
  /// `graph` must outlive the world.
  /// @throws InvalidArgument when CheckMechanism fails, when `x` has the wrong
  ///   size, or when the articulated joints do not form a tree of bodies
  ///   rooted at the fixed body in `x`.
  MechanismWorld(const GkGraph& graph, const State& x, const PhysicsSpec& physics);
  ~MechanismWorld();
  MechanismWorld(MechanismWorld&&) noexcept;
  MechanismWorld& operator=(MechanismWorld&&) noexcept;

  /// Moves the hand's set point by `step` [m] × `force` [unit force, W] from
  /// the current position of `vertex` and integrates until the mechanism
  /// settles (or the time cap). A vertex on the fixed body does not move.
  PushResult Push(int vertex, const Eigen::Vector3d& force, double step);

  /// The vertex poses now.
  const State& state() const;
  /// Bullet joint coordinates of the links [m or rad], measured from the
  /// build state (for tests and logs).
  std::vector<double> joint_positions() const;
  /// Moving bodies (Bullet links).
  int num_links() const;
  /// Seconds of physics integrated since construction.
  double time() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The BULLET SIM backend: every StepInto builds the candidate's
/// MechanismWorld in state x and pushes the action vertex by `step` × force.
/// A state whose articulated joints form no tree stays where it is (as with
/// the kinematic backend). Thread-safe: calls share nothing.
std::unique_ptr<Simulator> MakeBulletSimulator(double step, const PhysicsSpec& physics = {});

/// Registers MakeBulletSimulator with core's backend registry (SimBackend::
/// kBullet), so that requests with options.sim = BULLET plan, simulate and
/// update beliefs in Bullet. Call once from main() of a binary that links
/// gkplan_bullet; calling again replaces the physics.
void RegisterBulletBackend(const PhysicsSpec& physics = {});

}  // namespace gkplan::bullet
