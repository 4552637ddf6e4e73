// SPDX-License-Identifier: Apache-2.0
// The explicit belief-state graph a solve builds: its per-solve workspace.
#pragma once

#include <cstdint>
#include <vector>

#include "core/bmdp/belief_mdp.h"
#include "core/solvers/policy.h"
#include "core/solvers/termination.h"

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
  /// Its tolerance cell (SearchGraph::state): every belief state of one cell,
  /// whatever its mask, is represented by the same exact state.
  std::uint32_t cell = 0;
  CandidateMask mask = 0;
  double value = 0.0;
  /// [m] BeliefMdp::CalcDistanceToGo of its state: of two actions with equal
  /// Q, the one whose successors are nearer the goal is the better bet.
  double to_go = 0.0;
  bool goal = false;
  bool hopeless = false;  ///< the goal is out of reach under every candidate in mask
  bool expanded = false;
  /// `value` has had BeliefMdp::EvalHeuristic's tight bound (LAO* asks for it
  /// before expanding a tip whose mask holds a chain candidate).
  bool tightened = false;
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

  std::uint32_t GetOrCreate(const State& x, CandidateMask mask);
  /// Generates every non-no-op action's successor groups (Algorithm 2).
  void Expand(std::uint32_t n);
  /// Bellman backup with the give-up option at dead_end_cost; returns |ΔV|.
  /// Of actions whose Q agree within 1e-12 the best is the one whose
  /// successors are nearest the goal (ExpectedToGo), then the earlier; giving
  /// up wins its ties. Both solvers back up with it, so they pick the same
  /// policy when their values agree, and the search follows the tied actions
  /// most likely to keep their value first (with 200 directions most of a
  /// state's actions tie on the heuristic's whole-action count).
  /// Sets *best_changed when the best action changed (it is left alone
  /// otherwise), since a new best action can lead to states the last
  /// traversal did not see even when no value moved.
  double Backup(std::uint32_t n, bool* best_changed = nullptr);
  /// Q(n, a) for an entry of actions().
  double QValue(const SearchAction& action) const;
  /// [m] The expected distance to go of an entry of actions()' successors.
  double ExpectedToGo(const SearchAction& action) const;

  /// The policy reachable from node `root` under the best actions, numbered
  /// breadth-first from 0, and whether it contains a goal node.
  Policy ExtractPolicy(std::uint32_t root, bool* reaches_goal) const;

  /// Drops every expansion, value and statistic but keeps the nodes and their
  /// representatives (a belief state is a tolerance cell represented by the
  /// first exact state generated in it).
  void ForgetExpansions();

  /// A fresh traversal stamp (the stamps of earlier solves on this graph stay
  /// below it).
  std::uint32_t NextStamp() { return ++stamp_; }

  const BeliefMdp& mdp() const { return mdp_; }
  /// The exact state representing node `n`.
  const State& state(std::uint32_t n) const { return reps_[nodes_[n].cell]; }
  std::vector<SearchNode>& nodes() { return nodes_; }
  const std::vector<SearchNode>& nodes() const { return nodes_; }
  const std::vector<SearchAction>& actions() const { return actions_; }
  const std::vector<SearchArc>& arcs() const { return arcs_; }
  PlanStats& stats() { return stats_; }

 private:
  // Open-addressing tables, power-of-two sized, at most half full.
  struct CellSlot {
    std::uint32_t cell = 0;  ///< index + 1; 0 = empty
    std::uint32_t hash = 0;  ///< high half of the cell's hash
  };
  struct NodeSlot {
    CandidateMask mask = 0;
    std::uint32_t cell = 0;
    std::uint32_t node = 0;  ///< index + 1; 0 = empty
  };

  std::uint32_t FindOrAddCell(const State& x, const std::int64_t* cells, std::uint64_t hash);
  std::uint32_t GetOrCreateInCell(std::uint32_t cell, CandidateMask mask);
  void GrowCells();
  void GrowNodes();

  const BeliefMdp& mdp_;
  std::size_t key_size_ = 0;
  std::vector<SearchNode> nodes_;
  std::vector<SearchAction> actions_;
  std::vector<SearchArc> arcs_;
  std::vector<State> reps_;
  std::vector<std::int64_t> rep_cells_;  ///< key_size_ per cell, inline
  std::vector<std::uint64_t> cell_hashes_;
  std::vector<CellSlot> cell_slots_;
  std::vector<NodeSlot> node_slots_;
  std::vector<SuccessorGroup> scratch_;
  std::vector<std::int64_t> scratch_cells_;
  std::uint32_t stamp_ = 0;
  PlanStats stats_;
};

/// Why a solve loop ended.
enum class SolveStop { kConverged, kBudget, kCancelled };

/// LAO* from node `root` of `graph` until convergence or `termination`: the
/// solve loop of SolveLaoStar.
SolveStop RunLaoStar(SearchGraph& graph, std::uint32_t root, const Termination& termination);

}  // namespace gkplan
