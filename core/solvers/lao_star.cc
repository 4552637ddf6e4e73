// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <chrono>

#include "core/solvers/search_graph.h"
#include "core/solvers/solvers.h"

namespace gkplan {
namespace {

enum class Stop { kNone, kBudget, kCancelled };

// The cancel flag and the deadline: checked on every pass, expanding or not.
Stop CheckClock(const Termination& termination) {
  if (termination.Cancelled()) return Stop::kCancelled;
  return termination.DeadlinePassed() ? Stop::kBudget : Stop::kNone;
}

// Before an expansion: the clock and the expansion cap.
Stop CheckTermination(const Termination& termination, const PlanStats& stats) {
  const Stop clock = CheckClock(termination);
  if (clock != Stop::kNone) return clock;
  return termination.ExpansionsExhausted(stats.expansions) ? Stop::kBudget : Stop::kNone;
}

PlanResult Finish(SearchGraph& graph, std::uint32_t root, Stop stop) {
  PlanResult result;
  bool reaches_goal = false;
  result.policy = graph.ExtractPolicy(root, &reaches_goal);
  result.expected_cost = graph.nodes()[root].value;
  result.stats = graph.stats();
  result.stats.solution_size = static_cast<std::uint32_t>(result.policy.nodes.size());
  switch (stop) {
    case Stop::kCancelled: result.status = PlanStatus::kCancelled; break;
    case Stop::kBudget: result.status = PlanStatus::kBudgetExhausted; break;
    case Stop::kNone: result.status = reaches_goal ? PlanStatus::kOptimal : PlanStatus::kInfeasible; break;
  }
  return result;
}

}  // namespace

PlanResult SolveLaoStar(const BeliefMdp& mdp, const Termination& termination) {
  SearchGraph graph(mdp);
  return SolveLaoStar(graph, termination);
}

SolveStop RunLaoStar(SearchGraph& graph, std::uint32_t root, const Termination& termination) {
  const BeliefMdp& mdp = graph.mdp();
  const double epsilon = mdp.problem().options.epsilon;
  std::vector<std::uint32_t> postorder;
  // (node, next arc to visit) frames of the depth-first traversal.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> stack;
  Stop stop = Stop::kNone;

  while (true) {
    ++graph.stats().iterations;
    const std::uint32_t stamp = graph.NextStamp();
    postorder.clear();
    stack.clear();
    std::uint64_t expanded_this_pass = 0;
    double residual = 0.0;

    graph.nodes()[root].stamp = stamp;
    stack.emplace_back(root, 0);
    while (!stack.empty() && stop == Stop::kNone) {
      auto& [n, next] = stack.back();
      SearchNode& node = graph.nodes()[n];
      if (node.goal || node.hopeless) {
        stack.pop_back();
        continue;
      }
      if (!node.expanded) {
        stop = CheckTermination(termination, graph.stats());
        if (stop != Stop::kNone) break;
        const std::uint32_t tip = n;
        stack.pop_back();
        if (SearchNode& t = graph.nodes()[tip]; !t.tightened && mdp.HasTightBound(t.mask)) {
          // The tight bound costs a grid per chain candidate (and a pass over
          // each hinge's arc), so it is asked
          // for here, of the few states the search is about to expand, not
          // of every state generated. A tip it raises by more than epsilon
          // waits: the backups may now prefer another action.
          t.tightened = true;
          const double h = mdp.EvalHeuristic(graph.state(tip), t.mask, true);
          if (h > t.value + epsilon) {
            residual = std::max(residual, h - t.value);
            t.value = h;
            continue;
          }
          t.value = std::max(t.value, h);
        }
        graph.Expand(tip);
        ++expanded_this_pass;
        // A new tip gets its first best action now; its successors wait for
        // the next traversal.
        residual = std::max(residual, graph.Backup(tip));
        continue;
      }
      if (node.best < 0) {  // gave up: terminal in the solution graph
        postorder.push_back(n);
        stack.pop_back();
        continue;
      }
      const SearchAction& action = graph.actions()[node.best];
      if (action.arcs_begin + next < action.arcs_end) {
        const std::uint32_t child = graph.arcs()[action.arcs_begin + next].child;
        ++next;
        SearchNode& c = graph.nodes()[child];
        if (c.stamp != stamp) {
          c.stamp = stamp;
          stack.emplace_back(child, 0);
        }
        continue;
      }
      postorder.push_back(n);
      stack.pop_back();
    }
    bool best_changed = false;
    for (std::uint32_t n : postorder) residual = std::max(residual, graph.Backup(n, &best_changed));
    if (stop != Stop::kNone) break;
    if (expanded_this_pass == 0 && residual < epsilon && !best_changed) break;
    // Convergence passes expand nothing: the deadline and cancel flag must
    // still be honoured there.
    if (expanded_this_pass == 0) {
      stop = CheckClock(termination);
      if (stop != Stop::kNone) break;
    }
  }
  switch (stop) {
    case Stop::kNone: return SolveStop::kConverged;
    case Stop::kBudget: return SolveStop::kBudget;
    case Stop::kCancelled: return SolveStop::kCancelled;
  }
  return SolveStop::kConverged;
}

PlanResult SolveLaoStar(SearchGraph& graph, const Termination& termination) {
  const BeliefMdp& mdp = graph.mdp();
  const std::uint32_t root = graph.GetOrCreate(mdp.start(), mdp.full_mask());
  Stop stop = Stop::kNone;
  switch (RunLaoStar(graph, root, termination)) {
    case SolveStop::kConverged: break;
    case SolveStop::kBudget: stop = Stop::kBudget; break;
    case SolveStop::kCancelled: stop = Stop::kCancelled; break;
  }
  return Finish(graph, root, stop);
}

PlanResult SolveValueIteration(const BeliefMdp& mdp, const Termination& termination) {
  SearchGraph graph(mdp);
  return SolveValueIteration(graph, termination);
}

PlanResult SolveValueIteration(SearchGraph& graph, const Termination& termination) {
  const BeliefMdp& mdp = graph.mdp();
  const std::uint32_t root = graph.GetOrCreate(mdp.start(), mdp.full_mask());
  const double epsilon = mdp.problem().options.epsilon;
  Stop stop = Stop::kNone;
  // Enumerate everything reachable: node ids are already breadth-first.
  for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
    if (graph.nodes()[n].goal || graph.nodes()[n].hopeless || graph.nodes()[n].expanded) continue;
    stop = CheckTermination(termination, graph.stats());
    if (stop != Stop::kNone) break;
    graph.Expand(n);
  }
  // Gauss-Seidel sweeps, deepest states first.
  while (true) {
    ++graph.stats().iterations;
    double residual = 0.0;
    for (std::uint32_t n = static_cast<std::uint32_t>(graph.nodes().size()); n-- > 0;) {
      residual = std::max(residual, graph.Backup(n));
    }
    if (residual < epsilon) break;
    if (stop == Stop::kNone) {
      stop = CheckClock(termination);
    }
    if (stop != Stop::kNone) break;
  }
  return Finish(graph, root, stop);
}

}  // namespace gkplan
