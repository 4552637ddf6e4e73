// SPDX-License-Identifier: Apache-2.0
// SIM(x, θ, a): the deterministic simulator of DESIGN.md §4.
#pragma once

#include <memory>

#include "core/gkgraph/gkgraph.h"

namespace gkplan {

/// A simulator backend. Implementations are immutable after construction and
/// safe to call from several threads at once.
class Simulator {
 public:
  virtual ~Simulator() = default;
  /// The state after applying `force` (W frame, unit-force units) at vertex
  /// `vertex` of state `x` under mechanism `graph`.
  virtual State Step(const GkGraph& graph, const State& x, int vertex,
                     const Eigen::Vector3d& force) const = 0;
};

/// Quasi-static kinematic backend: the joints of the chain from the fixed body
/// to the action vertex move so that the vertex travels `step` [m] times the
/// component of the force along the motion the joints allow, integrated in
/// sub-steps of at most `max_substep` [m], clamped at limits, modes
/// re-evaluated after every sub-step.
std::unique_ptr<Simulator> MakeKinematicSimulator(double step, double max_substep = 0.005);

}  // namespace gkplan
