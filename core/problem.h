// SPDX-License-Identifier: Apache-2.0
// A planning problem: the core-side twin of gkplan.v1.PlanningProblem
// (docs/api.md). Conversion from protobuf lives in proto/convert only.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/gkgraph/types.h"

namespace gkplan {

struct Goal {
  enum class Kind { kDisplacement, kTarget };
  std::string vertex;
  Kind kind = Kind::kDisplacement;
  double displacement = 0.0;  ///< [m] move at least this far from the start
  /// Displacement goals: measured from this point in W [m] instead of the goal
  /// vertex's position in the problem's vertices (a replan mid-episode keeps
  /// the episode's start as the origin).
  std::optional<Eigen::Vector3d> origin;
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();  ///< X_WG
  double position_tolerance = 0.01;    ///< [m]
  double orientation_tolerance = 3.2;  ///< [rad]; > π means "any orientation"
};

struct ActionSet {
  std::string vertex;  ///< where forces apply; empty = the goal vertex
  std::uint32_t sphere_samples = 20;  ///< used when `forces` is empty
  std::vector<Eigen::Vector3d> forces;  ///< explicit forces in W [unit force]
  double step = 0.05;  ///< [m] travel of the vertex per unit force along its allowed motion
};

struct CostModel {
  double per_action = 1.0;
  double per_meter = 0.0;  ///< [1/m] times the distance the action vertex moved
};

enum class SolverKind { kLaoStar, kValueIteration };
enum class SimBackend { kKinematic, kBullet };

struct PlannerOptions {
  SolverKind solver = SolverKind::kLaoStar;
  SimBackend sim = SimBackend::kKinematic;
  double epsilon = 1e-6;            ///< Bellman residual for convergence
  std::uint64_t max_expansions = 0;  ///< 0 = kDefaultMaxExpansions
  double dead_end_cost = 1000.0;    ///< cost of a state from which the goal is given up
  double state_tolerance = 1e-3;    ///< [m] two states are equal within this
  double orientation_tolerance = 0.5 * 3.14159265358979323846 / 180.0;  ///< [rad]
};

inline constexpr std::uint64_t kDefaultMaxExpansions = 200000;
inline constexpr std::size_t kMaxCandidates = 64;
/// [m] the most one action may move its vertex: actions.step × |force|. The
/// kinematic SIM moves in sub-steps of 5 mm, so this bounds one SIM call to
/// 2,000 of them (articulated objects travel well under a metre).
inline constexpr double kMaxActionTravel = 10.0;
/// The most joints any candidate may put between the fixed body and the
/// action vertex (GkGraph::CalcMaxChainLength): the kinematic SIM solves the
/// chain's Jacobian in buffers of this many columns (articulated objects have
/// one or two joints on a chain).
inline constexpr int kMaxChainJoints = 8;

struct Problem {
  std::vector<Vertex> vertices;
  std::vector<Mechanism> candidates;
  std::vector<double> belief;  ///< one per candidate; empty = uniform
  Goal goal;
  ActionSet actions;
  CostModel cost;
  PlannerOptions options;
};

/// `n` unit vectors spread uniformly on the sphere: the deterministic
/// spherical Fibonacci set. The same n always gives the same forces.
std::vector<Eigen::Vector3d> SphereForces(std::uint32_t n);

/// The forces of an action set, in action-index order.
std::vector<Eigen::Vector3d> ResolveForces(const ActionSet& actions);

/// Checks a force to apply with actions.step = `step` [m per unit force]
/// (itself already checked finite and > 0): finite components, and step ×
/// |force| at most kMaxActionTravel.
/// @throws InvalidArgument naming `path`, the force, the travel and the limit.
void CheckActionForce(const Eigen::Vector3d& force, double step, const std::string& path);

}  // namespace gkplan
