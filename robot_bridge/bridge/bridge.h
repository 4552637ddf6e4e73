// SPDX-License-Identifier: Apache-2.0
// gkplan-bridge as a library: the executive (Algorithm 3, docs/design.md §6)
// over DDS (DdsWorld) with the remote planner, the arm's reachability and the
// episode status topic. docs/episode.md describes the node, its flags and
// its exit codes.
#pragma once

#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/remote_planner.h"

namespace gkplan::bridge {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;   ///< an internal failure (a DDS error)
inline constexpr int kExitBadInput = 2;  ///< a bad flag, an unreadable file
inline constexpr int kExitStopped = 3;   ///< the episode stopped with a reason

/// Default BridgeOptions::max_expansions (docs/episode.md "gkplan-bridge").
inline constexpr std::uint64_t kDefaultBridgeExpansions = 10000;

struct BridgeOptions {
  std::uint32_t domain_id = 0;
  std::string dds_config;  ///< Cyclone XML; empty = $CYCLONEDDS_URI
  executive::RemotePlannerOptions planner;
  /// How long to wait for rt/gkplan/candidates (transient-local).
  std::chrono::milliseconds candidates_timeout{60000};
  std::chrono::milliseconds state_timeout{20000};  ///< per command, for its ee_state
  int max_actions = 60;
  /// [m] The executive's goal margin from the first plan
  /// (executive::ExecutiveOptions::initial_goal_margin).
  double initial_goal_margin = executive::ExecutiveOptions{}.initial_goal_margin;
  /// [m] per unit force of every command; 0 = the candidate set's own step.
  double step = 0.0;
  /// Cap on the belief-state expansions of every plan, written into the
  /// problem's options (problem.options.max_expansions; the smaller one wins
  /// when the set has its own). A capped plan comes back BUDGET_EXHAUSTED with
  /// the best policy so far: the executive runs it and replans where it ends
  /// (a frontier node). It keeps plans of large candidate sets (a latched door
  /// with its plain twins, 11 candidates) within the call's deadline. 0 = the
  /// set's own cap (else the server's).
  std::uint64_t max_expansions = kDefaultBridgeExpansions;
  /// When the candidate set has no locked (all-rigid) candidate, one named
  /// "locked" is added with this prior (the others scaled by 1 − p), so that
  /// a door that does not move ends as "cannot open" rather than "no
  /// candidate explains it". `gkplan-perception node` publishes its own
  /// (--locked-prior there); a set that has one gets no second. 0 = never; < 1.
  double locked_prior = 0.1;
  /// The arm: empty = every pose is reachable.
  std::string robot_urdf;
  /// What the arm must match of each commanded hand pose: "full" or
  /// "position-only" (reach/arm_model.h OrientationMode).
  std::string orientation = "position-only";
  /// PR2 stance (reach/pr2.h): base footprint x, y [m], yaw [rad], torso lift [m].
  double stance_x = 0.75, stance_y = 0.0, stance_yaw = 3.14159265358979323846, torso_lift = 0.2;
  /// Directory of the report (episode.json, belief.svg/png, path.svg/png); empty = none.
  std::string report_dir;
  /// Request ids are "<robot>-plan-<k>".
  std::string robot = "bridge";
  /// Set (e.g. by SIGTERM) to stop: the running command or plan is abandoned
  /// and the episode stops with a world error "stopped: ...". Must outlive Run.
  const std::atomic<bool>* stop = nullptr;
};

/// The name of the first candidate of `problem` whose every mode is rigid
/// (a locked door), or "" when there is none.
std::string RigidCandidate(const Problem& problem);

/// Adds the all-rigid candidate "locked" (edges of the first candidate, every
/// mode rigid) with prior `prior` when no candidate of `problem` is all rigid;
/// returns whether it did. The belief (uniform when empty) is scaled by 1 − prior.
/// @throws InvalidArgument (path `--locked-prior`) unless 0 <= prior < 1.
bool AddLockedCandidate(Problem& problem, double prior);

/// Runs one episode and returns the exit code (kExit*). Progress and the
/// outcome go to stderr as one line each and to rt/gkplan/episode/status.
/// @throws InvalidArgument naming the flag for unusable options (an
///   unreadable URDF, a bad stance, a bad DDS configuration).
int RunBridge(const BridgeOptions& options);

}  // namespace gkplan::bridge
