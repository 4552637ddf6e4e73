// SPDX-License-Identifier: Apache-2.0
// Validation of GK-Graphs and problems: every error class with its message.
#include <gtest/gtest.h>

#include <cmath>

#include "core/gkgraph/gkgraph.h"
#include "core/planner.h"
#include "test_problems.h"

namespace gkplan {
namespace {

using testing::At;
using testing::JointEdge;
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

TEST(GkGraphValidation, EdgeNamingAMissingVertexIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].to = "ghost";
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].to: unknown vertex 'ghost'");
}

TEST(GkGraphValidation, NanLimitIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].joint.upper = std::nan("");
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].modes[0].joint.upper: not finite (nan)");
}

TEST(GkGraphValidation, NanPoseIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices[1].pose.translation().x() = std::nan("");
  EXPECT_EQ(ErrorOf(p), "vertices[1].pose: not finite (vertex 'd')");
}

TEST(GkGraphValidation, LowerAboveUpperIsRejected) {
  Problem p = SlideProblem(0.5, 0.1);
  EXPECT_EQ(ErrorOf(p),
            "candidates[0].edges[0].modes[0].joint: lower > upper (lower = 0.5, upper = 0.1; expected lower <= upper)");
}

TEST(GkGraphValidation, ConditionOnUnknownEdgeIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges[0].modes[0].when.push_back(Condition{"handle", 0.0, 1.0});
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[0].modes[0].when[0].edge: unknown edge 'handle'");
}

TEST(GkGraphValidation, DuplicateVertexIdIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.vertices[1].id = "w";
  EXPECT_EQ(ErrorOf(p), "vertices[1].id: duplicate vertex id 'w'");
}

TEST(GkGraphValidation, DuplicateEdgeIdIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.candidates[0].edges.push_back(RigidEdge("e", "w", "d"));
  EXPECT_EQ(ErrorOf(p), "candidates[0].edges[1].id: duplicate edge id 'e'");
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
  const std::string error = ErrorOf(p);
  EXPECT_NE(error.find("candidates[0]: not a tree of bodies rooted at the fixed body (edge '"), std::string::npos)
      << error;
  EXPECT_NE(error.find("closes a loop of bodies"), std::string::npos) << error;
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
  EXPECT_EQ(ErrorOf(p), "goal.vertex: unknown vertex 'handle'");
}

TEST(GkGraphValidation, NonPositiveStepIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  p.actions.step = 0.0;
  EXPECT_EQ(ErrorOf(p), "actions.step: must be a finite number > 0 (got 0)");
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

TEST(GkGraphValidation, ActionIndexOutOfRangeIsRejected) {
  Problem p = SlideProblem(0, 0.5);
  try {
    ActionForce(p, 20);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "action: 20 (expected an index below 20, the size of the action set)");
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
