// SPDX-License-Identifier: Apache-2.0
// SIM(x, θ, a): the deterministic simulator of docs/design.md §4.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/gkgraph/gkgraph.h"
#include "core/problem.h"

namespace gkplan {

/// A simulator backend. Implementations are immutable after construction and
/// safe to call from several threads at once.
class Simulator {
 public:
  virtual ~Simulator() = default;
  /// The state after applying `force` (W frame, unit-force units) at vertex
  /// `vertex` of state `x` under mechanism `graph`, written to `*y` (its
  /// storage is reused: the planner calls this millions of times).
  virtual void StepInto(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force,
                        State* y) const = 0;
  State Step(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force) const {
    State y;
    StepInto(graph, x, vertex, force, &y);
    return y;
  }
  /// Checks, once per problem, that this backend can simulate `graph`; `path`
  /// names it in the message (e.g. "candidates[2]"). The default accepts every
  /// valid graph.
  /// @throws InvalidArgument naming the path when the backend cannot.
  virtual void CheckGraph(const GkGraph& graph, const std::string& path) const {}
};

/// A well-formed request for a SIM backend that this binary was built or
/// started without (the handlers answer it with gRPC UNIMPLEMENTED).
class BackendUnavailable : public Unimplemented {
 public:
  using Unimplemented::Unimplemented;
};

/// What a backend factory gets from the problem.
struct SimulatorSettings {
  double step = 0.05;  ///< [m] travel per unit force (ActionSet.step)
};

using SimulatorFactory = std::function<std::unique_ptr<Simulator>(const SimulatorSettings&)>;

/// Registers (or replaces) the factory of `backend`. KINEMATIC is built in;
/// BULLET comes from gkplan_bullet (bullet::RegisterBulletBackend), which the
/// server and the CLI call from main(). Thread-safe.
void RegisterSimulatorBackend(SimBackend backend, SimulatorFactory factory);
/// True when MakeSimulator(backend, ...) would succeed.
bool HasSimulatorBackend(SimBackend backend);
/// A simulator of `backend` for `settings`.
/// @throws BackendUnavailable when no factory is registered for `backend`.
std::unique_ptr<Simulator> MakeSimulator(SimBackend backend, const SimulatorSettings& settings);
/// "KINEMATIC" or "BULLET", as the API spells them.
const char* SimBackendName(SimBackend backend);

/// Quasi-static kinematic backend: the joints of the chain from the fixed body
/// to the action vertex move so that the vertex travels `step` [m] times the
/// component of the force along the motion the joints allow, integrated in
/// sub-steps of at most `max_substep` [m], clamped at limits, modes
/// re-evaluated after every sub-step.
std::unique_ptr<Simulator> MakeKinematicSimulator(double step, double max_substep = 0.005);

/// What a vertex must achieve: |p − anchor| >= distance (a displacement goal,
/// anchor = start position) or |p − anchor| <= distance (a target position).
struct TravelGoal {
  bool displacement = true;
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
  double distance = 0.0;  ///< [m]
};

/// For a mechanism that carries `vertex` through a single joint group hung on
/// the fixed body (static tree), the shortest path [m] the vertex must travel
/// from state `x` to satisfy `goal` within the joint's range (+inf when no
/// reachable configuration does), and the most any one of `forces` can move it
/// per unit step: |f·n| (prismatic) or |f − (f·n)n| (revolute), maximised.
/// A vertex on the fixed body travels 0 if it already satisfies the goal, else
/// +inf. Returns false when the bound is unknown (state-dependent mechanism or
/// a chain of several joints).
bool CalcMinTravel(const GkGraph& graph, const State& x, int vertex, const TravelGoal& goal,
                   const std::vector<Eigen::Vector3d>& forces, double* travel, double* max_rate);

}  // namespace gkplan
