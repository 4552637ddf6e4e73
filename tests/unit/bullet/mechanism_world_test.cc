// SPDX-License-Identifier: Apache-2.0
// MechanismWorld: real Bullet worlds against the analytic truth of simple
// joints, limits, locks, the latch, and determinism.
#include <gtest/gtest.h>

#include <cmath>

#include "bullet/mechanism_world.h"
#include "core/gkgraph/gkgraph.h"
#include "core/scenarios/scenarios.h"

namespace gkplan::bullet {
namespace {

constexpr double kStep = 0.02;  // [m] a small step

Eigen::Isometry3d At(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

/// A fixed frame at the origin and a handle 0.3 m in front of it.
std::vector<Vertex> FrameAndHandle() { return {{"frame", At(0, 0, 0), true}, {"handle", At(0.3, 0, 0.5), false}}; }

Mechanism OneJoint(const Joint& joint) {
  Mechanism m;
  m.name = "one";
  m.edges.push_back({"e0", "frame", "handle", {{{}, joint}}, std::nullopt});
  return m;
}

Joint Slide(double upper) { return {JointType::kPrismatic, Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), 0.0, upper}; }

/// A hinge about W +z through the frame origin.
Joint Hinge(double upper) { return {JointType::kRevolute, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(), 0.0, upper}; }

struct Fixture {
  explicit Fixture(const Mechanism& m) : table(FrameAndHandle()), graph(table, m, "m") {}
  VertexTable table;
  GkGraph graph;
};

TEST(MechanismWorld, FreeDrawerMovesOneStepAlongItsAxisLessTheFriction) {
  const Fixture f(OneJoint(Slide(0.3)));
  const PhysicsSpec physics;
  MechanismWorld world(f.graph, f.table.start_state(), physics);
  ASSERT_EQ(world.num_links(), 1);
  const PushResult r = world.Push(1, Eigen::Vector3d::UnitX(), kStep);
  EXPECT_TRUE(r.settled);
  const double moved = r.state[1].translation().x() - 0.3;
  // The equilibrium stops friction / stiffness short of the set point.
  const double shortfall = physics.prismatic.friction / physics.hand_stiffness;
  EXPECT_NEAR(moved, kStep - shortfall, 0.5e-3) << "steps " << r.steps;
  EXPECT_NEAR(r.state[1].translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(r.state[1].translation().z(), 0.5, 1e-9);
  EXPECT_EQ(r.state[0].matrix(), f.table.start_state()[0].matrix());
  EXPECT_NEAR(world.joint_positions()[0], moved, 1e-9);
}

TEST(MechanismWorld, ForceAcrossTheDrawerDoesNotMoveIt) {
  const Fixture f(OneJoint(Slide(0.3)));
  MechanismWorld world(f.graph, f.table.start_state(), {});
  const PushResult r = world.Push(1, Eigen::Vector3d::UnitY(), kStep);
  EXPECT_TRUE(r.settled);
  EXPECT_LT((r.state[1].translation() - Eigen::Vector3d(0.3, 0, 0.5)).norm(), 1e-6);
}

TEST(MechanismWorld, DrawerStopsAtItsUpperLimit) {
  const Fixture f(OneJoint(Slide(0.05)));
  MechanismWorld world(f.graph, f.table.start_state(), {});
  for (int k = 0; k < 5; ++k) world.Push(1, Eigen::Vector3d::UnitX(), kStep);
  EXPECT_NEAR(world.state()[1].translation().x(), 0.35, 1e-3);
  // and at its lower limit when pushed back in
  for (int k = 0; k < 5; ++k) world.Push(1, -Eigen::Vector3d::UnitX(), kStep);
  EXPECT_NEAR(world.state()[1].translation().x(), 0.3, 1e-3);
}

TEST(MechanismWorld, HingeSwingsTheHandleOnItsCircle) {
  const Fixture f(OneJoint(Hinge(1.5)));
  MechanismWorld world(f.graph, f.table.start_state(), {});
  // Tangent of the circle at (0.3, 0, 0.5) about +z: +y.
  const PushResult r = world.Push(1, Eigen::Vector3d::UnitY(), kStep);
  const Eigen::Vector3d p = r.state[1].translation();
  EXPECT_NEAR(std::hypot(p.x(), p.y()), 0.3, 1e-6);  // stays on the circle
  EXPECT_NEAR(p.z(), 0.5, 1e-6);
  const double angle = std::atan2(p.y(), p.x());
  EXPECT_NEAR(angle * 0.3, kStep, 1e-3);
  // The handle turned with the door: its frame rotated by the same angle.
  EXPECT_NEAR(Eigen::AngleAxisd(r.state[1].linear()).angle(), angle, 1e-6);
}

TEST(MechanismWorld, RigidMechanismHasNoLinksAndDoesNotMove) {
  const Fixture f(OneJoint(Joint{}));
  MechanismWorld world(f.graph, f.table.start_state(), {});
  EXPECT_EQ(world.num_links(), 0);
  const PushResult r = world.Push(1, Eigen::Vector3d(1, 1, 1), 0.1);
  EXPECT_EQ(r.state[1].matrix(), f.table.start_state()[1].matrix());
}

TEST(MechanismWorld, SameWorldAndPushesGiveBitIdenticalStates) {
  const Scenario s = MakeScenario("latched-door", 3);
  const VertexTable table(s.problem.vertices);
  const GkGraph graph(table, s.problem.candidates[s.truth], "truth");
  const int grasp = table.Find("grasp");
  auto run = [&] {
    MechanismWorld world(graph, table.start_state(), {});
    for (const Eigen::Vector3d& f : SphereForces(20)) world.Push(grasp, f, kStep);
    return world.state();
  };
  const State a = run();
  const State b = run();
  for (std::size_t v = 0; v < a.size(); ++v) EXPECT_EQ(a[v].matrix(), b[v].matrix()) << "vertex " << v;
}

TEST(MechanismWorld, ParallelEdgesThatDisagreeLockTheDoor) {
  const Scenario s = MakeScenario("locked-cabinet", 1);
  const VertexTable table(s.problem.vertices);
  const int grasp = table.Find("grasp");
  for (const Mechanism& m : s.problem.candidates) {
    const GkGraph graph(table, m, "m");
    MechanismWorld world(graph, table.start_state(), {});
    for (const Eigen::Vector3d& f : SphereForces(20)) {
      const PushResult r = world.Push(grasp, f, 0.05);
      EXPECT_LT((r.state[grasp].translation() - table.start_state()[grasp].translation()).norm(), 1e-6) << m.name;
    }
  }
}

TEST(MechanismWorld, LatchHoldsUntilTheHandleHasTurnedThenTheDoorSwings) {
  const Scenario s = MakeScenario("latched-door", 0);
  const VertexTable table(s.problem.vertices);
  const GkGraph graph(table, s.problem.candidates[s.truth], "truth");
  const int grasp = table.Find("grasp");
  const int handle_edge = [&] {
    for (std::size_t e = 0; e < graph.edges().size(); ++e) {
      if (graph.edges()[e].id == "handle") return static_cast<int>(e);
    }
    return -1;
  }();
  ASSERT_GE(handle_edge, 0);
  int door = -1;  // a door marker: moving, not the grasp
  for (std::size_t v = 0; v < table.size(); ++v) {
    if (!table.vertices()[v].fixed && static_cast<int>(v) != grasp) door = static_cast<int>(v);
  }
  const Eigen::Vector3d door0 = table.start_state()[door].translation();
  // A held joint gives a little under load (Bullet corrects limit errors over
  // steps); well inside the 1 mm state tolerance.
  constexpr double kHeld = 5e-4;  // [m]
  MechanismWorld world(graph, table.start_state(), {});
  // Pulling the door open (+x, out of the wall) while latched: nothing moves.
  for (int k = 0; k < 3; ++k) world.Push(grasp, Eigen::Vector3d::UnitX(), 0.05);
  EXPECT_LT((world.state()[door].translation() - door0).norm(), kHeld);
  // Pushing the lever down turns it; the door stays until it is past 0.5 rad.
  double q = 0.0;
  for (int k = 0; k < 20 && q <= 0.55; ++k) {
    EXPECT_LT((world.state()[door].translation() - door0).norm(), kHeld) << "lever at " << q << " rad";
    world.Push(grasp, -Eigen::Vector3d::UnitZ(), 0.02);
    q = graph.JointCoordinate(handle_edge, world.state());
  }
  ASSERT_GT(q, 0.5);
  // Released: pulling now swings the door open.
  for (int k = 0; k < 3; ++k) world.Push(grasp, Eigen::Vector3d::UnitX(), 0.05);
  EXPECT_GT((world.state()[door].translation() - door0).norm(), 0.02);
}

}  // namespace
}  // namespace gkplan::bullet
