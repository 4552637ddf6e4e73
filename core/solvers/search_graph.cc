// SPDX-License-Identifier: Apache-2.0
#include "core/solvers/search_graph.h"

#include <cmath>

namespace gkplan {
namespace {
// Ties between actions (and with giving up) go to the earlier one, so LAO*
// and value iteration pick the same policy when values agree.
constexpr double kTie = 1e-12;
}  // namespace

SearchGraph::SearchGraph(const BeliefMdp& mdp) : mdp_(mdp) {}

std::uint32_t SearchGraph::GetOrCreate(State x, CandidateMask mask) {
  mdp_.MakeKeyInto(x, mask, &scratch_key_);
  if (const auto found = index_.find(scratch_key_); found != index_.end()) return found->second;
  const auto it = index_.emplace(scratch_key_, static_cast<std::uint32_t>(nodes_.size())).first;
  SearchNode node;
  node.goal = mdp_.IsGoal(x);
  node.hopeless = !node.goal && mdp_.Hopeless(mask);
  node.value = node.goal ? 0.0 : mdp_.EvalHeuristic(x, mask);
  node.x = std::move(x);
  node.mask = mask;
  nodes_.push_back(std::move(node));
  ++stats_.states_generated;
  return it->second;
}

void SearchGraph::ForgetExpansions() {
  actions_.clear();
  arcs_.clear();
  for (SearchNode& node : nodes_) {
    node.expanded = false;
    node.best = -1;
    node.stamp = 0;
    node.actions_begin = node.actions_end = 0;
    node.value = node.goal ? 0.0 : mdp_.EvalHeuristic(node.x, node.mask);
  }
  stats_ = PlanStats{};
}

void SearchGraph::Expand(std::uint32_t n) {
  ++stats_.expansions;
  const std::uint32_t begin = static_cast<std::uint32_t>(actions_.size());
  const int num_actions = static_cast<int>(mdp_.forces().size());
  for (int a = 0; a < num_actions; ++a) {
    // nodes_ may grow below: copy what is needed first.
    const CandidateMask mask = nodes_[n].mask;
    const std::size_t num_groups = mdp_.CalcSuccessors(nodes_[n].x, mask, a, &scratch_, &stats_.sim_calls);
    if (num_groups == 0) continue;
    SearchAction action;
    action.action = a;
    action.arcs_begin = static_cast<std::uint32_t>(arcs_.size());
    for (std::size_t k = 0; k < num_groups; ++k) {
      const SuccessorGroup& g = scratch_[k];
      SearchArc arc;
      arc.probability = g.probability;
      arc.cost = g.cost;
      arc.mask = g.mask;
      arc.child = GetOrCreate(g.x, g.mask);
      arcs_.push_back(arc);
    }
    action.arcs_end = static_cast<std::uint32_t>(arcs_.size());
    actions_.push_back(action);
  }
  SearchNode& node = nodes_[n];
  node.expanded = true;
  node.actions_begin = begin;
  node.actions_end = static_cast<std::uint32_t>(actions_.size());
}

double SearchGraph::QValue(const SearchAction& action) const {
  double q = 0.0;
  for (std::uint32_t k = action.arcs_begin; k < action.arcs_end; ++k) {
    const SearchArc& arc = arcs_[k];
    q += arc.probability * (arc.cost + nodes_[arc.child].value);
  }
  return q;
}

double SearchGraph::Backup(std::uint32_t n, bool* best_changed) {
  ++stats_.backups;
  SearchNode& node = nodes_[n];
  if (node.goal || node.hopeless || !node.expanded) return 0.0;
  double best_q = mdp_.problem().options.dead_end_cost;
  std::int64_t best = -1;
  for (std::uint32_t a = node.actions_begin; a < node.actions_end; ++a) {
    const double q = QValue(actions_[a]);
    if (q < best_q - kTie) {
      best_q = q;
      best = a;
    }
  }
  const double residual = std::abs(best_q - node.value);
  if (best_changed != nullptr && best != node.best) *best_changed = true;
  node.value = best_q;
  node.best = best;
  return residual;
}

Policy SearchGraph::ExtractPolicy(std::uint32_t root, bool* reaches_goal) const {
  Policy policy;
  *reaches_goal = false;
  std::unordered_map<std::uint32_t, std::uint32_t> id_of;
  std::vector<std::uint32_t> order{root};
  id_of.emplace(root, 0);
  for (std::size_t head = 0; head < order.size(); ++head) {
    const SearchNode& node = nodes_[order[head]];
    if (node.best < 0) continue;
    const SearchAction& action = actions_[node.best];
    for (std::uint32_t k = action.arcs_begin; k < action.arcs_end; ++k) {
      const std::uint32_t child = arcs_[k].child;
      if (id_of.emplace(child, static_cast<std::uint32_t>(order.size())).second) order.push_back(child);
    }
  }
  policy.nodes.reserve(order.size());
  for (std::size_t id = 0; id < order.size(); ++id) {
    const SearchNode& node = nodes_[order[id]];
    PolicyNode out;
    out.id = static_cast<std::uint32_t>(id);
    out.vertices = node.x;
    out.belief = mdp_.Belief(node.mask);
    out.goal = node.goal;
    out.value = node.value;
    out.frontier = !node.goal && !node.hopeless && !node.expanded;
    out.dead_end = node.hopeless || (node.expanded && !node.goal && node.best < 0);
    *reaches_goal = *reaches_goal || node.goal;
    if (node.best >= 0) {
      const SearchAction& action = actions_[node.best];
      out.action = action.action;
      out.force = mdp_.forces()[action.action];
      for (std::uint32_t k = action.arcs_begin; k < action.arcs_end; ++k) {
        const SearchArc& arc = arcs_[k];
        Outcome o;
        o.node = id_of.at(arc.child);
        o.probability = arc.probability;
        for (std::size_t c = 0; c < mdp_.num_candidates(); ++c) {
          if (arc.mask & (CandidateMask{1} << c)) o.candidates.push_back(static_cast<std::uint32_t>(c));
        }
        out.outcomes.push_back(std::move(o));
      }
    }
    policy.nodes.push_back(std::move(out));
  }
  return policy;
}

}  // namespace gkplan
