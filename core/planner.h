// SPDX-License-Identifier: Apache-2.0
// The core façade: validate, plan, simulate, update a belief. No I/O.
#pragma once

#include <cstdint>
#include <vector>

#include "core/belief/belief.h"
#include "core/problem.h"
#include "core/solvers/policy.h"
#include "core/solvers/termination.h"

namespace gkplan {

/// Checks everything docs/design.md §3 and docs/api.md require of a problem.
/// @throws InvalidArgument naming the field path (relative to the problem, e.g.
///   `candidates[2].edges[0].modes[0].joint.axis`), the value and what was
///   expected.
/// @throws Unimplemented when an otherwise valid problem names a simulator
///   backend this build lacks (`options.sim` = BULLET).
void ValidateProblem(const Problem& problem);

/// Plans a policy for `problem` with the solver its options name (LAO* by
/// default). Stops early when `termination` says so (status
/// kBudgetExhausted or kCancelled, best policy so far). The problem's own
/// `options.max_expansions` (or kDefaultMaxExpansions) also caps the search.
/// @throws InvalidArgument for an invalid problem; Unimplemented as ValidateProblem.
PlanResult Plan(const Problem& problem, const Termination& termination = {});

/// SIM(x, θ, a) for one candidate from the problem's vertices.
/// @throws InvalidArgument for an invalid problem or candidate index;
///   Unimplemented as ValidateProblem.
State Simulate(const Problem& problem, std::uint32_t candidate, const Eigen::Vector3d& force);

/// Eq. 4: b'(θ) ∝ N(z | SIM(x, θ, a), Σ) b(θ), in log space over the observed
/// vertices. `position_sigma` [m], `orientation_sigma` [rad].
/// @throws InvalidArgument for an invalid problem, an unknown observed vertex
///   (path `observed[k].id`), a non-finite force (path `force`) or a
///   non-positive sigma; Unimplemented as ValidateProblem.
BeliefUpdate UpdateBelief(const Problem& problem, const Eigen::Vector3d& force,
                          const std::vector<Observation>& observed, double position_sigma = 0.01,
                          double orientation_sigma = 0.05);

/// The force of action `index` of the problem's action set.
/// @throws InvalidArgument when `index` is out of range (path `action`).
Eigen::Vector3d ActionForce(const Problem& problem, std::uint32_t index);

}  // namespace gkplan
