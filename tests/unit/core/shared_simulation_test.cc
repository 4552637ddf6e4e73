// SPDX-License-Identifier: Apache-2.0
// Candidates that take a peer's SIM outcome (BeliefMdp::SimPeer,
// docs/planner.md "Belief MDP"): the successor groups are exactly those of
// simulating every candidate on its own, with fewer SIM calls.
#include <gtest/gtest.h>

#include <bit>
#include <random>

#include "core/bmdp/belief_mdp.h"
#include "core/scenarios/scenarios.h"
#include "core/solvers/search_graph.h"
#include "core/solvers/solvers.h"
#include "test_problems.h"

namespace gkplan {
namespace {

using testing::At;
using testing::RigidEdge;

Joint RandomJoint(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  Joint j;
  j.type = u(rng) < 0.5 ? JointType::kPrismatic : JointType::kRevolute;
  if (j.type == JointType::kRevolute) j.point = Eigen::Vector3d(0.2 * u(rng) - 0.1, 0.2 * u(rng) - 0.1, 0.0);
  j.upper = j.type == JointType::kPrismatic ? 0.05 + 0.1 * u(rng) : 0.2 + 0.6 * u(rng);
  j.lower = -0.3 * j.upper * u(rng);
  j.axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  return j;
}

/// A door "a" on the fixed "w", a handle "b" on the door and the grasp "g":
/// every candidate shares the handle and the latch condition (the door edge
/// is rigid until the handle passes a threshold, or, for odd seeds, free only
/// while the handle is within a window) and draws its own door joint; one
/// candidate in three repeats the one before it exactly.
Problem RandomLatch(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Problem p;
  p.vertices.push_back(Vertex{"w", At(0, 0, 0), true});
  p.vertices.push_back(Vertex{"a", At(0.15, 0.05 * u(rng), 0.0), false});
  p.vertices.push_back(Vertex{"b", At(0.25, 0.05 * u(rng), 0.0), false});
  p.vertices.push_back(Vertex{"g", At(0.3, 0.05 * u(rng), 0.0), false});
  const Joint handle = RandomJoint(rng);
  const double t1 = handle.lower + (0.2 + 0.5 * u(rng)) * (handle.upper - handle.lower);
  const double t2 = t1 + (0.1 + 0.3 * u(rng)) * (handle.upper - t1);
  const int n = 2 + static_cast<int>(u(rng) * 3);
  Joint door = RandomJoint(rng);
  for (int c = 0; c < n; ++c) {
    if (c % 3 != 2) door = RandomJoint(rng);
    Edge wa{"wa", "w", "a", {}, std::nullopt};
    if (seed % 2 == 0) {
      wa.modes = {EdgeMode{{Condition{"ab", -10.0, t1}}, Joint{}}, EdgeMode{{}, door}};
    } else {
      wa.modes = {EdgeMode{{Condition{"ab", t1, t2}}, door}, EdgeMode{{}, Joint{}}};
    }
    Edge ab{"ab", "a", "b", {EdgeMode{{}, handle}}, std::nullopt};
    p.candidates.push_back(Mechanism{"m" + std::to_string(c), {wa, ab, RigidEdge("bg", "b", "g")}});
  }
  p.goal.vertex = "g";
  p.goal.displacement = 0.03 + 0.05 * u(rng);
  p.actions.sphere_samples = 8;
  p.options.state_tolerance = 0.01;
  p.options.orientation_tolerance = 0.1;
  p.options.dead_end_cost = 40.0;
  return p;
}

TEST(SharedSimulation, SuccessorGroupsEqualThoseOfSimulatingEveryCandidateAlone) {
  std::uint64_t shared_calls = 0;
  std::uint64_t own_calls = 0;
  std::uint64_t checked = 0;
  for (std::uint64_t seed = 0; seed < 24; ++seed) {
    const Problem p = RandomLatch(seed);
    const BeliefMdp mdp(p);
    SearchGraph graph(mdp);
    SolveValueIteration(graph, Termination().WithMaxExpansions(300));
    std::vector<SuccessorGroup> groups;
    std::vector<std::int64_t> cells(mdp.key_size());
    for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
      const State x = graph.state(n);
      const CandidateMask mask = graph.nodes()[n].mask;
      for (int a = 0; a < static_cast<int>(mdp.forces().size()); ++a) {
        const std::size_t used = mdp.CalcSuccessors(x, mask, a, &groups, &shared_calls);
        own_calls += static_cast<std::uint64_t>(std::popcount(mask));
        bool any_moved = false;
        CandidateMask covered = 0;
        for (std::size_t k = 0; k < mdp.num_candidates(); ++k) {
          const CandidateMask bit = CandidateMask{1} << k;
          if (!(mask & bit)) continue;
          const State own = mdp.simulator().Step(mdp.graphs()[k], x, mdp.action_vertex(), mdp.forces()[a]);
          any_moved = any_moved || !mdp.SameMovable(x, own);
          mdp.QuantiseInto(own, cells.data());
          for (std::size_t g = 0; g < used; ++g) {
            if (!(groups[g].mask & bit)) continue;
            covered |= bit;
            EXPECT_EQ(groups[g].cells, cells) << "seed " << seed << ", node " << n << ", action " << a << ", k " << k;
            // The group's state is its first member's own outcome, exactly.
            if (std::countr_zero(groups[g].mask) == static_cast<int>(k)) {
              for (std::size_t v = 0; v < own.size(); ++v) {
                EXPECT_EQ(groups[g].x[v].matrix(), own[v].matrix()) << "seed " << seed << ", vertex " << v;
              }
              EXPECT_EQ(groups[g].cost, mdp.CalcCost(x, own));
            }
          }
        }
        EXPECT_EQ(used == 0, !any_moved) << "seed " << seed << ", node " << n << ", action " << a;
        if (used > 0) {
          EXPECT_EQ(covered, mask) << "seed " << seed << ", node " << n << ", action " << a;
        }
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 2000u);
  // The set must exercise the sharing: a good part of the calls are saved.
  EXPECT_LT(shared_calls, own_calls * 9 / 10);
}

TEST(SharedSimulation, LatchedDoorHingesMoveTheHandleWithOneSimCallWhileLatched) {
  Problem p = MakeScenario("latched-door", 0).problem;
  const BeliefMdp mdp(p);
  ASSERT_EQ(mdp.num_candidates(), 5u);
  for (std::size_t k = 1; k < 5; ++k) EXPECT_EQ(mdp.sim_peers(k).size(), k) << "candidate " << k;
  // From the start the latch holds under every action short of turning the
  // lever past it: one SIM call serves all five candidates.
  std::vector<SuccessorGroup> groups;
  std::uint64_t calls = 0;
  std::uint64_t one_call_actions = 0;
  for (int a = 0; a < static_cast<int>(mdp.forces().size()); ++a) {
    const std::uint64_t before = calls;
    const std::size_t used = mdp.CalcSuccessors(mdp.start(), mdp.full_mask(), a, &groups, &calls);
    if (calls - before == 1) {
      ++one_call_actions;
      EXPECT_LE(used, 1u) << "action " << a;
    }
  }
  EXPECT_GT(one_call_actions, 0u);
}

TEST(SharedSimulation, CandidatesWithDifferentUnconditionalJointsAreNoPeers) {
  // The cabinet's five axes are single-mode joints: each is used by every
  // motion, so no candidate can take another's outcome.
  const BeliefMdp mdp(MakeScenario("cabinet", 0).problem);
  for (std::size_t k = 0; k < mdp.num_candidates(); ++k) EXPECT_TRUE(mdp.sim_peers(k).empty()) << "candidate " << k;
}

TEST(SharedSimulation, IdenticalCandidatesShareEverySimCall) {
  Problem p = MakeScenario("cabinet", 0).problem;
  p.candidates = {p.candidates[0], p.candidates[0], p.candidates[1]};
  p.belief = {0.25, 0.25, 0.5};
  const BeliefMdp mdp(p);
  ASSERT_EQ(mdp.sim_peers(1).size(), 1u);
  EXPECT_TRUE(mdp.sim_peers(2).empty());
  std::vector<SuccessorGroup> groups;
  std::uint64_t calls = 0;
  for (int a = 0; a < static_cast<int>(mdp.forces().size()); ++a) {
    const std::size_t used = mdp.CalcSuccessors(mdp.start(), mdp.full_mask(), a, &groups, &calls);
    for (std::size_t g = 0; g < used; ++g) {
      EXPECT_EQ(groups[g].mask & 3u, (groups[g].mask & 1u) ? 3u : 0u) << "action " << a;
    }
  }
  EXPECT_EQ(calls, 2 * mdp.forces().size());
}

}  // namespace
}  // namespace gkplan
