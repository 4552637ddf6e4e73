// SPDX-License-Identifier: Apache-2.0
// The strategies of the efficiency study (docs/study.md) as executive
// Planners: each turns the executive's plan request (the observed state, the
// candidates, the posterior) into the policy its strategy would follow, and
// leaves every belief update to the planner it wraps. The executive's loop
// (RunEpisode) is the same for all of them: only how a plan is made differs.
//
//   gkplan           LAO* on the belief MDP (the paper's method), unchanged.
//   value-iteration  the same belief MDP solved by value iteration over every
//                    reachable belief state: the same policies, what LAO*'s
//                    pruning saves.
//   most-likely      plan as if the currently most likely candidate were
//                    true (the next most likely when the goal cannot be
//                    reached under it); the executive replans when surprised.
//   identify-first   actions that minimise the expected entropy of the belief
//                    until one candidate has `identify_threshold`, then plan
//                    for that one. Its entropy steps run in this process and
//                    count their thread's CPU time as planning time.
//   oracle           the true candidate known from the start.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/problem.h"
#include "robot_bridge/executive/planner.h"

namespace gkplan::study {

enum class Strategy { kGkplan, kValueIteration, kMostLikely, kIdentifyFirst, kOracle };

/// "gkplan", "value-iteration", "most-likely", "identify-first", "oracle":
/// the names in the study's files.
const char* ToString(Strategy strategy);

/// Every strategy, in the order above.
std::vector<Strategy> AllStrategies();

/// The strategy named `name` (as ToString spells it).
/// @throws InvalidArgument naming `path`, the value and the known names.
Strategy ParseStrategy(std::string_view name, std::string_view path);

struct StrategyOptions {
  /// Cap on belief-state expansions per plan, written into each request's
  /// `options.max_expansions` (so it holds for a remote planner too); 0 = the
  /// planner's default.
  std::uint64_t max_expansions = 20000;
  /// identify-first: the belief a candidate must reach before it is planned
  /// for, in (0, 1].
  double identify_threshold = 0.95;
  /// identify-first: Σ_motion of the observation model [m], [rad]; the
  /// executive's (ExecutiveOptions::position_sigma, orientation_sigma).
  double position_sigma = 0.01;
  double orientation_sigma = 0.05;
  /// oracle: the index of the true candidate in the problem's candidates.
  int oracle_candidate = -1;
};

/// A Planner that plans as `strategy` does. Plans (LAO* or value iteration)
/// and every UpdateBelief go to `inner`, which must outlive the result.
/// @throws InvalidArgument (path `oracle_candidate`) for the oracle without a
///   candidate index >= 0, or (path `identify_threshold`) for a threshold
///   outside (0, 1].
std::unique_ptr<executive::Planner> MakeStrategyPlanner(Strategy strategy, executive::Planner& inner,
                                                        const StrategyOptions& options);

/// The CPU time the calling thread has used [ms]
/// (CLOCK_THREAD_CPUTIME_ID): unlike the wall clock, it does not grow while
/// the thread waits for a core on a loaded machine.
double ThreadCpuMs();

/// A Planner around `inner` that sets each plan's `stats.planning_ms` to the
/// CPU time [ms] the calling thread spent in `inner.Plan` (ThreadCpuMs
/// before and after). Right for a planner that plans in the calling thread
/// and starts no threads of its own, as executive::InProcessPlanner does;
/// not for a remote one (its time is the server's). UpdateBelief goes to
/// `inner` unchanged. `inner` must outlive the result.
std::unique_ptr<executive::Planner> MakeThreadCpuTimedPlanner(executive::Planner& inner);

/// Shannon entropy of a belief [nats]; zero entries add nothing.
double Entropy(const std::vector<double>& belief);

/// The expected entropy [nats] of the posterior after each action of
/// `problem`'s action set, from `problem`'s state and belief: every candidate
/// with belief > 0 is simulated (the problem's SIM); candidates whose
/// predictions agree (BeliefMdp::SameMovable) form one outcome; the
/// posterior of an outcome is core's Eq. 4 (gkplan::UpdateBelief) given its
/// predicted movable vertices as the observation, with the given sigmas.
struct ActionEntropy {
  double expected_entropy = 0.0;  ///< [nats]
  /// Σ b(θ) |p_θ − origin| over the candidates: how far the goal vertex is
  /// expected to be from the goal's origin after the action [m].
  double expected_travel = 0.0;
  std::vector<State> outcomes;                  ///< the distinct predicted states
  std::vector<std::vector<std::uint32_t>> candidates;  ///< per outcome
  std::vector<double> probability;              ///< per outcome, Σ b(θ)
  std::vector<std::vector<double>> posterior;   ///< per outcome
};
struct EntropyTable {
  std::vector<ActionEntropy> actions;  ///< one per action, in action-index order
  std::uint64_t sim_calls = 0;         ///< SIM steps made, the belief updates' included
};
/// @throws InvalidArgument for an invalid problem or a sigma <= 0.
EntropyTable CalcExpectedEntropies(const Problem& problem, double position_sigma, double orientation_sigma);

}  // namespace gkplan::study
