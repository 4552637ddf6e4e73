// SPDX-License-Identifier: Apache-2.0
// Validation of GK-Graphs and problems: every error class with its message.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <vector>

#include "core/gkgraph/gkgraph.h"
#include "core/planner.h"
#include "test_problems.h"

namespace gkplan {
namespace {

using testing::At;
using testing::JointEdge;
using testing::LongChainProblem;
using testing::RigidEdge;
using testing::SlideProblem;

std::string ErrorOf(const Problem& p) {
  try {
    ValidateProblem(p);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

TEST(GkGraphValidation, ValidProblemPasses) { EXPECT_EQ(ErrorOf(SlideProblem(0, 0.5)), ""); }

TEST(GkGraphValidation, NonUnitAxisNamesItsPathAndNorm) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].joint.axis = Eigen::Vector3d::Zero();
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].modes[0].joint.axis: not a unit vector (|axis| = 0)");
}

// Regression: values in messages were printed with 6 significant digits, so
// an axis just outside the 1e-6 unit tolerance read "|axis| = 1".
TEST(GkGraphValidation, AxisJustOffUnitLengthShowsItsNormInFull) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].joint.axis = Eigen::Vector3d(1.0000011, 0, 0);
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].modes[0].joint.axis: not a unit vector (|axis| = 1.0000011)");
}

TEST(GkGraphValidation, EdgeNamingAMissingVertexIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].to = "ghost";
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].to: unknown vertex 'ghost' (expected the id of one of the problem's vertices)");
}

TEST(GkGraphValidation, NanLimitIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].joint.upper = std::nan("");
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].modes[0].joint.upper: not finite (nan) (expected a finite limit)");
}

TEST(GkGraphValidation, NanPoseIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices[1].pose.translation().x() = std::nan("");
  EXPECT_EQ(ErrorOf(p), "vertices[1].pose: not finite (vertex 'd', translation (nan, 0, 0)) (expected finite numbers)");
}

TEST(GkGraphValidation, LowerAboveUpperIsRejected) {
  Problem p = SlideProblem(0.5, 0.1);
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].modes[0].joint: lower > upper (lower = 0.5, upper = 0.1; expected lower <= upper)");
}

TEST(GkGraphValidation, ConditionOnUnknownEdgeIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].when.push_back(Condition{"handle", 0.0, 1.0});
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].modes[0].when[0].edge: unknown edge 'handle' (expected the id of one of this "
            "candidate's edges)");
}

TEST(GkGraphValidation, DuplicateVertexIdIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices[1].id = "w";
  EXPECT_EQ(ErrorOf(p), "vertices[1].id: duplicate vertex id 'w' (expected unique ids; vertices[0] has it too)");
}

TEST(GkGraphValidation, DuplicateEdgeIdIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges.push_back(RigidEdge("e", "w", "d"));
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[1].id: duplicate edge id 'e' (expected unique ids; edges[0] has it too)");
}

TEST(GkGraphValidation, EdgeWithoutModesIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes.clear();
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].modes: empty (expected at least one mode)");
}

TEST(GkGraphValidation, NoFixedVertexIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices[0].fixed = false;
  EXPECT_EQ(ErrorOf(p), "vertices: no fixed vertex (expected at least one with fixed = true)");
}

TEST(GkGraphValidation, VertexNotConnectedToTheFixedBodyIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices.push_back(Vertex{"loose", At(1, 1, 1), false});
  EXPECT_EQ(ErrorOf(p),
            "candidates[0]: not a tree of bodies rooted at the fixed body (vertex 'loose' is not connected to a "
            "fixed vertex)");
}

TEST(GkGraphValidation, LoopOfBodiesIsRejected) {
  // w -> a -> b -> w through three different hinges: a loop, not a tree.
  Problem p = SlideProblem(0, 0.5);
  p.vertices.push_back(Vertex{"b", At(0.2, 0.3, 0), false});
  p.candidates[0].edges.push_back(JointEdge("e2", "d", "b", JointType::kRevolute, Eigen::Vector3d::UnitZ(),
                                            Eigen::Vector3d::Zero(), 0, 1));
  p.candidates[0].edges.push_back(JointEdge("e3", "b", "w", JointType::kRevolute, Eigen::Vector3d::UnitY(),
                                            Eigen::Vector3d::Zero(), 0, 1));
  // Breadth-first from the world body, e and e3 reach d and b; e2 then meets
  // a body already reached and is the one named.
  EXPECT_EQ(ErrorOf(p),
            "candidates[0]: not a tree of bodies rooted at the fixed body (edge 'e2' closes a loop of bodies)");
}

TEST(GkGraphValidation, BeliefThatDoesNotSumToOneIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.belief = {0.5};
  EXPECT_EQ(ErrorOf(p), "belief: sums to 0.5 (expected 1 within 1e-6)");
}

TEST(GkGraphValidation, BeliefOfWrongLengthIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.belief = {0.5, 0.5};
  EXPECT_EQ(ErrorOf(p), "belief: 2 values for 1 candidates (expected one per candidate, or none)");
}

TEST(GkGraphValidation, NegativeBeliefIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates.push_back(p.candidates[0]);
  p.belief = {1.5, -0.5};
  EXPECT_EQ(ErrorOf(p), "belief[1]: -0.5 (expected a finite probability >= 0)");
}

TEST(GkGraphValidation, UnknownGoalVertexIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.goal.vertex = "handle";
  EXPECT_EQ(ErrorOf(p), "goal.vertex: unknown vertex 'handle' (expected the id of one of the problem's vertices)");
}

TEST(GkGraphValidation, NonPositiveStepIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.actions.step = 0.0;
  EXPECT_EQ(ErrorOf(p), "actions.step: must be a finite number > 0 (got 0)");
}

TEST(GkGraphValidation, ActionsMovingTheVertexMoreThanTenMetresAreRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.actions.step = 20.0;  // the sphere's unit forces: 20 m per action
  EXPECT_EQ(ErrorOf(p),
            "actions.step: 20 m (expected at most 10 m: the sphere's unit forces move the vertex one step per action)");
  p.actions.step = 0.05;
  p.actions.forces = {Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 4e241, 0)};
  EXPECT_EQ(ErrorOf(p),
            "actions.forces[1]: (0, 4e+241, 0) moves its vertex 2e+240 m per action at actions.step 0.05 m "
            "(expected step x |force| at most 10 m)");
  p.actions.forces = {Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 200, 0)};  // exactly 10 m
  EXPECT_EQ(ErrorOf(p), "");
}

TEST(GkGraphValidation, ActionVertexOnAChainOfMoreThanEightJointsIsRejected) {
  EXPECT_EQ(ErrorOf(LongChainProblem(8, 0.3, 0.0)), "");
  Problem p = LongChainProblem(9, 0.3, 0.0);
  // A first candidate whose ninth edge is rigid: eight joints, accepted.
  Mechanism eight = p.candidates[0];
  eight.name = "eight";
  eight.edges[8] = RigidEdge("e9", "v8", "v9");
  p.candidates.insert(p.candidates.begin(), eight);
  EXPECT_EQ(ErrorOf(p),
            "candidates[1] ('chain'): the action vertex 'v9' can hang on a chain of 9 joints from the fixed body "
            "(expected at most 8)");
  // The goal vertex may hang further out than the forces' vertex.
  p.actions.vertex = "v8";
  EXPECT_EQ(ErrorOf(p), "");
}

// A 9-joint chain whose last edge is state-dependent: its mode `last` applies
// while e8 is turned past 0.4 rad (none applies at the start: rigid).
Problem ChainWithLatchedLastJoint(const Joint& last) {
  Problem p = LongChainProblem(9, 0.3, 0.0);
  p.candidates[0].edges[8].modes = {EdgeMode{{Condition{"e8", 0.4, 0.5}}, last}};
  return p;
}

TEST(GkGraphValidation, ChainLengthCountsAJointThatOnlyLaterStatesArticulate) {
  // Rigid at the start, a joint once e8 turns: nine joints then.
  Joint hinge = LongChainProblem(1, 0.3, 0.0).candidates[0].edges[0].modes[0].joint;
  EXPECT_EQ(ErrorOf(ChainWithLatchedLastJoint(hinge)),
            "candidates[0] ('chain'): the action vertex 'v9' can hang on a chain of 9 joints from the fixed body "
            "(expected at most 8)");
  // A mode that is rigid, or a joint whose limits coincide, never articulates.
  EXPECT_EQ(ErrorOf(ChainWithLatchedLastJoint(Joint{})), "");
  hinge.upper = hinge.lower;
  EXPECT_EQ(ErrorOf(ChainWithLatchedLastJoint(hinge)), "");
}

TEST(GkGraphValidation, ChainLengthOfALoopOfJointsCountsTheLongWayRound) {
  // w → a and w → g hinge about the same axis, so at the start {a, b, g} is
  // one body on one joint; a → b and b → g articulate once w → a turns past
  // 0.2 rad, and then g can hang on w → a → b → g: three joints.
  Problem p;
  p.vertices = {Vertex{"w", At(0, 0, 0), true}, Vertex{"a", At(0.1, 0, 0), false}, Vertex{"b", At(0.2, 0, 0), false},
                Vertex{"g", At(0.3, 0, 0), false}};
  Mechanism m;
  m.name = "loop";
  m.edges.push_back(JointEdge("wa", "w", "a", JointType::kRevolute, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(),
                              0.0, 0.5));
  m.edges.push_back(JointEdge("wg", "w", "g", JointType::kRevolute, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(),
                              0.0, 0.5));
  for (const auto& [id, from, to] : {std::array<const char*, 3>{"ab", "a", "b"}, {"bg", "b", "g"}}) {
    Edge e = JointEdge(id, from, to, JointType::kRevolute, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(), 0.0, 0.5);
    e.modes[0].when = {Condition{"wa", 0.2, 0.5}};
    m.edges.push_back(e);
  }
  p.candidates.push_back(m);
  p.goal.vertex = "g";
  p.goal.displacement = 0.1;
  EXPECT_EQ(ErrorOf(p), "");
  const VertexTable vertices(p.vertices);
  const GkGraph graph(vertices, m, "candidates[0]");
  EXPECT_EQ(graph.CalcMaxChainLength(vertices.Find("g")), 3);
  EXPECT_EQ(graph.CalcMaxChainLength(vertices.Find("w")), 0);
  // With a → b and b → g rigid for good, the static tree's chain: one group.
  m.edges[2] = RigidEdge("ab", "a", "b");
  m.edges[3] = RigidEdge("bg", "b", "g");
  EXPECT_EQ(GkGraph(vertices, m, "candidates[0]").CalcMaxChainLength(vertices.Find("g")), 1);
}

TEST(GkGraphValidation, NoCandidatesIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates.clear();
  EXPECT_EQ(ErrorOf(p), "candidates: empty (expected at least one candidate mechanism)");
}

TEST(GkGraphValidation, TooManyCandidatesIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates.assign(65, p.candidates[0]);
  EXPECT_EQ(ErrorOf(p), "candidates: 65 candidates (expected at most 64)");
}

TEST(GkGraphValidation, NonFiniteAxisIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].joint.axis = Eigen::Vector3d(std::nan(""), 0, 0);
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].modes[0].joint.axis: not finite (nan, 0, 0) (expected a unit vector)");
}

TEST(GkGraphValidation, NonFiniteJointPointIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].joint.point = Eigen::Vector3d(0, INFINITY, 0);
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].modes[0].joint.point: not finite (0, inf, 0) (expected finite coordinates in "
            "metres)");
}

TEST(GkGraphValidation, NanLowerLimitIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].joint.lower = std::nan("");
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].modes[0].joint.lower: not finite (nan) (expected a finite limit)");
}

TEST(GkGraphValidation, NoVerticesIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices.clear();
  EXPECT_EQ(ErrorOf(p), "vertices: empty (expected at least one vertex)");
}

TEST(GkGraphValidation, EmptyVertexIdIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices[1].id = "";
  EXPECT_EQ(ErrorOf(p), "vertices[1].id: empty (expected a vertex id)");
}

TEST(GkGraphValidation, CandidateWithoutEdgesIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates.push_back(p.candidates[0]);
  p.candidates[1].edges.clear();
  EXPECT_EQ(ErrorOf(p), "candidates[1].edges: empty (expected at least one edge)");
}

TEST(GkGraphValidation, EmptyEdgeIdIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].id = "";
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].id: empty (expected an edge id)");
}

TEST(GkGraphValidation, EdgeFromAMissingVertexIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].from = "ghost";
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].from: unknown vertex 'ghost' (expected the id of one of the problem's vertices)");
}

TEST(GkGraphValidation, EdgeFromAVertexToItselfIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].to = "w";
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].to: same vertex as from ('w'; expected a vertex other than from)");
}

TEST(GkGraphValidation, NonFiniteConditionBoundIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].when.push_back(Condition{"e", std::nan(""), 1.0});
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].modes[0].when[0]: not finite (lower = nan, upper = 1; expected finite bounds)");
}

TEST(GkGraphValidation, ConditionWithLowerAboveUpperIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].when.push_back(Condition{"e", 0.5, 0.1});
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].modes[0].when[0]: lower > upper (lower = 0.5, upper = 0.1; expected lower <= "
            "upper)");
}

TEST(GkGraphValidation, NonFiniteEdgeReferenceIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  Eigen::Isometry3d reference = Eigen::Isometry3d::Identity();
  reference.linear()(1, 1) = std::nan("");
  p.candidates[0].edges[0].reference = reference;
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].reference: not finite (rotation ((1, 0, 0), (0, nan, 0), (0, 0, 1))) (expected "
            "finite numbers)");
}

TEST(GkGraphValidation, EmptyGoalVertexIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.goal.vertex = "";
  EXPECT_EQ(ErrorOf(p), "goal.vertex: empty (expected a vertex id)");
}

TEST(GkGraphValidation, NonFiniteGoalTargetIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.goal.kind = Goal::Kind::kTarget;
  p.goal.target = At(0.4, 0, INFINITY);
  EXPECT_EQ(ErrorOf(p), "goal.target: not finite (translation (0.4, 0, inf)) (expected finite numbers)");
}

TEST(GkGraphValidation, EveryNonPositiveNumberIsRejectedNamingItsField) {
  // Each field that must be a finite number > 0, with a value it must refuse.
  struct Case {
    const char* message;
    std::function<void(Problem&)> set;
  };
  const std::vector<Case> cases = {
      {"goal.displacement: must be a finite number > 0 (got 0)", [](Problem& p) { p.goal.displacement = 0.0; }},
      {"goal.position_tolerance: must be a finite number > 0 (got -0.01)",
       [](Problem& p) {
         p.goal.kind = Goal::Kind::kTarget;
         p.goal.position_tolerance = -0.01;
       }},
      {"goal.orientation_tolerance: must be a finite number > 0 (got nan)",
       [](Problem& p) {
         p.goal.kind = Goal::Kind::kTarget;
         p.goal.orientation_tolerance = std::nan("");
       }},
      {"cost.per_action: must be a finite number > 0 (got 0)", [](Problem& p) { p.cost.per_action = 0.0; }},
      {"options.epsilon: must be a finite number > 0 (got -1e-06)", [](Problem& p) { p.options.epsilon = -1e-6; }},
      {"options.dead_end_cost: must be a finite number > 0 (got inf)",
       [](Problem& p) { p.options.dead_end_cost = INFINITY; }},
      {"options.state_tolerance: must be a finite number > 0 (got 0)",
       [](Problem& p) { p.options.state_tolerance = 0.0; }},
      {"options.orientation_tolerance: must be a finite number > 0 (got -0.5)",
       [](Problem& p) { p.options.orientation_tolerance = -0.5; }},
  };
  for (const Case& c : cases) {
    Problem p = SlideProblem(0, 0.5);
    c.set(p);
    EXPECT_EQ(ErrorOf(p), c.message);
  }
}

TEST(GkGraphValidation, UnknownActionVertexIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.actions.vertex = "hand";
  EXPECT_EQ(ErrorOf(p),
            "actions.vertex: unknown vertex 'hand' (expected the id of one of the problem's vertices, or empty for the "
            "goal vertex)");
}

TEST(GkGraphValidation, NoForcesAndNoSphereSamplesIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.actions.sphere_samples = 0;
  EXPECT_EQ(ErrorOf(p), "actions.sphere_samples: 0 (expected at least one action)");
}

TEST(GkGraphValidation, NonFiniteExplicitForceIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.actions.forces = {Eigen::Vector3d::UnitX(), Eigen::Vector3d(std::nan(""), 0, 0)};
  EXPECT_EQ(ErrorOf(p), "actions.forces[1]: not finite (nan, 0, 0) (expected finite components)");
}

TEST(GkGraphValidation, NegativeCostPerMeterIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.cost.per_meter = -1.0;
  EXPECT_EQ(ErrorOf(p), "cost.per_meter: must be a finite number >= 0 (got -1)");
}

TEST(GkGraphValidation, ActionIndexOutOfRangeIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  try {
    ActionForce(p, 20);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "action: 20 (expected an index below 20, the size of the action set)");
  }
}

TEST(GkGraphValidation, SimulatedCandidateIndexOutOfRangeIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  try {
    Simulate(p, 1, Eigen::Vector3d::UnitX());
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "candidate: 1 (expected an index below 1, the number of candidates)");
  }
}

TEST(GkGraphValidation, SimulatedNonFiniteForceIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  try {
    Simulate(p, 0, Eigen::Vector3d(0, INFINITY, 0));
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "force: not finite (0, inf, 0) (expected finite components)");
  }
}

TEST(GkGraph, PrismaticCoordinateIsMeasuredFromTheReference) {
  Problem p = SlideProblem(-0.1, 0.5);
  const VertexTable table(p.vertices);
  const GkGraph graph(table, p.candidates[0], "candidates[0]");
  State x = table.start_state();
  EXPECT_NEAR(graph.JointCoordinate(0, x), 0.0, 1e-12);
  x[1].translation().x() += 0.07;
  EXPECT_NEAR(graph.JointCoordinate(0, x), 0.07, 1e-12);
}

TEST(GkGraph, ParallelEdgesThatDisagreeLockTheBodies) {
  // Two prismatic edges between the same two bodies along different axes:
  // the drawer cannot move.
  Problem p = SlideProblem(0, 0.5);
  p.vertices.push_back(Vertex{"w2", At(0, 0.3, 0), true});
  p.vertices.push_back(Vertex{"d2", At(0.2, 0.3, 0), false});
  p.candidates[0].edges.push_back(RigidEdge("r", "d", "d2"));
  p.candidates[0].edges.push_back(JointEdge("e2", "w2", "d2", JointType::kPrismatic, Eigen::Vector3d::UnitY(),
                                            Eigen::Vector3d::Zero(), 0, 0.5));
  const VertexTable table(p.vertices);
  const GkGraph graph(table, p.candidates[0], "candidates[0]");
  ASSERT_NE(graph.static_tree(), nullptr);
  EXPECT_EQ(graph.static_tree()->num_bodies, 1);
  const State y = Simulate(p, 0, Eigen::Vector3d(3, 0, 0));
  EXPECT_TRUE(SameState(y, table.start_state(), 1e-9, 1e-9));
}

TEST(GkGraph, ParallelEdgesThatAgreeMoveTogether) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices.push_back(Vertex{"w2", At(0, 0.3, 0), true});
  p.vertices.push_back(Vertex{"d2", At(0.2, 0.3, 0), false});
  p.candidates[0].edges.push_back(RigidEdge("r", "d", "d2"));
  // Same world axis, expressed from the drawer side: d2 -> w2 along -x.
  p.candidates[0].edges.push_back(JointEdge("e2", "d2", "w2", JointType::kPrismatic, -Eigen::Vector3d::UnitX(),
                                            Eigen::Vector3d::Zero(), 0, 0.1));
  const State y = Simulate(p, 0, Eigen::Vector3d(3, 0, 0));
  // e2 allows only 0.1 m, less than e's 0.5 m and the 0.15 m the force asks.
  EXPECT_NEAR(y[1].translation().x(), 0.3, 1e-9);
  EXPECT_NEAR(y[3].translation().x(), 0.3, 1e-9);
}

}  // namespace
}  // namespace gkplan
