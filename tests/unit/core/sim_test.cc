// SPDX-License-Identifier: Apache-2.0
// The kinematic simulator, against the paper's Fig. 2 and simple joints.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/bmdp/belief_mdp.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "test_problems.h"

namespace gkplan {
namespace {

using testing::At;
using testing::JointEdge;
using testing::RigidEdge;

constexpr double kStep = 0.05;  // [m] per unit force

// The 1-D drawer of paper Fig. 2: v1..v6 on the cabinet (fixed), v7 and v8 on
// the drawer front; v4->v7 and v5->v8 prismatic along +x, the other 8 edges
// rigid. The drawer starts 0.1 m open, so it can be pushed in.
Problem Fig2Drawer() {
  Problem p;
  const double ys[] = {-0.2, 0.0, 0.2};
  for (int k = 0; k < 3; ++k) {
    p.vertices.push_back(Vertex{"v" + std::to_string(k + 1), At(0, ys[k], 0.3), true});
    p.vertices.push_back(Vertex{"v" + std::to_string(k + 4), At(0, ys[k], 0.0), true});
  }
  p.vertices.push_back(Vertex{"v7", At(0.1, -0.1, 0.05), false});
  p.vertices.push_back(Vertex{"v8", At(0.1, 0.1, 0.05), false});
  Mechanism m;
  m.name = "drawer";
  const char* rigid[][2] = {{"v1", "v2"}, {"v2", "v3"}, {"v3", "v4"}, {"v4", "v5"},
                            {"v5", "v6"}, {"v6", "v1"}, {"v1", "v4"}, {"v7", "v8"}};
  int k = 0;
  for (const auto& r : rigid) m.edges.push_back(RigidEdge("r" + std::to_string(k++), r[0], r[1]));
  m.edges.push_back(JointEdge("p47", "v4", "v7", JointType::kPrismatic, Eigen::Vector3d::UnitX(),
                              Eigen::Vector3d::Zero(), -0.1, 0.4));
  m.edges.push_back(JointEdge("p58", "v5", "v8", JointType::kPrismatic, Eigen::Vector3d::UnitX(),
                              Eigen::Vector3d::Zero(), -0.1, 0.4));
  p.candidates.push_back(m);
  p.goal.vertex = "v7";
  p.goal.displacement = 0.3;
  p.actions.step = kStep;
  return p;
}

State Push(const Problem& base, const State& x, double fx) {
  Problem p = base;
  for (std::size_t k = 0; k < x.size(); ++k) p.vertices[k].pose = x[k];
  return Simulate(p, 0, Eigen::Vector3d(fx, 0, 0));
}

double DrawerX(const State& x) { return x[6].translation().x(); }

TEST(Fig2Drawer, ForceOfMinusOnePushesTheDrawerInOneStep) {
  const Problem p = Fig2Drawer();
  const State g1 = VertexTable(p.vertices).start_state();
  const State g2 = Push(p, g1, -1.0);
  EXPECT_NEAR(DrawerX(g2), 0.1 - kStep, 1e-9);
  EXPECT_NEAR(g2[7].translation().x(), 0.1 - kStep, 1e-9);  // v8 moves with v7
  for (int k = 0; k < 6; ++k) EXPECT_TRUE(g2[k].isApprox(g1[k])) << "cabinet vertex v" << k + 1 << " moved";
}

TEST(Fig2Drawer, ForceOfOneOpensTheDrawerOneStep) {
  const Problem p = Fig2Drawer();
  const State g3 = Push(p, VertexTable(p.vertices).start_state(), 1.0);
  EXPECT_NEAR(DrawerX(g3), 0.1 + kStep, 1e-9);
}

TEST(Fig2Drawer, ForceOfThreeMovesThreeSteps) {
  const Problem p = Fig2Drawer();
  const State g1 = VertexTable(p.vertices).start_state();
  EXPECT_NEAR(DrawerX(Push(p, g1, 3.0)), 0.1 + 3 * kStep, 1e-9);
}

TEST(Fig2Drawer, BothPathsToG4MeetInTheSameState) {
  const Problem p = Fig2Drawer();
  const State g1 = VertexTable(p.vertices).start_state();
  const State via_g3 = Push(p, Push(p, g1, 1.0), 1.0);
  const State via_g2 = Push(p, Push(p, g1, -1.0), 3.0);
  EXPECT_TRUE(SameState(via_g3, via_g2, 1e-3, 0.5 * std::numbers::pi / 180));
  // And the planner sees one belief state, not two.
  const BeliefMdp mdp(p);
  EXPECT_EQ(mdp.MakeKey(via_g3, 1), mdp.MakeKey(via_g2, 1));
}

TEST(Fig2Drawer, ForceAcrossTheAxisDoesNotMoveTheDrawer) {
  Problem p = Fig2Drawer();
  const State g1 = VertexTable(p.vertices).start_state();
  const State y = Simulate(p, 0, Eigen::Vector3d(0, 1, 1));
  EXPECT_TRUE(SameState(y, g1, 1e-12, 1e-12));
}

TEST(Fig2Drawer, PushingPastTheLimitStopsAtTheLimit) {
  Problem p = Fig2Drawer();
  const State y = Simulate(p, 0, Eigen::Vector3d(-5, 0, 0));  // asks for 0.25 m in, only 0.1 m allowed
  EXPECT_NEAR(DrawerX(y), 0.0, 1e-9);
}

// A door hinged about z through the origin; the handle 0.5 m from the hinge.
Problem Door() {
  Problem p;
  p.vertices.push_back(Vertex{"frame", At(0, 0, 0), true});
  p.vertices.push_back(Vertex{"handle", At(0, 0.5, 0), false});
  Mechanism m;
  m.name = "hinge";
  m.edges.push_back(JointEdge("h", "frame", "handle", JointType::kRevolute, -Eigen::Vector3d::UnitZ(),
                              Eigen::Vector3d::Zero(), 0.0, 1.75));
  p.candidates.push_back(m);
  p.goal.vertex = "handle";
  p.goal.displacement = 0.3;
  return p;
}

/// [rad] The door's angle after a unit +x pull: 10 sub-steps of
/// θ ← θ + (0.005 m / 0.5 m) cos θ from θ = 0 (see the test below).
double HingeAngleAfterOnePull() {
  double theta = 0.0;
  for (int k = 0; k < 10; ++k) theta += 0.01 * std::cos(theta);
  return theta;
}

TEST(KinematicSim, TangentUnitForceMovesAHingedVertexOneStepOfArc) {
  const Problem p = Door();
  const State y = Simulate(p, 0, Eigen::Vector3d(1, 0, 0));
  const double angle = std::atan2(y[1].translation().x(), y[1].translation().y());
  // The step is taken in ceil(0.05 / 0.005) = 10 sub-steps of h = 0.005 m.
  // At angle θ the fixed +x force has tangential component cos θ, so on the
  // r = 0.5 m circle a sub-step turns the door by h cos θ / r = 0.01 cos θ:
  // θ10 = 0.0998578 rad, an arc of r θ10 = 0.0499289 m, a little under one
  // step because the tangent turns away from the force.
  EXPECT_NEAR(angle, HingeAngleAfterOnePull(), 1e-12);
  EXPECT_NEAR(angle * 0.5, 0.0499289, 1e-7);
  EXPECT_NEAR(y[1].translation().norm(), 0.5, 1e-12);  // stays on its circle
}

TEST(KinematicSim, RadialForceDoesNotTurnAHinge) {
  const Problem p = Door();
  const State y = Simulate(p, 0, Eigen::Vector3d(0, 1, 0));
  EXPECT_TRUE(SameState(y, VertexTable(p.vertices).start_state(), 1e-12, 1e-12));
}

TEST(KinematicSim, HingeDoesNotOpenPastItsLowerLimit) {
  const Problem p = Door();
  const State y = Simulate(p, 0, Eigen::Vector3d(-1, 0, 0));
  EXPECT_TRUE(SameState(y, VertexTable(p.vertices).start_state(), 1e-12, 1e-12));
}

TEST(KinematicSim, RotationCarriesTheVertexOrientation) {
  const Problem p = Door();
  const State y = Simulate(p, 0, Eigen::Vector3d(1, 0, 0));
  const double turned = Eigen::AngleAxisd(y[1].linear()).angle();
  EXPECT_NEAR(turned, HingeAngleAfterOnePull(), 1e-12);
}

TEST(KinematicSim, SimulationIsDeterministic) {
  const Problem p = Door();
  const State a = Simulate(p, 0, Eigen::Vector3d(0.7, 0.2, 0.1));
  const State b = Simulate(p, 0, Eigen::Vector3d(0.7, 0.2, 0.1));
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].matrix(), b[k].matrix());
}

// A door hinged about -z at the origin whose hinge is rigid until a latch
// slide on the door (vertex "latch", pushed down along -z) passes 0.02 m.
Problem LatchedDoor() {
  Problem p;
  p.vertices.push_back(Vertex{"w", At(0, 0, 0), true});
  p.vertices.push_back(Vertex{"door", At(0, 0.5, 0), false});
  p.vertices.push_back(Vertex{"latch", At(0, 0.5, 0.1), false});
  Mechanism m;
  Edge hinge = JointEdge("hinge", "w", "door", JointType::kRevolute, -Eigen::Vector3d::UnitZ(),
                         Eigen::Vector3d::Zero(), 0.0, 1.75);
  hinge.modes.insert(hinge.modes.begin(), EdgeMode{{Condition{"slide", -10.0, 0.02}}, Joint{}});
  m.edges.push_back(hinge);
  m.edges.push_back(JointEdge("slide", "door", "latch", JointType::kPrismatic, -Eigen::Vector3d::UnitZ(),
                              Eigen::Vector3d::Zero(), 0.0, 0.05));
  p.candidates.push_back(m);
  p.goal.vertex = "latch";
  p.goal.displacement = 0.3;
  return p;
}

TEST(KinematicSim, LatchedHingeStaysRigidUnderAPull) {
  const Problem p = LatchedDoor();
  const State y = Simulate(p, 0, Eigen::Vector3d(1, 0, 0));
  EXPECT_TRUE(SameState(y, VertexTable(p.vertices).start_state(), 1e-12, 1e-12));
}

TEST(KinematicSim, LatchReleasedMidActionLetsTheRestOfTheActionMoveTheDoor) {
  // Pull and push down at once: the first ~40% of the action moves the latch
  // past 0.02 m, then the hinge frees and the rest of the pull opens the door.
  const Problem p = LatchedDoor();
  const State y = Simulate(p, 0, Eigen::Vector3d(1, 0, -1));
  const double door_x = y[1].translation().x();
  const double slide = 0.1 - (y[2].translation().z());
  EXPECT_GT(slide, 0.02);
  EXPECT_GT(door_x, 0.01);
  EXPECT_LT(door_x, 0.05);  // not the whole action: the first part went into the latch
}

// Regression: parallel hinge edges carry their axes in their own frame
// markers' frames, and 2 mm of marker noise used to make them disagree, which
// locked the door (the grasp moved 0 m instead of 0.049 m).
TEST(KinematicSim, MarkerNoiseDoesNotLockParallelHingeEdges) {
  Scenario s = MakeScenario("cabinet", 0);
  s.problem.vertices[0].pose.translation().y() += 0.002;
  const int grasp = VertexTable(s.problem.vertices).Find(s.problem.goal.vertex);
  const State y = Simulate(s.problem, s.truth, Eigen::Vector3d(1, 0, 0));
  const double moved = (y[grasp].translation() - s.problem.vertices[grasp].pose.translation()).norm();
  EXPECT_GT(moved, 0.03);
}

}  // namespace
}  // namespace gkplan

namespace gkplan {
namespace {

bool SameBitsForTest(const State& a, const State& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t v = 0; v < a.size(); ++v) {
    if (a[v].matrix() != b[v].matrix()) return false;
  }
  return true;
}

TEST(KinematicSim, StateDependentOutcomeDoesNotDependOnTheCallsBeforeIt) {
  // The first sub-step of a state-dependent mechanism is kept per graph for
  // the next call from the same state. Outcomes must be those of a call with
  // nothing kept: from other states and graphs in between, after a graph is
  // destroyed and another (with other modes) built, likely at its address.
  const Scenario s = MakeScenario("latched-door", 0);
  const Problem& p = s.problem;
  const std::vector<Eigen::Vector3d> forces = ResolveForces(p.actions);
  std::vector<State> starts{BeliefMdp(p).start()};
  for (int k = 0; k < 3; ++k) starts.push_back(Simulate(p, 0, forces[static_cast<std::size_t>(k)]));
  std::vector<State> reference;  // each (candidate, start, force) from a fresh order
  for (std::size_t c = 0; c < p.candidates.size(); ++c) {
    for (const State& x : starts) {
      for (const Eigen::Vector3d& f : forces) {
        const BeliefMdp fresh(p);  // new graphs: nothing kept matches them
        reference.push_back(fresh.simulator().Step(fresh.graphs()[c], x, fresh.action_vertex(), f));
      }
    }
  }
  const BeliefMdp mdp(p);
  std::size_t i = 0;
  for (std::size_t c = 0; c < p.candidates.size(); ++c) {
    for (const State& x : starts) {
      for (const Eigen::Vector3d& f : forces) {
        // Another candidate and another state in between.
        mdp.simulator().Step(mdp.graphs()[(c + 1) % p.candidates.size()], starts[0], mdp.action_vertex(), f);
        const State y = mdp.simulator().Step(mdp.graphs()[c], x, mdp.action_vertex(), f);
        EXPECT_TRUE(SameBitsForTest(y, reference[i])) << "candidate " << c << ", call " << i;
        ++i;
      }
    }
  }
  // A graph with the latch removed, built where the last one was freed.
  Problem unlatched = p;
  for (Mechanism& m : unlatched.candidates) {
    for (Edge& e : m.edges) {
      if (e.modes.size() > 1) e.modes = {e.modes.back()};
    }
  }
  {
    const BeliefMdp a(p);
    a.simulator().Step(a.graphs()[0], starts[0], a.action_vertex(), forces[0]);
  }
  const BeliefMdp b(unlatched);
  const State y = b.simulator().Step(b.graphs()[0], starts[0], b.action_vertex(), forces[0]);
  const BeliefMdp b_again(unlatched);
  b_again.simulator().Step(b_again.graphs()[0], starts[1], b_again.action_vertex(), forces[1]);
  EXPECT_TRUE(SameBitsForTest(y, b_again.simulator().Step(b_again.graphs()[0], starts[0], b_again.action_vertex(), forces[0])));
}

}  // namespace
}  // namespace gkplan

namespace gkplan {
namespace {

// LatchedDoor with a second latch vertex on the latch body and a second slide
// edge parallel to the first: the latch's two slides are one joint group, of
// which one edge is the representative. The hinge's condition reads
// `condition_edge`.
Problem LatchedDoorWithTwoSlides(const std::string& condition_edge) {
  Problem p = LatchedDoor();
  p.vertices.push_back(Vertex{"latch2", At(0.05, 0.5, 0.1), false});
  Mechanism& m = p.candidates[0];
  m.edges.push_back(JointEdge("slide2", "door", "latch2", JointType::kPrismatic, -Eigen::Vector3d::UnitZ(),
                              Eigen::Vector3d::Zero(), 0.0, 0.05));
  m.edges.push_back(RigidEdge("latch-bar", "latch", "latch2"));
  m.edges[0].modes[0].when[0].edge = condition_edge;
  return p;
}

TEST(KinematicSim, ALatchReadThroughEitherParallelEdgeReleasesTheDoorAlike) {
  // One of the two slides is its group's representative, whose coordinate the
  // simulator tracks through the sub-steps; the other's is measured from the
  // moved poses. Both are the same coordinate, so the door moves alike.
  const Problem a = LatchedDoorWithTwoSlides("slide");
  const Problem b = LatchedDoorWithTwoSlides("slide2");
  for (const Eigen::Vector3d& f : {Eigen::Vector3d(1, 0, -1), Eigen::Vector3d(0.5, 0.3, -1.5),
                                   Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, -1)}) {
    const State ya = Simulate(a, 0, f);
    const State yb = Simulate(b, 0, f);
    EXPECT_TRUE(SameState(ya, yb, 1e-12, 1e-12)) << "force " << f.transpose();
  }
  const State released = Simulate(a, 0, Eigen::Vector3d(1, 0, -1));
  EXPECT_GT(released[1].translation().x(), 0.01);  // the door turned
}

TEST(KinematicSim, EveryBodyStaysRigidWhenTheLatchReleasesMidAction) {
  // The vertices a chain joint carries are placed once per tree from the
  // joints' summed motion: each must land where its body took it.
  const Scenario s = MakeScenario("latched-door", 0);
  const BeliefMdp mdp(s.problem);
  const std::vector<Eigen::Vector3d>& forces = mdp.forces();
  int moved = 0;  // calls that moved something
  for (std::size_t c = 0; c < mdp.graphs().size(); ++c) {
    const GkGraph& graph = mdp.graphs()[c];
    // From the start (the latch holds; pushes that turn the lever far enough
    // release it mid-action) and with the lever pushed down (released).
    std::vector<State> starts{mdp.start()};
    State down = mdp.start();
    for (int k = 0; k < 12; ++k) down = mdp.simulator().Step(graph, down, mdp.action_vertex(), Eigen::Vector3d(0, 0, -1));
    starts.push_back(down);
    for (const State& x : starts) {
      for (const Eigen::Vector3d& f : forces) {
        const State y = mdp.simulator().Step(graph, x, mdp.action_vertex(), f);
        if (!SameState(x, y, 1e-6, 1e-6)) ++moved;
        for (const CompiledEdge& edge : graph.edges()) {
          if (edge.modes.size() != 1 || edge.modes[0].joint.type != JointType::kRigid) continue;
          const Eigen::Isometry3d before = x[edge.from].inverse() * x[edge.to];
          const Eigen::Isometry3d after = y[edge.from].inverse() * y[edge.to];
          EXPECT_LT((before.matrix() - after.matrix()).cwiseAbs().maxCoeff(), 1e-12)
              << "candidate " << c << ", edge " << edge.id << ", force " << f.transpose();
        }
      }
    }
  }
  EXPECT_GT(moved, 0);
}

TEST(KinematicSim, TwoHalfStepsMoveTheLatchedDoorAsOneWholeStep) {
  // Both take the same 5 mm sub-steps; the half steps place every vertex
  // half-way and start again from the placed poses, so a vertex placed wrong
  // at the end of a call (or a coordinate tracked wrong) makes them differ.
  const Scenario s = MakeScenario("latched-door", 0);
  const BeliefMdp mdp(s.problem);
  const auto whole = MakeKinematicSimulator(0.05);
  const auto half = MakeKinematicSimulator(0.025);
  const int v = mdp.action_vertex();
  for (std::size_t c = 0; c < mdp.graphs().size(); ++c) {
    const GkGraph& graph = mdp.graphs()[c];
    std::vector<State> starts{mdp.start()};
    State down = mdp.start();
    for (int k = 0; k < 12; ++k) down = whole->Step(graph, down, v, Eigen::Vector3d(0, 0, -1));
    starts.push_back(down);
    for (const State& x : starts) {
      for (const Eigen::Vector3d& f : mdp.forces()) {
        const State one = whole->Step(graph, x, v, f);
        const State two = half->Step(graph, half->Step(graph, x, v, f), v, f);
        EXPECT_TRUE(SameState(one, two, 1e-9, 1e-9)) << "candidate " << c << ", force " << f.transpose();
      }
    }
  }
}

}  // namespace
}  // namespace gkplan
