// SPDX-License-Identifier: Apache-2.0
#include "core/solvers/search_graph.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace gkplan {
namespace {
// Q values within this are a tie (SearchGraph::Backup).
constexpr double kTie = 1e-12;
constexpr std::size_t kInitialSlots = 1024;

std::uint64_t MixNode(std::uint32_t cell, CandidateMask mask) {
  std::uint64_t v = mask ^ (static_cast<std::uint64_t>(cell) * 0x9e3779b97f4a7c15ull);
  v = (v ^ (v >> 30)) * 0xbf58476d1ce4e5b9ull;
  v = (v ^ (v >> 27)) * 0x94d049bb133111ebull;
  return v ^ (v >> 31);
}

std::uint32_t HighHalf(std::uint64_t h) { return static_cast<std::uint32_t>(h >> 32); }
}  // namespace

SearchGraph::SearchGraph(const BeliefMdp& mdp)
    : mdp_(mdp), key_size_(mdp.key_size()), cell_slots_(kInitialSlots), node_slots_(kInitialSlots) {
  scratch_cells_.resize(key_size_);
}

void SearchGraph::GrowCells() {
  std::vector<CellSlot> slots(cell_slots_.size() * 2);
  const std::size_t mask = slots.size() - 1;
  for (const CellSlot& s : cell_slots_) {
    if (s.cell == 0) continue;
    for (std::size_t i = cell_hashes_[s.cell - 1] & mask;; i = (i + 1) & mask) {
      if (slots[i].cell == 0) {
        slots[i] = s;
        break;
      }
    }
  }
  cell_slots_ = std::move(slots);
}

void SearchGraph::GrowNodes() {
  std::vector<NodeSlot> slots(node_slots_.size() * 2);
  const std::size_t mask = slots.size() - 1;
  for (const NodeSlot& s : node_slots_) {
    if (s.node == 0) continue;
    for (std::size_t i = MixNode(s.cell, s.mask) & mask;; i = (i + 1) & mask) {
      if (slots[i].node == 0) {
        slots[i] = s;
        break;
      }
    }
  }
  node_slots_ = std::move(slots);
}

std::uint32_t SearchGraph::FindOrAddCell(const State& x, const std::int64_t* cells, std::uint64_t hash) {
  const std::size_t mask = cell_slots_.size() - 1;
  const std::uint32_t high = HighHalf(hash);
  std::size_t i = hash & mask;
  for (;; i = (i + 1) & mask) {
    const CellSlot& s = cell_slots_[i];
    if (s.cell == 0) break;
    if (s.hash == high &&
        std::equal(cells, cells + key_size_, rep_cells_.begin() + static_cast<std::ptrdiff_t>((s.cell - 1) * key_size_))) {
      return s.cell - 1;
    }
  }
  const auto cell = static_cast<std::uint32_t>(reps_.size());
  reps_.push_back(x);
  rep_cells_.insert(rep_cells_.end(), cells, cells + key_size_);
  cell_hashes_.push_back(hash);
  cell_slots_[i] = CellSlot{cell + 1, high};
  if (2 * reps_.size() > cell_slots_.size()) GrowCells();
  return cell;
}

std::uint32_t SearchGraph::GetOrCreateInCell(std::uint32_t cell, CandidateMask mask) {
  const std::size_t slots_mask = node_slots_.size() - 1;
  std::size_t i = MixNode(cell, mask) & slots_mask;
  for (;; i = (i + 1) & slots_mask) {
    const NodeSlot& s = node_slots_[i];
    if (s.node == 0) break;
    if (s.cell == cell && s.mask == mask) return s.node - 1;
  }
  const auto id = static_cast<std::uint32_t>(nodes_.size());
  node_slots_[i] = NodeSlot{mask, cell, id + 1};
  const State& x = reps_[cell];
  SearchNode node;
  node.cell = cell;
  node.mask = mask;
  node.goal = mdp_.IsGoal(x);
  node.hopeless = !node.goal && mdp_.Hopeless(mask);
  node.value = node.goal ? 0.0 : mdp_.EvalHeuristic(x, mask);
  node.to_go = mdp_.CalcDistanceToGo(x);
  nodes_.push_back(node);
  ++stats_.states_generated;
  if (2 * nodes_.size() > node_slots_.size()) GrowNodes();
  return id;
}

std::uint32_t SearchGraph::GetOrCreate(const State& x, CandidateMask mask) {
  const std::uint64_t hash = mdp_.QuantiseInto(x, scratch_cells_.data());
  return GetOrCreateInCell(FindOrAddCell(x, scratch_cells_.data(), hash), mask);
}

void SearchGraph::ForgetExpansions() {
  actions_.clear();
  arcs_.clear();
  for (SearchNode& node : nodes_) {
    node.expanded = false;
    node.tightened = false;
    node.best = -1;
    node.stamp = 0;
    node.actions_begin = node.actions_end = 0;
    node.value = node.goal ? 0.0 : mdp_.EvalHeuristic(reps_[node.cell], node.mask);
  }
  stats_ = PlanStats{};
}

void SearchGraph::Expand(std::uint32_t n) {
  ++stats_.expansions;
  const std::uint32_t begin = static_cast<std::uint32_t>(actions_.size());
  const int num_actions = static_cast<int>(mdp_.forces().size());
  const CandidateMask mask = nodes_[n].mask;
  const std::uint32_t cell = nodes_[n].cell;
  for (int a = 0; a < num_actions; ++a) {
    // reps_ and nodes_ may grow below: index, do not hold references.
    const std::size_t num_groups = mdp_.CalcSuccessors(reps_[cell], mask, a, &scratch_, &stats_.sim_calls);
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
      arc.child = GetOrCreateInCell(FindOrAddCell(g.x, g.cells.data(), g.hash), g.mask);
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

double SearchGraph::ExpectedToGo(const SearchAction& action) const {
  double to_go = 0.0;
  for (std::uint32_t k = action.arcs_begin; k < action.arcs_end; ++k) {
    to_go += arcs_[k].probability * nodes_[arcs_[k].child].to_go;
  }
  return to_go;
}

double SearchGraph::Backup(std::uint32_t n, bool* best_changed) {
  ++stats_.backups;
  SearchNode& node = nodes_[n];
  if (node.goal || node.hopeless || !node.expanded) return 0.0;
  double best_q = mdp_.problem().options.dead_end_cost;
  std::int64_t best = -1;
  double best_to_go = -1.0;  // of `best`, computed on the first tie
  for (std::uint32_t a = node.actions_begin; a < node.actions_end; ++a) {
    const double q = QValue(actions_[a]);
    if (q < best_q - kTie) {
      best_q = q;
      best = a;
      best_to_go = -1.0;
    } else if (best >= 0 && q <= best_q + kTie) {
      if (best_to_go < 0.0) best_to_go = ExpectedToGo(actions_[best]);
      const double to_go = ExpectedToGo(actions_[a]);
      if (to_go < best_to_go) {
        best_q = q;
        best = a;
        best_to_go = to_go;
      }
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
    out.vertices = reps_[node.cell];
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
