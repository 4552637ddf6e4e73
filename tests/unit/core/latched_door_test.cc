// SPDX-License-Identifier: Apache-2.0
// The latched door: a hinge that is rigid until the lever handle is turned
// past 0.5 rad (the G in GK-Graph, DESIGN.md §3).
#include <gtest/gtest.h>

#include <algorithm>

#include "core/gkgraph/gkgraph.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "checked_plan.h"

namespace gkplan {
namespace {

constexpr double kLatchRelease = 0.5;  // [rad] handle angle past which the hinge turns

class LatchedDoorTest : public ::testing::Test {
 protected:
  LatchedDoorTest()
      : scenario_(MakeScenario("latched-door", 0)),
        table_(scenario_.problem.vertices),
        truth_(table_, scenario_.problem.candidates[scenario_.truth], "truth") {
    for (std::size_t e = 0; e < truth_.edges().size(); ++e) {
      if (truth_.edges()[e].id == "handle") handle_ = static_cast<int>(e);
      if (truth_.edges()[e].modes.size() == 2 && hinge_ < 0) hinge_ = static_cast<int>(e);
    }
    for (const Vertex& v : scenario_.problem.vertices) {
      if (!v.fixed && v.id != "grasp") door_.push_back(table_.Find(v.id));
    }
  }

  double HandleAngle(const State& x) const { return truth_.JointCoordinate(handle_, x); }
  double HingeAngle(const State& x) const { return truth_.JointCoordinate(hinge_, x); }
  /// [m] the largest displacement of a door marker from the start.
  double DoorMoved(const State& x) const {
    double moved = 0.0;
    for (int k : door_) {
      moved = std::max(moved, (x[k].translation() - scenario_.problem.vertices[k].pose.translation()).norm());
    }
    return moved;
  }
  /// SIM from state `x` (the problem moved to it) under the true mechanism.
  State SimulateFrom(const State& x, const Eigen::Vector3d& force) const {
    Problem p = scenario_.problem;
    for (std::size_t k = 0; k < x.size(); ++k) p.vertices[k].pose = x[k];
    return Simulate(p, scenario_.truth, force);
  }

  /// Planning the door takes a while; every test reads the same policy.
  static const PlanResult& OptimalPlan() {
    static const PlanResult plan = testing::PlanChecked(MakeScenario("latched-door", 0).problem);
    return plan;
  }

  Scenario scenario_;
  VertexTable table_;
  GkGraph truth_;
  int handle_ = -1;
  int hinge_ = -1;
  std::vector<int> door_;
};

const Eigen::Vector3d kPull = Eigen::Vector3d::UnitX();       // toward the robot
const Eigen::Vector3d kPushDown = -Eigen::Vector3d::UnitZ();  // on the lever's end

TEST_F(LatchedDoorTest, EveryCandidateIsLatchedByTheHandle) {
  ASSERT_GE(handle_, 0);
  ASSERT_GE(hinge_, 0);
  for (const Mechanism& m : scenario_.problem.candidates) {
    int latched = 0;
    for (const Edge& e : m.edges) {
      if (e.modes.size() != 2) continue;
      ++latched;
      ASSERT_EQ(e.modes[0].when.size(), 1u);
      EXPECT_EQ(e.modes[0].when[0].edge, "handle");
      EXPECT_DOUBLE_EQ(e.modes[0].when[0].upper, kLatchRelease);
      EXPECT_EQ(e.modes[0].joint.type, JointType::kRigid);
      EXPECT_TRUE(e.modes[1].when.empty());
      EXPECT_NE(e.modes[1].joint.type, JointType::kRigid);
    }
    EXPECT_GE(latched, 1) << m.name;
  }
}

TEST_F(LatchedDoorTest, HingeStaysRigidUntilTheHandlePassesHalfARadian) {
  const State start = table_.start_state();
  EXPECT_LT(DoorMoved(SimulateFrom(start, kPull)), 1e-9);

  // One push turns the lever by less than 0.5 rad (a unit force moves its end
  // at most one 0.05 m step on a 0.1 m lever): still latched.
  const State turned_once = SimulateFrom(start, kPushDown);
  EXPECT_GT(HandleAngle(turned_once), 0.3);
  EXPECT_LE(HandleAngle(turned_once), kLatchRelease);
  EXPECT_LT(DoorMoved(turned_once), 1e-9);
  EXPECT_LT(DoorMoved(SimulateFrom(turned_once, kPull)), 1e-9);

  // A second push turns it past the latch; now a pull swings the door.
  const State turned_twice = SimulateFrom(turned_once, kPushDown);
  EXPECT_GT(HandleAngle(turned_twice), kLatchRelease);
  const State pulled = SimulateFrom(turned_twice, kPull);
  EXPECT_GT(DoorMoved(pulled), 0.01);
  EXPECT_GT(HingeAngle(pulled), 0.01);
}

TEST_F(LatchedDoorTest, OptimalPolicyTurnsTheHandleFirst) {
  const PlanResult& plan = OptimalPlan();
  ASSERT_EQ(plan.status, PlanStatus::kOptimal);
  const PolicyNode& start = plan.policy.nodes.at(0);
  ASSERT_GE(start.action, 0);
  ASSERT_FALSE(start.outcomes.empty());
  for (const Outcome& o : start.outcomes) {
    const State& x = plan.policy.nodes.at(o.node).vertices;
    EXPECT_GT(HandleAngle(x), 0.1) << "outcome node " << o.node;
    EXPECT_LT(DoorMoved(x), 1e-6) << "outcome node " << o.node;
  }
}

TEST_F(LatchedDoorTest, HingeOpensLaterInThePolicy) {
  const PlanResult& plan = OptimalPlan();
  bool opened = false;
  for (const PolicyNode& n : plan.policy.nodes) opened = opened || DoorMoved(n.vertices) > 0.01;
  EXPECT_TRUE(opened);
  bool reached = false;
  for (const PolicyNode& n : plan.policy.nodes) reached = reached || n.goal;
  EXPECT_TRUE(reached);
}

}  // namespace
}  // namespace gkplan
