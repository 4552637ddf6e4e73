// SPDX-License-Identifier: Apache-2.0
// The latched door: a hinge that is rigid until the lever handle is turned
// past 0.5 rad (the G in GK-Graph, docs/design.md §3); and a sliding door
// whose latch lets it give a little, where the order of the actions matters.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/gkgraph/gkgraph.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "checked_plan.h"
#include "test_problems.h"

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

  // One push turns the lever by less than 0.5 rad: still latched. The push
  // is 10 sub-steps of 0.005 m; the lever starts horizontal, so at angle θ
  // the downward force has tangential component cos θ and a sub-step turns
  // the 0.1 m lever by 0.005 cos θ / 0.1 = 0.05 cos θ: θ10 = 0.4829929 rad.
  const State turned_once = SimulateFrom(start, kPushDown);
  EXPECT_NEAR(HandleAngle(turned_once), 0.4829929257623495, 1e-12);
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

// A sliding door whose latch lets it give 0.02 m before it binds: at the
// start both a pull (the door) and a press (the latch button) move something,
// so the planner has a real choice. Vertices: the fixed frame "w", the door
// "door" 0.2 m in front of it and the latch button "latch" 0.1 m above the
// door. The door slides along +x, [0, 0.02] m while the button is pressed
// less than 0.01 m, [0, 0.5] m once it is pressed further; the button slides
// along -z, [0, 0.05] m. Forces act on the button: a unit pull +x or a unit
// press -z, each moving what it can by one 0.05 m step. Goal: the door 0.3 m
// from the start; one action costs 1, distance nothing.
Problem SlidingDoorThatGivesBeforeTheLatchBinds() {
  using testing::At;
  Problem p;
  p.vertices = {{"w", At(0, 0, 0), true}, {"door", At(0.2, 0, 0), false}, {"latch", At(0.2, 0, 0.1), false}};
  Joint given;
  given.type = JointType::kPrismatic;
  given.axis = Eigen::Vector3d::UnitX();
  given.upper = 0.02;
  Joint free = given;
  free.upper = 0.5;
  Joint button;
  button.type = JointType::kPrismatic;
  button.axis = -Eigen::Vector3d::UnitZ();
  button.upper = 0.05;
  Mechanism m;
  m.name = "latched-slide";
  // Explicit references keep the coordinates absolute when the problem is
  // rebuilt from a later state (below).
  m.edges.push_back(Edge{"slide", "w", "door", {EdgeMode{{Condition{"button", -1.0, 0.01}}, given}, EdgeMode{{}, free}},
                         p.vertices[0].pose.inverse() * p.vertices[1].pose});
  m.edges.push_back(Edge{"button", "door", "latch", {EdgeMode{{}, button}},
                         p.vertices[1].pose.inverse() * p.vertices[2].pose});
  p.candidates.push_back(m);
  p.goal.vertex = "door";
  p.goal.displacement = 0.3;
  p.actions.vertex = "latch";
  p.actions.forces = {kPull, kPushDown};
  p.actions.step = 0.05;
  return p;
}

TEST(LatchedSlidingDoor, OptimalPolicyPressesTheLatchBeforeItPulls) {
  // Press first: 1 press (0.05 m > 0.01 m frees the door), then
  // ceil(0.3 / 0.05) = 6 pulls: 7 actions.
  // Pull first: the door gives 0.02 m and binds (1 action), 1 press, then
  // ceil((0.3 - 0.02) / 0.05) = ceil(5.6) = 6 pulls: 8 actions. The first
  // pull's 0.02 m never saves a later one.
  const Problem p = SlidingDoorThatGivesBeforeTheLatchBinds();
  const PlanResult plan = testing::PlanChecked(p);
  ASSERT_EQ(plan.status, PlanStatus::kOptimal);
  EXPECT_DOUBLE_EQ(plan.expected_cost, 7.0);
  const PolicyNode& start = plan.policy.nodes.at(0);
  ASSERT_GE(start.action, 0);
  EXPECT_EQ(ActionForce(p, static_cast<std::uint32_t>(start.action)), kPushDown);

  // Both actions move something at the start: the choice is real.
  const State pulled = Simulate(p, 0, kPull);
  EXPECT_NEAR(pulled[1].translation().x(), 0.2 + 0.02, 1e-12);
  EXPECT_NEAR(Simulate(p, 0, kPushDown)[2].translation().z(), 0.1 - 0.05, 1e-12);

  // The best policy that pulls first: that pull, then the best from where it
  // left the door, whose goal is the same place (0.28 m further on).
  Problem after_pull = p;
  for (std::size_t k = 0; k < pulled.size(); ++k) after_pull.vertices[k].pose = pulled[k];
  after_pull.goal.displacement = 0.3 - 0.02;
  const PlanResult rest = testing::PlanChecked(after_pull);
  ASSERT_EQ(rest.status, PlanStatus::kOptimal);
  EXPECT_DOUBLE_EQ(1.0 + rest.expected_cost, 8.0);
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
