// SPDX-License-Identifier: Apache-2.0
// Goal.origin: a displacement goal measured from a given point, so that a
// replan mid-episode keeps the episode's start (robot_bridge/executive).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/planner.h"
#include "core/scenarios/scenarios.h"

namespace gkplan {
namespace {

/// The drawer known to be a slide, pulled `out` [m] along +x from its start.
Problem SlideDrawerPulled(double out) {
  Problem p = MakeScenario("drawer", 0).problem;
  p.candidates = {p.candidates[0]};  // "slide"
  p.belief = {1.0};
  for (Vertex& v : p.vertices) {
    if (!v.fixed) v.pose.translation().x() += out;
  }
  p.actions.forces = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX()};
  return p;
}

TEST(GoalOriginTest, DisplacementIsMeasuredFromTheOrigin) {
  // 0.1 m out of a 0.3 m goal: 0.2 m (4 pulls of 5 cm) are left from the
  // origin, 0.3 m (6 pulls) from the pulled state itself.
  Problem p = SlideDrawerPulled(0.1);
  const PlanResult from_here = Plan(p);
  EXPECT_NEAR(from_here.expected_cost, 6.0, 1e-9);
  p.goal.origin = MakeScenario("drawer", 0).problem.vertices[6].pose.translation();
  const PlanResult from_origin = Plan(p);
  EXPECT_NEAR(from_origin.expected_cost, 4.0, 1e-9);
  // Pushing back in cannot reach the goal from the origin (the drawer closes
  // 0.2 m from there): every step of the policy pulls.
  for (const PolicyNode& node : from_origin.policy.nodes) {
    if (node.action >= 0) {
      EXPECT_GT(node.force.x(), 0.0);
    }
  }
}

TEST(GoalOriginTest, AStateAlreadyFarEnoughFromTheOriginIsAGoal) {
  Problem p = SlideDrawerPulled(0.3);
  p.goal.origin = MakeScenario("drawer", 0).problem.vertices[6].pose.translation();
  const PlanResult r = Plan(p);
  ASSERT_FALSE(r.policy.nodes.empty());
  EXPECT_TRUE(r.policy.nodes[0].goal);
  EXPECT_EQ(r.expected_cost, 0.0);
}

TEST(GoalOriginTest, ANonFiniteOriginIsRejected) {
  Problem p = SlideDrawerPulled(0.0);
  p.goal.origin = Eigen::Vector3d(0.0, std::nan(""), 0.0);
  try {
    ValidateProblem(p);
    ADD_FAILURE() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "goal.origin: not finite");
  }
}

}  // namespace
}  // namespace gkplan
