// SPDX-License-Identifier: Apache-2.0
// CheckPolicy: real policies pass; copies of them with one invariant broken
// each fail with a message naming the node and the quantity.
#include "proto/convert/policy_check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "core/util/format.h"
#include "proto/convert/convert.h"

namespace gkplan::convert {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

/// A scenario made small (0.1 m goal, 8 actions), with `solver`.
Problem SmallScenario(const std::string& name, SolverKind solver = SolverKind::kLaoStar) {
  Problem problem = MakeScenario(name, 0).problem;
  problem.goal.displacement = 0.1;
  problem.actions.sphere_samples = 8;
  problem.options.solver = solver;
  // Value iteration enumerates the latched door's large belief space: a cap
  // keeps the test short (the policy is then BUDGET_EXHAUSTED).
  problem.options.max_expansions = 1000;
  return problem;
}

struct Planned {
  v1::PlanningProblem problem;
  v1::PlanResponse response;
};

Planned PlanProto(const Problem& problem) {
  return {ToProto(problem), ToProto(Plan(problem), "", problem.vertices)};
}

/// The cabinet with a non-uniform belief and a per-metre cost: outcomes split
/// the candidates, beliefs are not uniform, and costs depend on the states.
const Planned& Cabinet() {
  static const Planned planned = [] {
    Problem problem = SmallScenario("cabinet");
    const std::size_t n = problem.candidates.size();
    problem.belief.assign(n, 0.4 / static_cast<double>(n - 1));
    problem.belief[0] = 0.6;
    problem.cost.per_meter = 10.0;
    return PlanProto(problem);
  }();
  return planned;
}

/// The first node satisfying `pred`.
int FindNode(const v1::PlanResponse& response, const std::function<bool(const v1::PolicyNode&)>& pred) {
  for (const v1::PolicyNode& node : response.policy().nodes()) {
    if (pred(node)) return static_cast<int>(node.id());
  }
  ADD_FAILURE() << "no such node in the policy";
  return 0;
}

int Split(const v1::PlanResponse& r) {
  return FindNode(r, [](const v1::PolicyNode& n) { return n.outcomes_size() >= 2; });
}

/// CheckPolicy on a copy of the cabinet policy changed by `corrupt`.
std::string CheckCorrupted(const std::function<void(v1::PlanResponse&)>& corrupt) {
  v1::PlanResponse response = Cabinet().response;
  corrupt(response);
  return CheckPolicy(Cabinet().problem, response);
}

TEST(CheckPolicy, RealPoliciesOfEveryScenarioAndSolverPass) {
  for (const std::string& name : ScenarioNames()) {
    for (const SolverKind solver : {SolverKind::kLaoStar, SolverKind::kValueIteration}) {
      const Problem problem = SmallScenario(name, solver);
      const PlanResult result = Plan(problem);
      EXPECT_EQ(CheckPolicy(problem, result), "") << name;
    }
  }
  EXPECT_EQ(CheckPolicy(Cabinet().problem, Cabinet().response), "");
  ASSERT_GE(Cabinet().response.policy().nodes_size(), 4);
  EXPECT_EQ(Cabinet().response.status(), v1::OPTIMAL);
}

TEST(CheckPolicy, BudgetExhaustedPoliciesWithFrontierNodesPass) {
  Problem problem = SmallScenario("drawer");
  problem.goal.displacement = 0.3;
  problem.options.max_expansions = 5;
  const PlanResult result = Plan(problem);
  ASSERT_EQ(result.status, PlanStatus::kBudgetExhausted);
  bool frontier = false;
  for (const PolicyNode& node : result.policy.nodes) frontier = frontier || node.frontier;
  EXPECT_TRUE(frontier);
  EXPECT_EQ(CheckPolicy(problem, result), "");
}

TEST(CheckPolicy, OutcomeProbabilitiesMustSumToOne) {
  int node = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    node = Split(r);
    auto* o = r.mutable_policy()->mutable_nodes(node)->mutable_outcomes(0);
    o->set_probability(o->probability() * 0.5);
  });
  EXPECT_THAT(v, StartsWith(Format("node {}: outcome probabilities sum to 0.", node)));
  EXPECT_THAT(v, HasSubstr("expected 1 within 1e-09"));
}

TEST(CheckPolicy, OutcomeProbabilityMustBeTheBeliefMassOfItsCandidates) {
  int node = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    node = Split(r);
    auto* n = r.mutable_policy()->mutable_nodes(node);
    const double p0 = n->outcomes(0).probability();
    const double p1 = n->outcomes(1).probability();
    ASSERT_NE(p0, p1);
    n->mutable_outcomes(0)->set_probability(p1);
    n->mutable_outcomes(1)->set_probability(p0);
  });
  EXPECT_THAT(v, StartsWith(Format("node {}: outcomes[0].probability", node)));
  EXPECT_THAT(v, HasSubstr("the node's belief on the outcome's candidates"));
}

TEST(CheckPolicy, OutcomesMustNotShareACandidate) {
  int node = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    node = Split(r);
    auto* n = r.mutable_policy()->mutable_nodes(node);
    n->mutable_outcomes(1)->add_candidates(n->outcomes(0).candidates(0));
  });
  EXPECT_THAT(v, StartsWith(Format("node {}: outcomes[1]: candidate", node)));
  EXPECT_THAT(v, HasSubstr("is also in outcomes[0] (expected the outcomes to partition"));
}

TEST(CheckPolicy, OutcomesMustCoverEveryCandidateOfTheNode) {
  int node = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    // The last outcome goes, its probability to the first: the sum stays 1.
    node = Split(r);
    auto* n = r.mutable_policy()->mutable_nodes(node);
    const double p = n->outcomes(n->outcomes_size() - 1).probability();
    n->mutable_outcomes()->RemoveLast();
    n->mutable_outcomes(0)->set_probability(n->outcomes(0).probability() + p);
  });
  EXPECT_THAT(v, StartsWith(Format("node {}: candidate", node)));
  EXPECT_THAT(v, HasSubstr("is in no outcome (expected the outcomes to partition the node's candidates"));
}

TEST(CheckPolicy, OutcomeCandidatesMustHaveBeliefAtTheNode) {
  int node = 0;
  int ruled_out = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    // A node below a split, where some candidates are ruled out.
    node = FindNode(r, [](const v1::PolicyNode& n) {
      return n.outcomes_size() > 0 && std::find(n.belief().begin(), n.belief().end(), 0.0) != n.belief().end();
    });
    const auto& belief = r.policy().nodes(node).belief();
    ruled_out = static_cast<int>(std::find(belief.begin(), belief.end(), 0.0) - belief.begin());
    r.mutable_policy()->mutable_nodes(node)->mutable_outcomes(0)->add_candidates(static_cast<std::uint32_t>(ruled_out));
  });
  EXPECT_THAT(v, StartsWith(Format("node {}: outcomes[0]: candidate {} has belief 0 at the node", node, ruled_out)));
}

TEST(CheckPolicy, ANodeBeliefMustBeItsParentsRestrictedAndRenormalised) {
  int child = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    // Below a split, the parent's whole belief instead of its restriction.
    const int split = Split(r);
    child = static_cast<int>(r.policy().nodes(split).outcomes(0).node());
    *r.mutable_policy()->mutable_nodes(child)->mutable_belief() = r.policy().nodes(split).belief();
  });
  EXPECT_THAT(v, StartsWith(Format("node {}: belief[", child)));
  EXPECT_THAT(v, HasSubstr("'s belief restricted to its outcomes["));
  EXPECT_THAT(v, HasSubstr("and renormalised)"));
}

TEST(CheckPolicy, NodeZeroMustHoldTheRequestsStartState) {
  const std::string v = CheckCorrupted([](v1::PlanResponse& r) {
    auto* p = r.mutable_policy()->mutable_nodes(0)->mutable_vertices(1)->mutable_pose()->mutable_position();
    p->set_x(p->x() + 0.01);
  });
  EXPECT_THAT(v, StartsWith("node 0: vertices[1] ("));
  EXPECT_THAT(v, HasSubstr("expected the request's start position"));
}

TEST(CheckPolicy, NodeZeroMustHoldTheRequestsBelief) {
  v1::PlanningProblem problem = Cabinet().problem;
  const int n = problem.belief_size();
  for (int k = 0; k < n; ++k) problem.set_belief(k, 1.0 / n);
  const std::string v = CheckPolicy(problem, Cabinet().response);
  EXPECT_THAT(v, StartsWith("node 0: belief[0] is 0.6"));
  EXPECT_THAT(v, HasSubstr("(the request's belief)"));
}

TEST(CheckPolicy, EveryBeliefMustSumToOne) {
  const std::string v = CheckCorrupted([](v1::PlanResponse& r) {
    auto* belief = r.mutable_policy()->mutable_nodes(2)->mutable_belief();
    for (int k = 0; k < belief->size(); ++k) belief->Set(k, belief->Get(k) * 0.5);
  });
  EXPECT_EQ(v, "node 2: belief sums to 0.5, expected 1 within 1e-09");
}

TEST(CheckPolicy, ValuesMustSatisfyTheBellmanEquation) {
  int node = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    node = Split(r);
    auto* n = r.mutable_policy()->mutable_nodes(node);
    n->set_value(n->value() + 0.5);
    if (node == 0) r.set_expected_cost(n->value());
  });
  EXPECT_THAT(v, StartsWith(Format("node {}: value", node)));
  EXPECT_THAT(v, HasSubstr("(action cost plus the outcomes' probability-weighted values) within"));
}

TEST(CheckPolicy, ActionCostsCountTheMetresTheActionVertexMoved) {
  // The cabinet policy was planned at 10 per metre; checked as if the cost
  // were per action only, its values are too high.
  v1::PlanningProblem problem = Cabinet().problem;
  problem.mutable_cost()->set_per_meter(0.0);
  EXPECT_THAT(CheckPolicy(problem, Cabinet().response), HasSubstr("(action cost plus the outcomes' probability"));
}

TEST(CheckPolicy, GoalNodesHaveValueZero) {
  int node = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    node = FindNode(r, [](const v1::PolicyNode& n) { return n.goal(); });
    r.mutable_policy()->mutable_nodes(node)->set_value(1.0);
  });
  EXPECT_EQ(v, Format("node {}: a goal node with value 1, expected 0", node));
}

TEST(CheckPolicy, DeadEndNodesHaveTheDeadEndCost) {
  // Under one of the maybe-locked cabinet's candidates the door never opens.
  const Planned planned = PlanProto(SmallScenario("maybe-locked-cabinet"));
  v1::PlanResponse response = planned.response;
  const int node = FindNode(response, [](const v1::PolicyNode& n) { return n.dead_end(); });
  EXPECT_EQ(CheckPolicy(planned.problem, response), "");
  response.mutable_policy()->mutable_nodes(node)->set_value(999.0);
  EXPECT_EQ(CheckPolicy(planned.problem, response),
            Format("node {}: a dead-end node with value 999, expected the dead-end cost 1000", node));
}

TEST(CheckPolicy, ExpectedCostIsNodeZerosValue) {
  const std::string v = CheckCorrupted([](v1::PlanResponse& r) { r.set_expected_cost(r.expected_cost() + 1.0); });
  EXPECT_THAT(v, StartsWith("expected_cost: "));
  EXPECT_THAT(v, HasSubstr("expected node 0's value"));
}

TEST(CheckPolicy, OptimalPoliciesHaveNoFrontierNode) {
  int node = 0;
  const std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    node = FindNode(r, [](const v1::PolicyNode& n) { return n.goal(); });
    r.mutable_policy()->mutable_nodes(node)->set_goal(false);
    r.mutable_policy()->mutable_nodes(node)->set_frontier(true);
  });
  EXPECT_EQ(v, Format("node {}: a frontier node, but the status is OPTIMAL (only a search cut short leaves "
                      "frontier nodes)",
                      node));
}

TEST(CheckPolicy, OptimalPoliciesHaveNoCycleThatNeverEnds) {
  // The drawer with one candidate: node 0 has one outcome. Pointed back at
  // node 0, it is a loop that never reaches a goal.
  Problem drawer = SmallScenario("drawer");
  drawer.candidates.resize(1);
  drawer.belief.clear();
  const Planned planned = PlanProto(drawer);
  v1::PlanResponse response = planned.response;
  v1::PolicyNode start = response.policy().nodes(0);
  ASSERT_EQ(start.outcomes_size(), 1);
  start.mutable_outcomes(0)->set_node(0);
  response.mutable_policy()->clear_nodes();
  *response.mutable_policy()->add_nodes() = start;
  EXPECT_EQ(CheckPolicy(planned.problem, response),
            "node 0: in a cycle of non-terminal nodes that reaches no goal or dead end, but the status is OPTIMAL");
  // A search cut short may loop like that.
  response.set_status(v1::BUDGET_EXHAUSTED);
  EXPECT_EQ(CheckPolicy(planned.problem, response), "");
}

TEST(CheckPolicy, OptimalPoliciesReachAGoalAndInfeasibleOnesDoNot) {
  const std::string v = CheckCorrupted([](v1::PlanResponse& r) { r.set_status(v1::INFEASIBLE); });
  EXPECT_THAT(v, ::testing::MatchesRegex("node [0-9]+: a goal node, but the status is INFEASIBLE"));
  const Planned infeasible = PlanProto(SmallScenario("locked-cabinet"));
  ASSERT_EQ(infeasible.response.status(), v1::INFEASIBLE);
  EXPECT_EQ(CheckPolicy(infeasible.problem, infeasible.response), "");
  v1::PlanResponse response = infeasible.response;
  response.set_status(v1::OPTIMAL);
  EXPECT_EQ(CheckPolicy(infeasible.problem, response), "policy: no goal node, but the status is OPTIMAL");
}

TEST(CheckPolicy, TerminalNodesHaveNoActionAndOthersHaveOutcomes) {
  int node = 0;
  std::string v = CheckCorrupted([&](v1::PlanResponse& r) {
    node = Split(r);
    r.mutable_policy()->mutable_nodes(node)->set_goal(true);
  });
  EXPECT_THAT(v, StartsWith(Format("node {}: a goal node with action", node)));
  EXPECT_THAT(v, HasSubstr("expected -1 (terminal)"));
  v = CheckCorrupted([&](v1::PlanResponse& r) { r.mutable_policy()->mutable_nodes(node)->clear_outcomes(); });
  EXPECT_THAT(v, StartsWith(Format("node {}: action", node)));
  EXPECT_THAT(v, HasSubstr("has no outcomes"));
  v = CheckCorrupted([&](v1::PlanResponse& r) {
    auto* n = r.mutable_policy()->mutable_nodes(node);
    n->set_dead_end(true);
    n->set_goal(true);
  });
  EXPECT_EQ(v, Format("node {}: goal true, dead_end true, frontier false (expected at most one set)", node));
}

TEST(CheckPolicy, ActionsAndForcesComeFromTheActionSet) {
  std::string v = CheckCorrupted([](v1::PlanResponse& r) { r.mutable_policy()->mutable_nodes(0)->set_action(8); });
  EXPECT_THAT(v, StartsWith("node 0: action 8 is not in the action set (expected 0..7"));
  v = CheckCorrupted([](v1::PlanResponse& r) {
    auto* f = r.mutable_policy()->mutable_nodes(0)->mutable_force();
    f->set_x(f->x() + 0.1);
  });
  EXPECT_THAT(v, StartsWith("node 0: force ("));
  EXPECT_THAT(v, HasSubstr("(the force of action"));
}

TEST(CheckPolicy, NodesAreNumberedAndReachable) {
  std::string v = CheckCorrupted([](v1::PlanResponse& r) { r.mutable_policy()->mutable_nodes(3)->set_id(4); });
  EXPECT_EQ(v, "policy.nodes[3]: id 4, expected 3 (node k has id k)");
  v = CheckCorrupted([](v1::PlanResponse& r) {
    r.mutable_policy()->mutable_nodes(0)->mutable_outcomes(0)->set_node(
        static_cast<std::uint32_t>(r.policy().nodes_size()));
  });
  EXPECT_THAT(v, StartsWith("node 0: outcomes[0].node"));
  EXPECT_THAT(v, HasSubstr("does not exist (the policy has"));
  v = CheckCorrupted([](v1::PlanResponse& r) {
    const int goal = FindNode(r, [](const v1::PolicyNode& n) { return n.goal(); });
    v1::PolicyNode copy = r.policy().nodes(goal);
    copy.set_id(static_cast<std::uint32_t>(r.policy().nodes_size()));
    *r.mutable_policy()->add_nodes() = copy;
  });
  EXPECT_EQ(v, Format("node {}: not reachable from node 0 along outcomes", Cabinet().response.policy().nodes_size()));
}

TEST(CheckPolicy, EveryNodeHoldsTheRequestsVertices) {
  const std::string v =
      CheckCorrupted([](v1::PlanResponse& r) { r.mutable_policy()->mutable_nodes(1)->mutable_vertices()->RemoveLast(); });
  EXPECT_THAT(v, StartsWith("node 1: "));
  EXPECT_THAT(v, HasSubstr("vertices, expected"));
}

TEST(CheckPolicy, VertexIdsAndPosesAreTheRequests) {
  std::string v = CheckCorrupted([](v1::PlanResponse& r) {
    r.mutable_policy()->mutable_nodes(2)->mutable_vertices(0)->set_id("elsewhere");
  });
  EXPECT_THAT(v, StartsWith("node 2: vertices[0].id 'elsewhere', expected '"));
  v = CheckCorrupted([](v1::PlanResponse& r) {
    auto* q = r.mutable_policy()->mutable_nodes(2)->mutable_vertices(1)->mutable_pose()->mutable_orientation();
    q->set_w(0.0);
    q->set_x(0.0);
    q->set_y(0.0);
    q->set_z(0.0);
  });
  EXPECT_THAT(v, StartsWith("node 2: vertices[1].pose.orientation: "));
  v = CheckCorrupted([](v1::PlanResponse& r) {
    auto* q = r.mutable_policy()->mutable_nodes(0)->mutable_vertices(1)->mutable_pose()->mutable_orientation();
    q->set_w(std::sqrt(0.5));
    q->set_x(0.0);
    q->set_y(0.0);
    q->set_z(std::sqrt(0.5));
  });
  EXPECT_THAT(v, StartsWith("node 0: vertices[1] ("));
  EXPECT_THAT(v, HasSubstr("orientation differs from the request's start orientation"));
}

TEST(CheckPolicy, BeliefsAndOutcomesHoldProbabilitiesOfExistingCandidates) {
  std::string v = CheckCorrupted([](v1::PlanResponse& r) {
    auto* belief = r.mutable_policy()->mutable_nodes(1)->mutable_belief();
    belief->Set(0, belief->Get(0) + 1.5);
    belief->Set(1, belief->Get(1) - 1.5);
  });
  EXPECT_THAT(v, StartsWith("node 1: belief[0] is "));
  EXPECT_THAT(v, HasSubstr("expected a probability in [0, 1]"));
  v = CheckCorrupted([](v1::PlanResponse& r) {
    r.mutable_policy()->mutable_nodes(0)->mutable_outcomes(0)->add_candidates(99);
  });
  EXPECT_THAT(v, StartsWith("node 0: outcomes[0]: candidate 99 does not exist (there are "));
  v = CheckCorrupted([](v1::PlanResponse& r) {
    r.mutable_policy()->mutable_nodes(0)->mutable_outcomes(0)->set_probability(0.0);
  });
  EXPECT_EQ(v, "node 0: outcomes[0].probability 0, expected a probability in (0, 1]");
  v = CheckCorrupted([](v1::PlanResponse& r) {
    r.mutable_policy()->mutable_nodes(0)->mutable_outcomes(0)->clear_candidates();
  });
  EXPECT_EQ(v, "node 0: outcomes[0]: no candidates (expected at least one)");
  v = CheckCorrupted([](v1::PlanResponse& r) {
    r.mutable_policy()->mutable_nodes(1)->set_value(std::numeric_limits<double>::infinity());
  });
  EXPECT_EQ(v, "node 1: value inf is not finite");
}

TEST(CheckPolicy, AnInvalidRequestThrowsNamingTheField) {
  v1::PlanningProblem problem = Cabinet().problem;
  problem.mutable_cost()->set_per_action(-1.0);
  try {
    (void)CheckPolicy(problem, Cabinet().response);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), StartsWith("problem.cost.per_action"));
  }
}

TEST(CheckPolicy, AnUnspecifiedStatusIsAViolation) {
  const std::string v = CheckCorrupted([](v1::PlanResponse& r) { r.set_status(v1::PLAN_STATUS_UNSPECIFIED); });
  EXPECT_EQ(v, "status: PLAN_STATUS_UNSPECIFIED (expected OPTIMAL, BUDGET_EXHAUSTED or INFEASIBLE)");
}

}  // namespace
}  // namespace gkplan::convert
