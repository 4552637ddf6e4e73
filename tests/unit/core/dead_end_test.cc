// SPDX-License-Identifier: Apache-2.0
// Objects that may not move at all (docs/design.md §5, dead ends).
#include <gtest/gtest.h>

#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "checked_plan.h"

namespace gkplan {
namespace {

// [actions] A generous bound on what opening an unlocked door costs, testing
// included: 0.3 m at 0.05 m a step is 6 pulls, a few more to tell the axes apart.
constexpr double kMovingCostBound = 40.0;

std::uint32_t IndexOf(const Problem& p, const std::string& name) {
  for (std::uint32_t i = 0; i < p.candidates.size(); ++i) {
    if (p.candidates[i].name == name) return i;
  }
  ADD_FAILURE() << "no candidate " << name;
  return 0;
}

TEST(DeadEndTest, NoActionMovesTheLockedCabinetUnderAnyCandidate) {
  const Scenario s = MakeScenario("locked-cabinet", 0);
  for (std::uint32_t i = 0; i < s.problem.candidates.size(); ++i) {
    for (const Eigen::Vector3d& f : ResolveForces(s.problem.actions)) {
      const State x = Simulate(s.problem, i, f);
      for (std::size_t k = 0; k < x.size(); ++k) {
        EXPECT_LT((x[k].translation() - s.problem.vertices[k].pose.translation()).norm(), 1e-9)
            << s.problem.candidates[i].name;
      }
    }
  }
}

TEST(DeadEndTest, LockedCabinetIsInfeasibleWithoutExpandingTheStart) {
  // Every candidate locks the door (rigid, or two hinges or a slide and a
  // hinge that disagree), so no configuration in any joint range reaches the
  // goal: the start is hopeless before anything is expanded, and its cost is
  // the dead-end cost.
  const Scenario s = MakeScenario("locked-cabinet", 0);
  const PlanResult plan = testing::PlanChecked(s.problem);
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible);
  EXPECT_EQ(plan.stats.expansions, 0u);
  EXPECT_DOUBLE_EQ(plan.expected_cost, s.problem.options.dead_end_cost);
  ASSERT_FALSE(plan.policy.nodes.empty());
  EXPECT_TRUE(plan.policy.nodes[0].dead_end);
  EXPECT_EQ(plan.policy.nodes[0].action, -1);
}

class MaybeLockedCabinetTest : public ::testing::Test {
 protected:
  static const Scenario& Cabinet() {
    static const Scenario s = MakeScenario("maybe-locked-cabinet", 0);
    return s;
  }
  static const PlanResult& OptimalPlan() {
    static const PlanResult plan = testing::PlanChecked(Cabinet().problem);
    return plan;
  }
  static std::uint32_t Locked() { return IndexOf(Cabinet().problem, "locked"); }
};

TEST_F(MaybeLockedCabinetTest, PolicyTestsTheDoor) {
  const PlanResult& plan = OptimalPlan();
  EXPECT_EQ(plan.status, PlanStatus::kOptimal);
  ASSERT_FALSE(plan.policy.nodes.empty());
  EXPECT_FALSE(plan.policy.nodes[0].dead_end);
  EXPECT_GE(plan.policy.nodes[0].action, 0);
}

TEST_F(MaybeLockedCabinetTest, ExpectedCostPricesTheRiskOfTheLock) {
  const PlanResult& plan = OptimalPlan();
  const double dead_end_cost = Cabinet().problem.options.dead_end_cost;
  const double b_locked = Cabinet().problem.belief[Locked()];
  EXPECT_GE(plan.expected_cost, dead_end_cost * b_locked);
  EXPECT_LT(plan.expected_cost, dead_end_cost * b_locked + kMovingCostBound * Cabinet().problem.cost.per_action);
}

TEST_F(MaybeLockedCabinetTest, PolicyGivesUpOnlyWhenSureTheDoorIsLocked) {
  const PlanResult& plan = OptimalPlan();
  int dead_ends = 0;
  for (const PolicyNode& n : plan.policy.nodes) {
    if (!n.dead_end) continue;
    ++dead_ends;
    EXPECT_NEAR(n.belief.at(Locked()), 1.0, 1e-9) << "dead end node " << n.id;
    EXPECT_EQ(n.action, -1);
  }
  EXPECT_GE(dead_ends, 1);
}

}  // namespace
}  // namespace gkplan
