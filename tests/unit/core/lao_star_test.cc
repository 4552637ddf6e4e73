// SPDX-License-Identifier: Apache-2.0
// LAO* against its reference, value iteration over the whole reachable belief
// space, on random small problems; plus budgets and cancellation.
#include <gtest/gtest.h>

#include <cstdio>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <vector>

#include "core/bmdp/belief_mdp.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "core/solvers/solvers.h"
#include "checked_plan.h"
#include "test_problems.h"

namespace gkplan {
namespace {

using testing::At;
using testing::JointEdge;
using testing::RandomUnit;
using testing::RigidEdge;

Eigen::Isometry3d RandomPose(std::mt19937_64& rng, double extent) {
  std::uniform_real_distribution<double> u(-extent, extent);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(std::uniform_real_distribution<double>(0, 3)(rng), RandomUnit(rng)).toRotationMatrix();
  X.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return X;
}

Joint RandomJoint(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Joint j;
  const double kind = u(rng);
  if (kind < 0.5) {
    j.type = JointType::kPrismatic;
    j.lower = -0.1 * u(rng);
    j.upper = 0.05 + 0.15 * u(rng);
  } else if (kind < 0.9) {
    j.type = JointType::kRevolute;
    j.point = Eigen::Vector3d(0.3 * u(rng) - 0.15, 0.3 * u(rng) - 0.15, 0.3 * u(rng) - 0.15);
    j.lower = -0.2 * u(rng);
    j.upper = 0.2 + 0.6 * u(rng);
  }
  j.axis = RandomUnit(rng);
  return j;
}

// A fixed vertex "w", a body vertex "a" and the grasp "g"; each candidate
// joins w to a with a random joint, random belief, goal and action set.
Problem RandomProblem(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Problem p;
  p.vertices.push_back(Vertex{"w", Eigen::Isometry3d::Identity(), true});
  p.vertices.push_back(Vertex{"a", RandomPose(rng, 0.2), false});
  p.vertices.push_back(Vertex{"g", RandomPose(rng, 0.3), false});
  const int n = 1 + static_cast<int>(u(rng) * 4);
  for (int c = 0; c < n; ++c) {
    Mechanism m;
    m.name = "m" + std::to_string(c);
    Edge e{"wa", "w", "a", {EdgeMode{{}, RandomJoint(rng)}}, std::nullopt};
    m.edges.push_back(e);
    // One joint per candidate keeps the whole reachable belief space small
    // enough for the value-iteration reference; chains are tested in sim_test.
    m.edges.push_back(RigidEdge("ag", "a", "g"));
    p.candidates.push_back(m);
  }
  if (u(rng) < 0.6) {
    double total = 0.0;
    for (int c = 0; c < n; ++c) {
      p.belief.push_back(0.1 + u(rng));
      total += p.belief.back();
    }
    for (double& b : p.belief) b /= total;
  }
  p.actions.sphere_samples = 6 + 2 * static_cast<std::uint32_t>(u(rng) * 3);
  p.actions.step = 0.05;
  p.options.epsilon = 1e-10;
  p.options.dead_end_cost = 30.0;
  p.goal.vertex = "g";
  if (u(rng) < 0.7) {
    p.goal.displacement = 0.05 + 0.1 * u(rng);
  } else {
    // A target a few random actions away under candidate 0.
    Problem walk = p;
    walk.goal.displacement = 0.1;  // any valid goal: only Simulate is used
    for (int k = 0; k < 3; ++k) {
      const State y = Simulate(walk, 0, RandomUnit(rng));
      for (std::size_t v = 0; v < y.size(); ++v) walk.vertices[v].pose = y[v];
    }
    p.goal.kind = Goal::Kind::kTarget;
    p.goal.target = walk.vertices[2].pose;
    p.goal.position_tolerance = 0.02;
  }
  return p;
}

TEST(LaoStar, MatchesValueIterationOnRandomSmallProblems) {
  int reached_goal = 0;
  int checked = 0;
  int tightened = 0;  // belief states whose tight bound is above the cheap one
  int cheap_over = 0;  // belief states where the cheap bound is above the value
  std::uint64_t lao_expansions = 0;
  std::uint64_t vi_expansions = 0;
  for (std::uint64_t seed = 0; seed < 220; ++seed) {
    const Problem p = RandomProblem(seed);
    const BeliefMdp mdp(p);
    // A belief state is a tolerance cell represented by the first exact state
    // generated in it. Value iteration enumerates every reachable cell; LAO*
    // then searches the same cells, so both solve exactly one MDP.
    SearchGraph graph(mdp);
    const PlanResult vi = SolveValueIteration(graph, Termination());
    EXPECT_EQ(convert::CheckPolicy(p, vi), "") << "seed " << seed << ", value iteration";
    // The tight bound LAO* asks for at its tips (a hinge's arc at the rate
    // along its tangent): never below the cheap one, and never above the
    // value where the cheap one is not. The cheap closed form itself exceeds
    // the value on a few states off their candidate's circle (49 of the
    // ~500,000 when this was written: a representative another candidate's
    // motion made, where the 2 × tolerance slack falls short; docs/planner.md,
    // "Known limitations"); LAO* still finds value iteration's cost.
    for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
      const SearchNode& node = graph.nodes()[n];
      const double h = mdp.EvalHeuristic(graph.state(n), node.mask);
      const double tight = mdp.EvalHeuristic(graph.state(n), node.mask, true);
      EXPECT_GE(tight, h - 1e-9) << "seed " << seed << ", node " << n;
      if (h <= node.value + 1e-6) {
        EXPECT_LE(tight, node.value + 1e-6) << "seed " << seed << ", node " << n << ", h " << h;
      } else {
        ++cheap_over;
      }
      if (tight > h + 1e-9) ++tightened;
      ++checked;
    }
    graph.ForgetExpansions();
    const PlanResult lao = SolveLaoStar(graph, Termination());
    EXPECT_EQ(convert::CheckPolicy(p, lao), "") << "seed " << seed << ", LAO*";
    ASSERT_NE(vi.status, PlanStatus::kBudgetExhausted) << "seed " << seed;
    EXPECT_NEAR(lao.expected_cost, vi.expected_cost, 1e-6) << "seed " << seed;
    EXPECT_EQ(lao.status, vi.status) << "seed " << seed;
    EXPECT_LE(lao.stats.expansions, vi.stats.expansions) << "seed " << seed;
    lao_expansions += lao.stats.expansions;
    vi_expansions += vi.stats.expansions;
    if (lao.status == PlanStatus::kOptimal) ++reached_goal;
  }
  // The set must exercise real planning, not only trivially infeasible problems.
  EXPECT_GT(reached_goal, 100);
  EXPECT_LT(static_cast<double>(lao_expansions), 0.6 * static_cast<double>(vi_expansions));
  EXPECT_GT(tightened, checked / 100);
  EXPECT_LT(cheap_over, checked / 5000);
  std::printf("%d belief states, the tight bound above the cheap one on %d, the cheap one above the value on %d\n",
              checked, tightened, cheap_over);
}

TEST(LaoStar, PicksValueIterationsActionAtEveryPolicyNodeOnRandomSmallProblems) {
  // Both solvers back up with one tie rule (nearest successors, then the
  // earlier action), so on one MDP they must return the same policy, not
  // only the same cost.
  int compared = 0;
  for (std::uint64_t seed = 0; seed < 120; ++seed) {
    const Problem p = RandomProblem(seed);
    const BeliefMdp mdp(p);
    SearchGraph graph(mdp);
    const PlanResult vi = SolveValueIteration(graph, Termination());
    graph.ForgetExpansions();
    const PlanResult lao = SolveLaoStar(graph, Termination());
    ASSERT_EQ(lao.policy.nodes.size(), vi.policy.nodes.size()) << "seed " << seed;
    for (std::size_t i = 0; i < lao.policy.nodes.size(); ++i) {
      EXPECT_EQ(lao.policy.nodes[i].action, vi.policy.nodes[i].action) << "seed " << seed << ", node " << i;
      if (lao.policy.nodes[i].action >= 0) ++compared;
    }
  }
  EXPECT_GT(compared, 200);
}

TEST(LaoStar, TiedActionsGoToTheOneWhoseSuccessorIsNearerTheGoal) {
  // 0.08 m of a slide along x: a push of 0.9 along x moves 0.045 m, one of 1
  // moves 0.05 m, and either reaches the goal in two pushes (Q = 2 both).
  // The full push leaves 0.03 m to go against 0.035 m: it wins the tie in
  // whichever order the two are listed, under both solvers.
  const Eigen::Vector3d partial(0.9, std::sqrt(1.0 - 0.81), 0.0);
  const Eigen::Vector3d full = Eigen::Vector3d::UnitX();
  for (const bool full_first : {false, true}) {
    Problem p = testing::SlideProblem(0, 0.5);
    p.goal.displacement = 0.08;
    p.actions.forces = full_first ? std::vector<Eigen::Vector3d>{full, partial} : std::vector<Eigen::Vector3d>{partial, full};
    const int full_index = full_first ? 0 : 1;
    for (const SolverKind solver : {SolverKind::kLaoStar, SolverKind::kValueIteration}) {
      p.options.solver = solver;
      const PlanResult r = testing::PlanChecked(p);
      ASSERT_EQ(r.status, PlanStatus::kOptimal);
      EXPECT_DOUBLE_EQ(r.expected_cost, 2.0);
      EXPECT_EQ(r.policy.nodes[0].action, full_index) << "full push listed " << (full_first ? "first" : "second");
    }
  }
}

TEST(LaoStar, SingleJointWithTwoHundredDirectionsExpandsLittleBeyondItsPolicy) {
  // Regression: with 200 directions most actions of a state tie on the
  // heuristic's whole-action count, and the earliest tied action was
  // followed first; it often fell one push short, so each of the cabinet's
  // hinges took 40–83 expansions for a policy of 7 inner nodes.
  const Problem cabinet = MakeScenario("cabinet", 0).problem;
  int planned = 0;
  for (const Mechanism& m : cabinet.candidates) {
    Problem p = cabinet;
    p.candidates = {m};
    p.belief.clear();
    p.actions.forces.clear();
    p.actions.sphere_samples = 200;
    const PlanResult r = testing::PlanChecked(p);
    if (r.status != PlanStatus::kOptimal) continue;  // a hinge whose swing falls short
    ++planned;
    int inner = 0;
    for (const PolicyNode& node : r.policy.nodes) inner += !node.goal && !node.dead_end ? 1 : 0;
    EXPECT_LE(r.stats.expansions, 2u * static_cast<std::uint64_t>(inner)) << m.name;
  }
  EXPECT_GE(planned, 3);
}

TEST(LaoStar, PlanWithEitherSolverGivesTheSameCostOnTheCabinetLikeSlide) {
  Problem p = testing::SlideProblem(-0.1, 0.5);
  p.options.solver = SolverKind::kLaoStar;
  const PlanResult lao = testing::PlanChecked(p);
  p.options.solver = SolverKind::kValueIteration;
  const PlanResult vi = testing::PlanChecked(p);
  EXPECT_EQ(lao.status, PlanStatus::kOptimal);
  // Pushing in gives at most 0.1 m, short of the 0.2 m goal; pulling out
  // takes ceil(0.2 / (0.05 × 0.9287)) = 5 pushes, as in
  // SlideReachesItsGoalInTheFewestPushes.
  EXPECT_DOUBLE_EQ(lao.expected_cost, 5.0);
  EXPECT_NEAR(lao.expected_cost, vi.expected_cost, 1e-6);
  EXPECT_LT(lao.stats.expansions, vi.stats.expansions);
}

TEST(LaoStar, PolicyFromTheStartFollowsItsOutcomesToGoalsOrDeadEnds) {
  const PlanResult r = testing::PlanChecked(RandomProblem(3));
  ASSERT_FALSE(r.policy.nodes.empty());
  for (const PolicyNode& node : r.policy.nodes) {
    if (node.goal || node.dead_end) {
      EXPECT_EQ(node.action, -1);
      EXPECT_TRUE(node.outcomes.empty());
      continue;
    }
    ASSERT_GE(node.action, 0);
    double total = 0.0;
    for (const Outcome& o : node.outcomes) {
      EXPECT_LT(o.node, r.policy.nodes.size());
      EXPECT_FALSE(o.candidates.empty());
      total += o.probability;
    }
    EXPECT_NEAR(total, 1.0, 1e-9);
  }
}

TEST(LaoStar, ExpansionCapReturnsBudgetExhaustedWithAFrontier) {
  Problem p = testing::SlideProblem(0, 0.5);
  p.goal.displacement = 0.45;
  p.options.max_expansions = 2;
  const PlanResult r = testing::PlanChecked(p);
  EXPECT_EQ(r.status, PlanStatus::kBudgetExhausted);
  EXPECT_EQ(r.stats.expansions, 2u);
  bool frontier = false;
  for (const PolicyNode& node : r.policy.nodes) frontier = frontier || node.frontier;
  EXPECT_TRUE(frontier);
}

TEST(LaoStar, SetCancelFlagStopsTheSearch) {
  std::atomic<bool> cancel{true};
  const PlanResult r = testing::PlanChecked(testing::SlideProblem(0, 0.5), Termination().WithCancelFlag(&cancel));
  EXPECT_EQ(r.status, PlanStatus::kCancelled);
  EXPECT_EQ(r.stats.expansions, 0u);
}

TEST(LaoStar, SlideReachesItsGoalInTheFewestPushes) {
  // A unit force f moves the drawer by 0.05 m × f.x. The 20-force sphere set
  // has no exact +x: its largest x component is 0.9287 (force 8, z = 0.15),
  // so a push moves at most 0.05 × 0.9287 = 0.04643 m and 0.2 m takes
  // ceil(0.2 / 0.04643) = ceil(4.307) = 5 pushes at cost 1 each.
  const Problem p = testing::SlideProblem(0, 0.5);
  double best_x = 0.0;
  for (const Eigen::Vector3d& f : ResolveForces(p.actions)) best_x = std::max(best_x, f.x());
  ASSERT_NEAR(best_x, 0.9287, 1e-4);
  const PlanResult r = testing::PlanChecked(p);
  EXPECT_EQ(r.status, PlanStatus::kOptimal);
  EXPECT_DOUBLE_EQ(r.expected_cost, 5.0);
}

TEST(LaoStar, DrawerThatCannotReachTheGoalIsInfeasible) {
  Problem p = testing::SlideProblem(0, 0.1);  // 0.1 m of travel, 0.2 m asked
  const PlanResult r = testing::PlanChecked(p);
  EXPECT_EQ(r.status, PlanStatus::kInfeasible);
  EXPECT_DOUBLE_EQ(r.expected_cost, p.options.dead_end_cost);
}

}  // namespace
}  // namespace gkplan
