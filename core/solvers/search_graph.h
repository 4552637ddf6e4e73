// SPDX-License-Identifier: Apache-2.0
// The explicit belief-state graph a solve builds: its per-solve workspace.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "core/bmdp/belief_mdp.h"
#include "core/solvers/policy.h"

namespace gkplan {

struct SearchArc {
  std::uint32_t child = 0;
  double probability = 0.0;
  double cost = 0.0;
  CandidateMask mask = 0;
};

struct SearchAction {
  int action = -1;  ///< index into the action set
  std::uint32_t arcs_begin = 0;
  std::uint32_t arcs_end = 0;
};

struct SearchNode {
  State x;
  CandidateMask mask = 0;
  double value = 0.0;
  bool goal = false;
  bool hopeless = false;  ///< the goal is out of reach under every candidate in mask
  bool expanded = false;
  std::uint32_t actions_begin = 0;
  std::uint32_t actions_end = 0;
  /// Index into SearchGraph::actions() of the best action; -1 = give up (or
  /// nothing to do: goal, unexpanded).
  std::int64_t best = -1;
  std::uint32_t stamp = 0;
};

class SearchGraph {
 public:
  explicit SearchGraph(const BeliefMdp& mdp);

  std::uint32_t GetOrCreate(State x, CandidateMask mask);
  /// Generates every non-no-op action's successor groups (Algorithm 2).
  void Expand(std::uint32_t n);
  /// Bellman backup with the give-up option at dead_end_cost; returns |ΔV|.
  /// Sets *best_changed when the best action changed (it is left alone
  /// otherwise), since a new best action can lead to states the last
  /// traversal did not see even when no value moved.
  double Backup(std::uint32_t n, bool* best_changed = nullptr);
  /// Q(n, a) for an entry of actions().
  double QValue(const SearchAction& action) const;

  /// The policy reachable from node `root` under the best actions, numbered
  /// breadth-first from 0, and whether it contains a goal node.
  Policy ExtractPolicy(std::uint32_t root, bool* reaches_goal) const;

  /// Drops every expansion, value and statistic but keeps the nodes and their
  /// representatives (a belief state is a tolerance cell represented by the
  /// first exact state generated in it).
  void ForgetExpansions();

  const BeliefMdp& mdp() const { return mdp_; }
  std::vector<SearchNode>& nodes() { return nodes_; }
  const std::vector<SearchNode>& nodes() const { return nodes_; }
  const std::vector<SearchAction>& actions() const { return actions_; }
  const std::vector<SearchArc>& arcs() const { return arcs_; }
  PlanStats& stats() { return stats_; }

 private:
  const BeliefMdp& mdp_;
  std::vector<SearchNode> nodes_;
  std::vector<SearchAction> actions_;
  std::vector<SearchArc> arcs_;
  std::unordered_map<StateKey, std::uint32_t, StateKeyHash> index_;
  std::vector<SuccessorGroup> scratch_;
  StateKey scratch_key_;
  PlanStats stats_;
};

}  // namespace gkplan
