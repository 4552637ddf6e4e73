// SPDX-License-Identifier: Apache-2.0
// The belief MDP of paper §IV (docs/design.md §5): belief states ⟨x, S⟩, successor
// generation by Algorithm 2 with outcome grouping, costs, goals, heuristic.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "core/gkgraph/gkgraph.h"
#include "core/problem.h"
#include "core/sim/simulator.h"

namespace gkplan {

/// The set S of candidates still consistent with what was simulated.
using CandidateMask = std::uint64_t;

/// Exact identity of a belief state: x quantised to the state tolerance, and S.
struct StateKey {
  std::vector<std::int64_t> cells;
  CandidateMask mask = 0;
  std::size_t hash = 0;
  bool operator==(const StateKey& other) const {
    return hash == other.hash && mask == other.mask && cells == other.cells;
  }
};

struct StateKeyHash {
  std::size_t operator()(const StateKey& key) const { return key.hash; }
};

/// One successor group of an action: the models in `mask` all lead to the
/// tolerance cell `cells` (BeliefMdp::QuantiseInto); `x` is the first one's
/// exact outcome.
struct SuccessorGroup {
  State x;
  std::vector<std::int64_t> cells;
  std::uint64_t hash = 0;  ///< of `cells`
  CandidateMask mask = 0;
  double probability = 0.0;  ///< Σ b(θ) over the group, renormalised over S
  double cost = 0.0;         ///< cost(x, a, x')
};

/// A validated, compiled problem. Immutable: solves share it read-only.
class BeliefMdp {
 public:
  /// @throws InvalidArgument for an invalid problem (see ValidateProblem).
  explicit BeliefMdp(const Problem& problem);

  const Problem& problem() const { return problem_; }
  const VertexTable& vertices() const { return vertices_; }
  const std::vector<GkGraph>& graphs() const { return graphs_; }
  const std::vector<double>& prior() const { return prior_; }
  const std::vector<Eigen::Vector3d>& forces() const { return forces_; }
  const Simulator& simulator() const { return *simulator_; }
  int goal_vertex() const { return goal_vertex_; }
  int action_vertex() const { return action_vertex_; }
  std::size_t num_candidates() const { return graphs_.size(); }
  CandidateMask full_mask() const { return full_mask_; }
  const State& start() const { return start_; }
  /// SameState over the vertices that can move.
  bool SameMovable(const State& a, const State& b) const;

  bool IsGoal(const State& x) const;
  /// [m] How far the goal vertex still is from satisfying the goal in
  /// straight line (0 once it does): the displacement still missing, or the
  /// distance to the target beyond its position tolerance. The solvers break
  /// ties between equally good actions with it.
  double CalcDistanceToGo(const State& x) const;
  /// Admissible estimate of the cost to go from ⟨x, mask⟩: Σ b(θ) h_θ over S.
  /// h_θ is the dead-end cost when the goal is out of reach under θ; for a
  /// single-joint θ, ⌈travel / (step × best rate)⌉ × per_action + per_meter ×
  /// travel, with travel the shortest joint path to the goal (arc or slide)
  /// within the range the joint group's representative allows (which contains
  /// the range of the whole group) and rate the most any action moves the
  /// vertex along it per step; else the
  /// paper's distance bound (docs/design.md §5, with its typo fixed), using the
  /// straight-line remaining distance and max |f|. Capped at the dead-end cost.
  /// With `tight`, the candidates of chain_bound() also count the way to a
  /// configuration of their relaxed chain that satisfies the goal
  /// (CalcChainGoalActions): a larger bound, still admissible, but a grid of
  /// up to 2 000 points per such candidate, so the solvers ask for it only at
  /// a state they are about to expand.
  double EvalHeuristic(const State& x, CandidateMask mask, bool tight = false) const;
  /// h_θ of candidate `k` alone: the term of EvalHeuristic, before the
  /// belief weighting; at most the dead-end cost.
  double EvalCandidateHeuristic(const State& x, std::size_t k, bool tight = false) const;
  /// The candidates whose h_θ EvalHeuristic's `tight` raises: those without
  /// the closed form that have a relaxed tree, with the forces at the goal
  /// vertex.
  CandidateMask chain_bound() const { return chain_bound_; }
  /// The candidates whose h_θ EvalCandidateHeuristic's `tight` can raise:
  /// chain_bound() and, with the kinematic SIM, the single-joint candidates
  /// of the closed form, whose hinge arcs it counts at the rate the forces
  /// have along the arc's tangent (CalcHingeArcActions).
  CandidateMask tight_bound() const { return tight_bound_; }
  /// Candidate `k`'s ChainArcBound (valid for the candidates of
  /// chain_bound() under the kinematic SIM whose chain it covers): counted
  /// by EvalHeuristic at every state, tight or not. Built on first use
  /// (thread-safe), so a problem only validated, simulated or used for a
  /// belief update does not pay for its grid.
  const ChainArcBound& chain_arc(std::size_t k) const;
  /// Whether LAO* should ask EvalHeuristic's `tight` bound for `mask` before
  /// expanding it: it holds a chain candidate without a valid chain_arc, or
  /// it is a single candidate of hinge_bound (the arcs are counted only for
  /// single candidates). A chain with a valid chain_arc is not asked about:
  /// the root's way to the goal, counted at every state, is nearly as tight
  /// as the tight bound's grid visit and costs a fraction of it (on the
  /// study's latched door, 590 expansions instead of 528 and 8–11 % less
  /// CPU; docs/benchmarks.md, "Issue 11, session 11").
  bool HasTightBound(CandidateMask mask) const;
  /// The candidates whose h_θ is not the closed form (state-dependent
  /// mechanisms, chains, forces applied away from the goal vertex) and whose
  /// goal is not known to be out of reach: their h_θ is the reachability bound
  /// over the relaxed joints, then the distance bound.
  CandidateMask without_closed_form() const { return without_closed_form_; }
  /// The earlier candidates j < k whose SIM outcome candidate `k` takes over
  /// when the motion under j used no mode whose joint differs in k (the two
  /// graphs agree on every edge's vertices, reference and mode conditions):
  /// CalcSuccessors then simulates k not at all. While the latched door's
  /// latch holds, its hinge candidates move only the handle, alike.
  struct SimPeer {
    int candidate = -1;
    /// Per edge: bit m + 1 when mode m's joint differs between the two.
    std::vector<std::uint64_t> differs;
  };
  const std::vector<SimPeer>& sim_peers(std::size_t k) const { return sim_peers_[k]; }
  /// Cells in a state's key: 7 per vertex that can move.
  std::size_t key_size() const { return movable_.size() * 7; }
  /// The key cells of `x` (positions to the state tolerance, quaternion
  /// components to half the orientation tolerance) into `cells[0, key_size())`;
  /// returns their hash. Two states are one belief cell when their cells agree.
  std::uint64_t QuantiseInto(const State& x, std::int64_t* cells) const;
  /// True when the goal is out of reach under every candidate in `mask`: no
  /// policy can reach it, so the state is a dead end without search.
  bool Hopeless(CandidateMask mask) const { return (mask & ~unreachable_) == 0; }
  /// per_action + per_meter × distance the action vertex moved.
  double CalcCost(const State& x, const State& next) const;
  StateKey MakeKey(const State& x, CandidateMask mask) const;
  /// MakeKey into `key`, reusing its storage (lookups are mostly hits).
  void MakeKeyInto(const State& x, CandidateMask mask, StateKey* key) const;
  /// The prior restricted to `mask` and renormalised.
  std::vector<double> Belief(CandidateMask mask) const;

  /// Algorithm 2 for one action: simulate every model in `mask`, group the
  /// outcomes that fall into one tolerance cell into the first entries of
  /// `*groups` (their storage is reused across calls) and return how many
  /// there are; 0 for a no-op (every model leaves x where it is, within the
  /// tolerance). `sim_calls` is incremented per SIM call.
  std::size_t CalcSuccessors(const State& x, CandidateMask mask, int action, std::vector<SuccessorGroup>* groups,
                             std::uint64_t* sim_calls) const;

 private:
  Problem problem_;
  VertexTable vertices_;
  std::vector<GkGraph> graphs_;
  std::vector<double> prior_;
  std::vector<Eigen::Vector3d> forces_;
  std::unique_ptr<Simulator> simulator_;
  int goal_vertex_ = -1;
  int action_vertex_ = -1;
  CandidateMask full_mask_ = 0;
  State start_;
  double max_force_ = 0.0;
  /// Candidates under which the goal vertex can never reach the goal (it is
  /// on the fixed body, or its one joint's whole range falls short).
  CandidateMask unreachable_ = 0;
  TravelGoal travel_goal_;
  CandidateMask without_closed_form_ = 0;
  CandidateMask chain_bound_ = 0;
  CandidateMask hinge_bound_ = 0;
  CandidateMask tight_bound_ = 0;
  /// Per candidate: its body tree with every edge as its relaxed joint
  /// (RelaxedModes), when that is a tree: for reachability bounds.
  std::vector<std::optional<BodyTree>> relaxed_;
  /// Per candidate of chain_bound_ under the kinematic SIM (a chain of one
  /// or two joint groups): its root's way to the goal (BuildChainArcBound).
  mutable std::vector<ChainArcBound> chain_arc_;
  mutable std::unique_ptr<std::once_flag[]> chain_arc_built_;
  std::vector<std::vector<SimPeer>> sim_peers_;
  /// Candidates some later candidate is a SimPeer of: their SIM calls are traced.
  CandidateMask sim_leaders_ = 0;
  /// Per candidate: CalcMinTravel's rate at the start (its joint's world axis
  /// there), reused while the axis stays bit for bit the same.
  std::vector<AxisRate> start_rates_;
  /// Vertices that are not fixed: fixed ones never move under any candidate,
  /// so keys and outcome comparisons skip them.
  std::vector<int> movable_;
};

}  // namespace gkplan
