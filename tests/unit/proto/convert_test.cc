// SPDX-License-Identifier: Apache-2.0
#include "proto/convert/convert.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <string>

namespace gkplan::convert {
namespace {

using ::testing::EndsWith;
using ::testing::HasSubstr;
using ::testing::StartsWith;

/// A fixed frame and a handle 0.3 m in front of it; the handle slides along
/// x (candidate "slide-x", [0, 0.3] m) or along y (candidate "slide-y").
/// Three explicit unit forces: +x, -x, +y.
constexpr char kTwoDrawersJson[] = R"json({
  "vertices": [
    {"id": "frame", "fixed": true, "pose": {"position": {"x": 0, "y": 0, "z": 0}}},
    {"id": "handle", "pose": {"position": {"x": 0.3, "y": 0, "z": 0.5},
                              "orientation": {"w": 1, "x": 0, "y": 0, "z": 0}}}
  ],
  "candidates": [
    {"name": "slide-x", "edges": [{"id": "e0", "from": "frame", "to": "handle",
      "modes": [{"joint": {"type": "PRISMATIC", "axis": {"x": 1}, "lower": 0, "upper": 0.3}}]}]},
    {"name": "slide-y", "edges": [{"id": "e0", "from": "frame", "to": "handle",
      "modes": [{"joint": {"type": "PRISMATIC", "axis": {"y": 1}, "lower": 0, "upper": 0.3}}]}]}
  ],
  "goal": {"vertex": "handle", "displacement": 0.1},
  "actions": {"forces": [{"x": 1}, {"x": -1}, {"y": 1}]},
  "options": {"maxExpansions": "10000"}
})json";

v1::PlanningProblem TwoDrawers() {
  v1::PlanningProblem msg;
  ParseJson(kTwoDrawersJson, &msg, "kTwoDrawersJson");
  return msg;
}

/// The InvalidArgument message of FromProto(msg), or "" when it succeeds.
std::string ErrorOf(const v1::PlanningProblem& msg) {
  try {
    FromProto(msg, "problem");
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

std::string PoseErrorOf(const v1::Pose& msg, const std::string& path) {
  try {
    PoseFromProto(msg, path);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

v1::Quaternion Quat(double w, double x, double y, double z) {
  v1::Quaternion q;
  q.set_w(w);
  q.set_x(x);
  q.set_y(y);
  q.set_z(z);
  return q;
}

void ExpectSamePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, const std::string& what) {
  EXPECT_TRUE(a.isApprox(b, 1e-12)) << what << "\n" << a.matrix() << "\nvs\n" << b.matrix();
}

void ExpectSameJoint(const Joint& a, const Joint& b, const std::string& what) {
  EXPECT_EQ(a.type, b.type) << what;
  EXPECT_EQ(a.axis, b.axis) << what;
  EXPECT_EQ(a.point, b.point) << what;
  EXPECT_EQ(a.lower, b.lower) << what;
  EXPECT_EQ(a.upper, b.upper) << what;
}

void ExpectSameProblem(const Problem& a, const Problem& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t k = 0; k < a.vertices.size(); ++k) {
    EXPECT_EQ(a.vertices[k].id, b.vertices[k].id);
    EXPECT_EQ(a.vertices[k].fixed, b.vertices[k].fixed);
    ExpectSamePose(a.vertices[k].pose, b.vertices[k].pose, "vertex " + a.vertices[k].id);
  }
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  for (std::size_t c = 0; c < a.candidates.size(); ++c) {
    const Mechanism& ma = a.candidates[c];
    const Mechanism& mb = b.candidates[c];
    EXPECT_EQ(ma.name, mb.name);
    ASSERT_EQ(ma.edges.size(), mb.edges.size()) << ma.name;
    for (std::size_t e = 0; e < ma.edges.size(); ++e) {
      const Edge& ea = ma.edges[e];
      const Edge& eb = mb.edges[e];
      const std::string what = ma.name + "/" + ea.id;
      EXPECT_EQ(ea.id, eb.id);
      EXPECT_EQ(ea.from, eb.from) << what;
      EXPECT_EQ(ea.to, eb.to) << what;
      ASSERT_EQ(ea.reference.has_value(), eb.reference.has_value()) << what;
      if (ea.reference) ExpectSamePose(*ea.reference, *eb.reference, what + " reference");
      ASSERT_EQ(ea.modes.size(), eb.modes.size()) << what;
      for (std::size_t m = 0; m < ea.modes.size(); ++m) {
        ExpectSameJoint(ea.modes[m].joint, eb.modes[m].joint, what);
        ASSERT_EQ(ea.modes[m].when.size(), eb.modes[m].when.size()) << what;
        for (std::size_t w = 0; w < ea.modes[m].when.size(); ++w) {
          EXPECT_EQ(ea.modes[m].when[w].edge, eb.modes[m].when[w].edge) << what;
          EXPECT_EQ(ea.modes[m].when[w].lower, eb.modes[m].when[w].lower) << what;
          EXPECT_EQ(ea.modes[m].when[w].upper, eb.modes[m].when[w].upper) << what;
        }
      }
    }
  }
  EXPECT_EQ(a.belief, b.belief);
  EXPECT_EQ(a.goal.vertex, b.goal.vertex);
  EXPECT_EQ(a.goal.kind, b.goal.kind);
  EXPECT_EQ(a.goal.displacement, b.goal.displacement);
  ExpectSamePose(a.goal.target, b.goal.target, "goal target");
  EXPECT_EQ(a.goal.position_tolerance, b.goal.position_tolerance);
  EXPECT_EQ(a.goal.orientation_tolerance, b.goal.orientation_tolerance);
  EXPECT_EQ(a.actions.vertex, b.actions.vertex);
  EXPECT_EQ(a.actions.sphere_samples, b.actions.sphere_samples);
  EXPECT_EQ(a.actions.forces, b.actions.forces);
  EXPECT_EQ(a.actions.step, b.actions.step);
  EXPECT_EQ(a.cost.per_action, b.cost.per_action);
  EXPECT_EQ(a.cost.per_meter, b.cost.per_meter);
  EXPECT_EQ(a.options.solver, b.options.solver);
  EXPECT_EQ(a.options.sim, b.options.sim);
  EXPECT_EQ(a.options.epsilon, b.options.epsilon);
  EXPECT_EQ(a.options.max_expansions, b.options.max_expansions);
  EXPECT_EQ(a.options.dead_end_cost, b.options.dead_end_cost);
  EXPECT_EQ(a.options.state_tolerance, b.options.state_tolerance);
}

// ------------------------------------------------------------- poses

TEST(PoseFromProto, AllZeroQuaternionIsRejectedWithItsPath) {
  v1::PlanningProblem msg = TwoDrawers();
  // Four vertices so that the offending one is vertices[3].
  *msg.add_vertices() = msg.vertices(1);
  *msg.add_vertices() = msg.vertices(1);
  *msg.mutable_vertices(3)->mutable_pose()->mutable_orientation() = Quat(0, 0, 0, 0);
  EXPECT_EQ(ErrorOf(msg),
            "problem.vertices[3].pose.orientation: all-zero quaternion (expected a unit quaternion)");
}

TEST(PoseFromProto, NonUnitQuaternionIsRejectedWithItsNorm) {
  v1::Pose pose;
  *pose.mutable_orientation() = Quat(0.5, 0, 0, 0);
  EXPECT_EQ(PoseErrorOf(pose, "goal.target"),
            "goal.target.orientation: |q| = 0.5 (expected a unit quaternion, |q| within 0.001 of 1)");
}

TEST(PoseFromProto, NonFiniteQuaternionIsRejected) {
  v1::Pose pose;
  *pose.mutable_orientation() = Quat(std::nan(""), 0, 0, 0);
  EXPECT_EQ(PoseErrorOf(pose, "p"),
            "p.orientation: not finite (w = nan, x = 0, y = 0, z = 0) (expected a unit quaternion)");
}

TEST(PoseFromProto, NonFinitePositionIsRejected) {
  v1::Pose pose;
  pose.mutable_position()->set_y(INFINITY);
  EXPECT_EQ(PoseErrorOf(pose, "p"),
            "p.position: not finite (0, inf, 0) (expected finite coordinates in metres)");
}

TEST(PoseFromProto, NearlyUnitQuaternionIsNormalised) {
  v1::Pose pose;
  const double s = std::sqrt(0.5) * 1.0009;  // |q| = 1.0009, within 1e-3 of 1
  *pose.mutable_orientation() = Quat(s, 0, 0, s);
  const Eigen::Isometry3d X = PoseFromProto(pose, "p");
  EXPECT_TRUE((X.linear() * X.linear().transpose()).isIdentity(1e-12));
  EXPECT_TRUE(X.linear().isApprox(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-12));
}

TEST(PoseFromProto, QuaternionJustOutsideTheToleranceIsRejected) {
  v1::Pose pose;
  *pose.mutable_orientation() = Quat(1.0011, 0, 0, 0);
  EXPECT_EQ(PoseErrorOf(pose, "p"),
            "p.orientation: |q| = 1.0011 (expected a unit quaternion, |q| within 0.001 of 1)");
}

TEST(PoseFromProto, AbsentOrientationIsIdentity) {
  v1::Pose pose;
  pose.mutable_position()->set_x(0.25);
  const Eigen::Isometry3d X = PoseFromProto(pose, "p");
  EXPECT_TRUE(X.linear().isIdentity(0.0));
  EXPECT_EQ(X.translation(), Eigen::Vector3d(0.25, 0, 0));
}

TEST(PoseFromProto, PoseRoundTripsThroughProto) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.1, -0.2, 0.3);
  ExpectSamePose(PoseFromProto(PoseToProto(X), "p"), X, "pose");
}

// ------------------------------------------------- proto-level problem errors

TEST(FromProto, NonFiniteVertexPositionIsRejectedWithItsPath) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_vertices(1)->mutable_pose()->mutable_position()->set_y(NAN);
  EXPECT_EQ(ErrorOf(msg),
            "problem.vertices[1].pose.position: not finite (0.3, nan, 0.5) (expected finite coordinates in metres)");
}

TEST(FromProto, UnspecifiedJointTypeIsRejectedWithItsPath) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_candidates(1)->mutable_edges(0)->mutable_modes(0)->mutable_joint()->set_type(
      v1::JOINT_TYPE_UNSPECIFIED);
  EXPECT_EQ(ErrorOf(msg),
            "problem.candidates[1].edges[0].modes[0].joint.type: JOINT_TYPE_UNSPECIFIED "
            "(expected RIGID, PRISMATIC or REVOLUTE)");
}

TEST(FromProto, UnknownJointTypeNumberIsRejectedWithItsNumber) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_candidates(0)->mutable_edges(0)->mutable_modes(0)->mutable_joint()->set_type(
      static_cast<v1::JointType>(7));
  EXPECT_EQ(ErrorOf(msg),
            "problem.candidates[0].edges[0].modes[0].joint.type: 7 "
            "(expected RIGID, PRISMATIC or REVOLUTE)");
}

TEST(FromProto, BothSphereSamplesAndForcesAreRejected) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_actions()->set_sphere_samples(20);
  EXPECT_EQ(ErrorOf(msg),
            "problem.actions: both sphere_samples (20) and forces (3) set (expected one)");
}

TEST(FromProto, GoalWithoutDisplacementOrTargetIsRejected) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_goal()->clear_displacement();
  EXPECT_EQ(ErrorOf(msg), "problem.goal: neither displacement nor target set (expected one)");
}

TEST(FromProto, BadGoalTargetOrientationIsRejectedWithItsPath) {
  v1::PlanningProblem msg = TwoDrawers();
  *msg.mutable_goal()->mutable_target()->mutable_orientation() = Quat(0, 0, 0, 0);
  EXPECT_EQ(ErrorOf(msg),
            "problem.goal.target.orientation: all-zero quaternion (expected a unit quaternion)");
}

TEST(FromProto, BadEdgeReferenceIsRejectedWithItsPath) {
  v1::PlanningProblem msg = TwoDrawers();
  *msg.mutable_candidates(1)->mutable_edges(0)->mutable_reference()->mutable_orientation() =
      Quat(0, 0, 2, 0);
  EXPECT_EQ(ErrorOf(msg),
            "problem.candidates[1].edges[0].reference.orientation: |q| = 2 (expected a unit quaternion, |q| within "
            "0.001 of 1)");
}

TEST(FromProto, UnknownSolverIsRejected) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_options()->set_solver(static_cast<v1::Solver>(9));
  EXPECT_EQ(ErrorOf(msg), "problem.options.solver: 9 (expected LAO_STAR or VALUE_ITERATION)");
}

TEST(FromProto, UnknownSimBackendIsRejected) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_options()->set_sim(static_cast<v1::SimBackend>(5));
  EXPECT_EQ(ErrorOf(msg), "problem.options.sim: 5 (expected KINEMATIC or BULLET)");
}

TEST(FromProto, PathPrefixIsTheCallersPath) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_goal()->clear_displacement();
  try {
    FromProto(msg, "request.problem");
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "request.problem.goal: neither displacement nor target set (expected one)");
  }
}

// ------------------------------------------------------ core validation

TEST(FromProto, CoreValidationErrorsCarryTheProblemPrefix) {
  v1::PlanningProblem msg = TwoDrawers();
  *msg.mutable_candidates(0)->mutable_edges(0)->mutable_modes(0)->mutable_joint()->mutable_axis() =
      v1::Vec3();
  EXPECT_EQ(ErrorOf(msg), "problem.candidates[0].edges[0].modes[0].joint.axis: not a unit vector (|axis| = 0)");
}

TEST(FromProto, MissingAxisOfAPrismaticJointIsReportedAsAZeroAxis) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_candidates(1)->mutable_edges(0)->mutable_modes(0)->mutable_joint()->clear_axis();
  EXPECT_EQ(ErrorOf(msg), "problem.candidates[1].edges[0].modes[0].joint.axis: not a unit vector (|axis| = 0)");
}

TEST(FromProto, AbsentOptionalFieldsTakeTheCoreDefaults) {
  const Problem problem = FromProto(TwoDrawers());
  const Problem defaults;
  EXPECT_EQ(problem.goal.position_tolerance, defaults.goal.position_tolerance);
  EXPECT_EQ(problem.goal.orientation_tolerance, defaults.goal.orientation_tolerance);
  EXPECT_EQ(problem.actions.step, defaults.actions.step);
  EXPECT_EQ(problem.actions.sphere_samples, defaults.actions.sphere_samples);
  EXPECT_EQ(problem.cost.per_action, defaults.cost.per_action);
  EXPECT_EQ(problem.cost.per_meter, defaults.cost.per_meter);
  EXPECT_EQ(problem.options.solver, defaults.options.solver);
  EXPECT_EQ(problem.options.sim, defaults.options.sim);
  EXPECT_EQ(problem.options.epsilon, defaults.options.epsilon);
  EXPECT_EQ(problem.options.dead_end_cost, defaults.options.dead_end_cost);
  EXPECT_EQ(problem.options.state_tolerance, defaults.options.state_tolerance);
  EXPECT_TRUE(problem.belief.empty());
  EXPECT_EQ(problem.options.max_expansions, 10000u);
  EXPECT_EQ(problem.actions.forces.size(), 3u);
  EXPECT_TRUE(problem.vertices[0].fixed);
}

TEST(FromProto, ExplicitOptionalFieldsOverrideTheDefaults) {
  v1::PlanningProblem msg = TwoDrawers();
  msg.mutable_actions()->set_step(0.02);
  msg.mutable_cost()->set_per_action(2.0);
  msg.mutable_cost()->set_per_meter(3.0);
  msg.mutable_options()->set_solver(v1::VALUE_ITERATION);
  msg.mutable_options()->set_epsilon(1e-4);
  msg.mutable_options()->set_dead_end_cost(50.0);
  msg.mutable_options()->set_state_tolerance(0.002);
  const Problem problem = FromProto(msg);
  EXPECT_EQ(problem.actions.step, 0.02);
  EXPECT_EQ(problem.cost.per_action, 2.0);
  EXPECT_EQ(problem.cost.per_meter, 3.0);
  EXPECT_EQ(problem.options.solver, SolverKind::kValueIteration);
  EXPECT_EQ(problem.options.epsilon, 1e-4);
  EXPECT_EQ(problem.options.dead_end_cost, 50.0);
  EXPECT_EQ(problem.options.state_tolerance, 0.002);
}

TEST(FromProto, TargetGoalKeepsItsPoseAndTolerances) {
  v1::PlanningProblem msg = TwoDrawers();
  v1::Goal* goal = msg.mutable_goal();
  goal->mutable_target()->mutable_position()->set_x(0.4);
  goal->mutable_target()->mutable_position()->set_z(0.5);
  goal->set_position_tolerance(0.02);
  goal->set_orientation_tolerance(0.1);
  const Problem problem = FromProto(msg);
  EXPECT_EQ(problem.goal.kind, Goal::Kind::kTarget);
  EXPECT_EQ(problem.goal.target.translation(), Eigen::Vector3d(0.4, 0, 0.5));
  EXPECT_EQ(problem.goal.position_tolerance, 0.02);
  EXPECT_EQ(problem.goal.orientation_tolerance, 0.1);
}

TEST(ToProto, EveryBundledScenarioRoundTrips) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed : {0u, 1u, 7u}) {
      SCOPED_TRACE(name + " seed " + std::to_string(seed));
      const Problem original = MakeScenario(name, seed).problem;
      const v1::PlanningProblem msg = ToProto(original);
      ExpectSameProblem(FromProto(msg), original);
      // And through JSON, as `gkplan scenario` writes it.
      v1::PlanningProblem reparsed;
      ParseJson(ToJson(msg), &reparsed, name);
      ExpectSameProblem(FromProto(reparsed), original);
    }
  }
}

TEST(ToProto, ExplicitForcesAndSolverOptionsRoundTrip) {
  Problem problem = FromProto(TwoDrawers());
  problem.options.solver = SolverKind::kValueIteration;
  problem.goal.orientation_tolerance = 0.3;
  problem.belief = {0.25, 0.75};
  problem.candidates[0].edges[0].reference = problem.vertices[0].pose.inverse() *
                                             problem.vertices[1].pose;
  ExpectSameProblem(FromProto(ToProto(problem)), problem);
}

TEST(ToProto, PlanResultKeepsNodesOutcomesAndStats) {
  PlanResult result;
  result.status = PlanStatus::kInfeasible;
  result.expected_cost = 1000.0;
  PolicyNode node;
  node.id = 0;
  node.vertices = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()};
  node.belief = {0.5, 0.5};
  node.dead_end = true;
  node.value = 1000.0;
  node.outcomes.push_back({3, 0.5, {1}});
  result.policy.nodes.push_back(node);
  result.stats.expansions = 7;
  result.stats.sim_calls = 42;
  result.stats.solution_size = 1;
  const std::vector<Vertex> vertices = {{"w", Eigen::Isometry3d::Identity(), true},
                                        {"d", Eigen::Isometry3d::Identity(), false}};
  const v1::PlanResponse msg = ToProto(result, "r7", vertices);
  EXPECT_EQ(msg.request_id(), "r7");
  EXPECT_EQ(msg.status(), v1::INFEASIBLE);
  EXPECT_EQ(msg.expected_cost(), 1000.0);
  ASSERT_EQ(msg.policy().nodes_size(), 1);
  const v1::PolicyNode& n = msg.policy().nodes(0);
  EXPECT_TRUE(n.dead_end());
  EXPECT_EQ(n.action(), -1);
  ASSERT_EQ(n.vertices_size(), 2);
  EXPECT_EQ(n.vertices(0).id(), "w");
  EXPECT_TRUE(n.vertices(0).fixed());
  ASSERT_EQ(n.outcomes_size(), 1);
  EXPECT_EQ(n.outcomes(0).node(), 3u);
  EXPECT_EQ(n.outcomes(0).candidates(0), 1u);
  EXPECT_EQ(msg.stats().expansions(), 7u);
  EXPECT_EQ(msg.stats().sim_calls(), 42u);
}

TEST(ToProto, PlanResultWithoutVerticesLeavesIdsEmpty) {
  PlanResult result;
  PolicyNode node;
  node.vertices = {Eigen::Isometry3d::Identity()};
  result.policy.nodes.push_back(node);
  const v1::PlanResponse msg = ToProto(result, "r");
  ASSERT_EQ(msg.policy().nodes(0).vertices_size(), 1);
  EXPECT_EQ(msg.policy().nodes(0).vertices(0).id(), "");
}

TEST(ToProto, CancelledResultIsABestSoFarPolicy) {
  PlanResult result;
  result.status = PlanStatus::kCancelled;
  EXPECT_EQ(ToProto(result, "r").status(), v1::BUDGET_EXHAUSTED);
}

// ------------------------------------------------------------------- JSON

TEST(ParseJson, InvalidJsonNamesWhatAndStaysOnOneLine) {
  v1::PlanRequest msg;
  try {
    ParseJson("{\"problem\": [1, 2", &msg, "req.json");
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    // Inside the parentheses is protobuf's own description of the error.
    EXPECT_THAT(e.what(), StartsWith("req.json: invalid gkplan.v1.PlanRequest JSON ("));
    EXPECT_THAT(e.what(), EndsWith(")"));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

TEST(ParseJson, UnknownFieldIsAnError) {
  v1::PlanRequest msg;
  EXPECT_THROW(ParseJson(R"({"problme": {}})", &msg, "x"), InvalidArgument);
}

TEST(ToJson, NamesAreLowerCamelCaseAndDefaultsArePrinted) {
  v1::PlanResponse msg;
  msg.set_request_id("r1");
  const std::string json = ToJson(msg);
  EXPECT_THAT(json, HasSubstr("\"requestId\": \"r1\""));
  EXPECT_THAT(json, HasSubstr("\"expectedCost\": 0"));
  EXPECT_EQ(json.find("request_id"), std::string::npos);
}

// --------------------------------------------------------------- handlers

TEST(HandlePlan, InvalidCoreProblemIsInvalidArgumentWithTheProblemPath) {
  v1::PlanRequest request;
  *request.mutable_problem() = TwoDrawers();
  *request.mutable_problem()
       ->mutable_candidates(0)
       ->mutable_edges(0)
       ->mutable_modes(0)
       ->mutable_joint()
       ->mutable_axis() = v1::Vec3();
  v1::PlanResponse response;
  const grpc::Status status = HandlePlan(request, Termination{}, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "problem.candidates[0].edges[0].modes[0].joint.axis: not a unit vector (|axis| = 0)");
}

TEST(HandlePlan, ProtoLevelErrorIsInvalidArgument) {
  v1::PlanRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.mutable_problem()->mutable_goal()->clear_displacement();
  v1::PlanResponse response;
  const grpc::Status status = HandlePlan(request, Termination{}, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "problem.goal: neither displacement nor target set (expected one)");
}

TEST(HandlePlan, TwoDrawersArePlannedOptimallyWithNamedVertices) {
  v1::PlanRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_request_id("two-drawers");
  v1::PlanResponse response;
  const grpc::Status status = HandlePlan(request, Termination{}, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.request_id(), "two-drawers");
  EXPECT_EQ(response.status(), v1::OPTIMAL);
  EXPECT_GT(response.expected_cost(), 0.0);
  ASSERT_GT(response.policy().nodes_size(), 0);
  const v1::PolicyNode& start = response.policy().nodes(0);
  EXPECT_EQ(start.id(), 0u);
  ASSERT_EQ(start.vertices_size(), 2);
  EXPECT_EQ(start.vertices(0).id(), "frame");
  EXPECT_TRUE(start.vertices(0).fixed());
  EXPECT_EQ(start.vertices(1).id(), "handle");
  EXPECT_GE(start.action(), 0);
  EXPECT_GT(response.stats().expansions(), 0u);
}

TEST(HandlePlan, SetCancelFlagIsCancelled) {
  v1::PlanRequest request;
  *request.mutable_problem() = TwoDrawers();
  const std::atomic<bool> cancel{true};
  v1::PlanResponse response;
  const grpc::Status status =
      HandlePlan(request, Termination{}.WithCancelFlag(&cancel), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED);
}

TEST(HandleSimulate, MissingActionAndForceIsInvalidArgument) {
  v1::SimulateRequest request;
  *request.mutable_problem() = TwoDrawers();
  v1::SimulateResponse response;
  const grpc::Status status = HandleSimulate(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "act: set action or force");
}

TEST(HandleSimulate, ActionIndexMovesTheHandleOneStep) {
  v1::SimulateRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_candidate(0);
  request.set_action(0);  // +x, along slide-x
  v1::SimulateResponse response;
  const grpc::Status status = HandleSimulate(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.vertices_size(), 2);
  EXPECT_EQ(response.vertices(1).id(), "handle");
  EXPECT_NEAR(response.vertices(1).pose().position().x(), 0.3 + 0.05, 1e-6);  // step 0.05 m
}

TEST(HandleSimulate, ExplicitForceAcrossTheAxisDoesNotMove) {
  v1::SimulateRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_candidate(0);
  request.mutable_force()->set_z(1.0);
  v1::SimulateResponse response;
  ASSERT_TRUE(HandleSimulate(request, &response).ok());
  EXPECT_NEAR(response.vertices(1).pose().position().x(), 0.3, 1e-9);
  EXPECT_NEAR(response.vertices(1).pose().position().z(), 0.5, 1e-9);
}

TEST(HandleSimulate, ActionIndexOutOfRangeIsInvalidArgument) {
  v1::SimulateRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_action(3);
  v1::SimulateResponse response;
  const grpc::Status status = HandleSimulate(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "action: 3 (expected an index below 3, the size of the action set)");
}

TEST(HandleSimulate, CandidateIndexOutOfRangeIsInvalidArgument) {
  v1::SimulateRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_candidate(2);
  request.set_action(0);
  v1::SimulateResponse response;
  const grpc::Status status = HandleSimulate(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "candidate: 2 (expected an index below 2, the number of candidates)");
}

TEST(HandleUpdateBelief, MissingActionAndForceIsInvalidArgument) {
  v1::UpdateBeliefRequest request;
  *request.mutable_problem() = TwoDrawers();
  v1::UpdateBeliefResponse response;
  const grpc::Status status = HandleUpdateBelief(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "act: set action or force");
}

TEST(HandleUpdateBelief, ObservedVertexWithoutPoseIsRejectedWithItsPath) {
  v1::UpdateBeliefRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_action(0);
  request.add_observed()->set_id("handle");
  v1::UpdateBeliefResponse response;
  const grpc::Status status = HandleUpdateBelief(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "observed[0].pose: missing (expected the observed pose)");
}

TEST(HandleUpdateBelief, ObservedBadQuaternionIsRejectedWithItsPath) {
  v1::UpdateBeliefRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_action(0);
  *request.add_observed() = request.problem().vertices(0);
  *request.add_observed() = request.problem().vertices(1);
  *request.mutable_observed(1)->mutable_pose()->mutable_orientation() = Quat(0, 0, 0, 0);
  v1::UpdateBeliefResponse response;
  const grpc::Status status = HandleUpdateBelief(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "observed[1].pose.orientation: all-zero quaternion (expected a unit quaternion)");
}

TEST(HandleUpdateBelief, UnknownObservedVertexIsInvalidArgument) {
  v1::UpdateBeliefRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_action(0);
  v1::Vertex* seen = request.add_observed();
  seen->set_id("nope");
  seen->mutable_pose()->mutable_position()->set_x(0.35);
  v1::UpdateBeliefResponse response;
  const grpc::Status status = HandleUpdateBelief(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "observed[0].id: unknown vertex 'nope' (expected the id of one of the problem's vertices)");
}

TEST(HandleUpdateBelief, MotionAlongXFavoursSlideX) {
  v1::UpdateBeliefRequest request;
  *request.mutable_problem() = TwoDrawers();
  request.set_action(0);  // +x
  v1::Vertex* seen = request.add_observed();
  seen->set_id("handle");
  seen->mutable_pose()->mutable_position()->set_x(0.35);
  seen->mutable_pose()->mutable_position()->set_z(0.5);
  v1::UpdateBeliefResponse response;
  const grpc::Status status = HandleUpdateBelief(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.belief_size(), 2);
  ASSERT_EQ(response.log_likelihood_size(), 2);
  EXPECT_GT(response.belief(0), 0.99);
  EXPECT_TRUE(response.explained());
}

TEST(ConvertTest, GoalOriginRoundTrips) {
  Problem p = MakeScenario("drawer", 0).problem;
  EXPECT_FALSE(FromProto(ToProto(p)).goal.origin.has_value());
  EXPECT_FALSE(ToProto(p).goal().has_origin());
  p.goal.origin = Eigen::Vector3d(0.12, -0.5, 0.75);
  const v1::PlanningProblem msg = ToProto(p);
  ASSERT_TRUE(msg.goal().has_origin());
  EXPECT_EQ(msg.goal().origin().y(), -0.5);
  const Problem back = FromProto(msg);
  ASSERT_TRUE(back.goal.origin.has_value());
  EXPECT_EQ(*back.goal.origin, *p.goal.origin);
}

}  // namespace
}  // namespace gkplan::convert
