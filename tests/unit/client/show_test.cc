// SPDX-License-Identifier: Apache-2.0
#include "client/show.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace gkplan::client {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

v1::Vertex At(const std::string& id, double x) {
  v1::Vertex vertex;
  vertex.set_id(id);
  vertex.mutable_pose()->mutable_position()->set_x(x);
  return vertex;
}

/// Node 0 pushes; candidate 0 moves the handle 0.1 m to goal node 1,
/// candidate 1 leaves it where it is (node 2, a dead end), candidate 2 reaches
/// frontier node 3, which leads back to the goal node 1.
v1::PlanResponse SmallPolicy() {
  v1::PlanResponse response;
  response.set_status(v1::BUDGET_EXHAUSTED);
  response.set_expected_cost(1.5);
  response.mutable_stats()->set_expansions(4);
  response.mutable_stats()->set_sim_calls(12);
  response.mutable_stats()->set_solution_size(4);
  response.mutable_stats()->set_planning_ms(0.25);
  auto add = [&](std::uint32_t id, double handle_x, std::vector<double> belief) {
    v1::PolicyNode* node = response.mutable_policy()->add_nodes();
    node->set_id(id);
    *node->add_vertices() = At("frame", 0.0);
    *node->add_vertices() = At("handle", handle_x);
    for (double b : belief) node->add_belief(b);
    node->set_action(-1);
    return node;
  };
  v1::PolicyNode* start = add(0, 0.3, {0.5, 0.25, 0.25});
  start->set_action(2);
  start->mutable_force()->set_x(1.0);
  auto outcome = [](v1::PolicyNode* node, std::uint32_t to, double p, std::uint32_t candidate) {
    v1::Outcome* o = node->add_outcomes();
    o->set_node(to);
    o->set_probability(p);
    o->add_candidates(candidate);
  };
  outcome(start, 1, 0.5, 0);
  outcome(start, 2, 0.25, 1);
  outcome(start, 3, 0.25, 2);
  add(1, 0.4, {1.0, 0.0, 0.0})->set_goal(true);
  add(2, 0.3, {0.0, 1.0, 0.0})->set_dead_end(true);
  v1::PolicyNode* frontier = add(3, 0.35, {0.0, 0.0, 1.0});
  frontier->set_frontier(true);
  frontier->set_action(0);
  outcome(frontier, 1, 1.0, 2);
  return response;
}

v1::PlanRequest SmallRequest() {
  v1::PlanRequest request;
  request.mutable_problem()->mutable_goal()->set_vertex("handle");
  for (const char* name : {"slide-x", "locked", "hinge"}) {
    request.mutable_problem()->add_candidates()->set_name(name);
  }
  return request;
}

TEST(SummarizePolicy, HeaderCarriesStatusCostAndStats) {
  const std::string text = SummarizePolicy(SmallPolicy(), nullptr, 6);
  EXPECT_THAT(text, StartsWith("status: BUDGET_EXHAUSTED\n"));
  EXPECT_THAT(text, HasSubstr("expected cost: 1.500\n"));
  EXPECT_THAT(text, HasSubstr("stats: 4 expansions, 12 SIM calls, solution size 4, 0.2"));
}

TEST(SummarizePolicy, NodesShowActionForceMarkersAndGoalDisplacement) {
  const v1::PlanRequest request = SmallRequest();
  const std::string text = SummarizePolicy(SmallPolicy(), &request, 6);
  EXPECT_THAT(text, HasSubstr("node 0: action 2 force (1.00, 0.00, 0.00); goal moved 0.000 m"));
  EXPECT_THAT(text, HasSubstr("  p=0.500 [slide-x] -> node 1: GOAL; goal moved 0.100 m"));
  EXPECT_THAT(text, HasSubstr("  p=0.250 [locked] -> node 2: DEAD END;"));
  EXPECT_THAT(text, HasSubstr("node 3: FRONTIER (not expanded); action 0"));
  EXPECT_THAT(text, HasSubstr("belief {slide-x: 0.500, locked: 0.250, hinge: 0.250}"));
}

TEST(SummarizePolicy, ZeroBeliefCandidatesAreLeftOut) {
  const v1::PlanRequest request = SmallRequest();
  const std::string text = SummarizePolicy(SmallPolicy(), &request, 6);
  EXPECT_THAT(text, HasSubstr("belief {locked: 1.000}"));
  EXPECT_THAT(text, Not(HasSubstr("slide-x: 0.000")));
}

TEST(SummarizePolicy, WithoutTheRequestCandidatesAreIndicesAndTheLargestMoveIsShown) {
  const std::string text = SummarizePolicy(SmallPolicy(), nullptr, 6);
  EXPECT_THAT(text, HasSubstr("p=0.500 [#0] -> node 1: GOAL; max moved 0.100 m (handle)"));
  EXPECT_THAT(text, HasSubstr("belief {#0: 0.500, #1: 0.250, #2: 0.250}"));
}

TEST(SummarizePolicy, ANodeReachedTwiceIsPrintedOnce) {
  const std::string text = SummarizePolicy(SmallPolicy(), nullptr, 6);
  EXPECT_THAT(text, HasSubstr("    p=1.000 [#2] -> node 1: shown above\n"));
}

TEST(SummarizePolicy, DepthLimitCutsTheTree) {
  const std::string text = SummarizePolicy(SmallPolicy(), nullptr, 0);
  EXPECT_THAT(text, HasSubstr("node 0: action 2"));
  EXPECT_THAT(text, HasSubstr("  ... 3 branch(es) below depth 0 (see --depth)\n"));
  EXPECT_THAT(text, Not(HasSubstr("node 1:")));
}

TEST(SummarizePolicy, EmptyPolicyHasNoStartNode) {
  v1::PlanResponse response;
  response.set_status(v1::INFEASIBLE);
  const std::string text = SummarizePolicy(response, nullptr, 6);
  EXPECT_THAT(text, StartsWith("status: INFEASIBLE\n"));
  EXPECT_THAT(text, HasSubstr("policy: no start node\n"));
}

}  // namespace
}  // namespace gkplan::client
