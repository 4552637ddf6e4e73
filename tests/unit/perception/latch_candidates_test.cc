// SPDX-License-Identifier: Apache-2.0
// Latched and locked candidates (docs/perception.md "Latches"): a lever at
// the grasp, seen in the depth image, adds the latched variant of every
// axis; a bar, a knob or a grasp on the panel does not. Frames are the
// worlds' own camera views (MakeWorld) rendered by the synthetic camera, and
// hand-built depth images for the lever geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/gkgraph/gkgraph.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "core/scenarios/world.h"
#include "perception/pipeline.h"
#include "robot_bridge/simworld/camera.h"

namespace gkplan::perception {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kAxisAngle = 5.0 * kDeg;  // [rad] proposed vs true lever axis
constexpr double kPivotLine = 0.02;        // [m] proposed pivot vs the true lever axis line

const Vertex* Find(const std::vector<Vertex>& vertices, const std::string& id) {
  for (const Vertex& v : vertices) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

const Edge* FindEdge(const Mechanism& m, const std::string& id) {
  for (const Edge& e : m.edges) {
    if (e.id == id) return &e;
  }
  return nullptr;
}

/// The world's start frame from its own camera, through the whole pipeline.
PerceptionResult Perceive(const WorldSpec& world, const PipelineOptions& base = {}) {
  Intrinsics K;
  K.width = world.camera.width;
  K.height = world.camera.height;
  K.fx = world.camera.fx;
  K.fy = world.camera.fy;
  K.cx = world.camera.cx;
  K.cy = world.camera.cy;
  K.depth_scale = world.camera.depth_scale;
  std::vector<Eigen::Isometry3d> x;
  for (const Vertex& v : world.vertices) x.push_back(v.pose);
  const simworld::RgbdFrame frame = simworld::SyntheticCamera(K).Render(world.vertices, world.boxes, world.markers, x,
                                                                        world.camera.X_WC, 1);
  PipelineOptions options = base;
  options.X_WC = frame.X_WC;
  options.displacement = world.goal.displacement;
  GraspInput grasp;
  grasp.p_C = frame.X_WC.inverse() * Find(world.vertices, world.grasp_vertex)->pose.translation();
  return RunPipeline(frame.color, frame.depth, frame.K, grasp, options);
}

bool StartsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

/// The world's lever in W: the truth's "handle" edge.
struct LeverW {
  Eigen::Vector3d axis, point;
  double lower = 0.0, upper = 0.0;
};
LeverW HandleOf(const Mechanism& m, const std::vector<Vertex>& vertices) {
  const Edge* e = FindEdge(m, "handle");
  EXPECT_NE(e, nullptr) << m.name << " has no handle edge";
  if (e == nullptr) return {};
  const Eigen::Isometry3d& X_WF = Find(vertices, e->from)->pose;
  const Joint& j = e->modes.front().joint;
  return {(X_WF.linear() * j.axis).normalized(), X_WF * j.point, j.lower, j.upper};
}

// The latched door (lever handle, door held until the lever is past 0.5 rad):
// every plain axis gets its latched variant — the lever as edge "handle"
// (revolute about the door normal through the pivot, 0..0.8 rad, pushed
// down) and each articulated door edge rigid while the handle is below the
// release angle, then the axis — and one of them is the world's truth.
TEST(LatchCandidates, ALeverAtTheGraspGetsLatchedCandidatesConditionalOnTheHandle) {
  for (int seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("latched-door seed " + std::to_string(seed));
    const WorldSpec world = MakeWorld(MakeScenario("latched-door", static_cast<std::uint64_t>(seed)));
    const PerceptionResult r = Perceive(world);
    ASSERT_TRUE(r.lever.has_value()) << "no lever seen at the grasp";
    EXPECT_NEAR(r.lever->length, 0.1, 0.01) << "the lever is 0.1 m from its pivot to the grasp";
    EXPECT_LT(r.lever->width, 0.03);
    const LeverW truth = HandleOf(world.truth, world.vertices);

    int latched = 0, plain = 0, locked = 0;
    bool true_hinge = false;
    const Problem& p = r.problem;
    ASSERT_NO_THROW(ValidateProblem(p));
    ASSERT_EQ(p.candidates.size(), r.axis_of.size());
    for (std::size_t c = 0; c < p.candidates.size(); ++c) {
      const Mechanism& m = p.candidates[c];
      if (m.name == "locked") {
        ++locked;
        EXPECT_EQ(r.axis_of[c], -1);
        continue;
      }
      if (!StartsWith(m.name, "latched-")) {
        ++plain;
        EXPECT_EQ(FindEdge(m, "handle"), nullptr) << m.name;
        continue;
      }
      ++latched;
      // Its plain twin follows it.
      ASSERT_LT(c + 1, p.candidates.size());
      EXPECT_EQ(p.candidates[c + 1].name, m.name.substr(8));
      EXPECT_EQ(r.axis_of[c], r.axis_of[c + 1]);

      const LeverW got = HandleOf(m, p.vertices);
      EXPECT_LT(std::acos(std::min(1.0, got.axis.dot(truth.axis))), kAxisAngle)
          << m.name << ": lever axis, pushed down as the world's is";
      const Eigen::Vector3d off = got.point - truth.point;
      EXPECT_LT((off - off.dot(truth.axis) * truth.axis).norm(), kPivotLine) << m.name << ": pivot";
      EXPECT_DOUBLE_EQ(got.lower, 0.0);
      EXPECT_DOUBLE_EQ(got.upper, 0.8);

      int articulated = 0;
      for (const Edge& e : m.edges) {
        if (e.id == "handle") continue;
        if (e.modes.size() == 1) {
          EXPECT_EQ(e.modes.front().joint.type, JointType::kRigid) << m.name << " " << e.id;
          continue;
        }
        ++articulated;
        ASSERT_EQ(e.modes.size(), 2u) << m.name << " " << e.id;
        ASSERT_EQ(e.modes[0].when.size(), 1u);
        EXPECT_EQ(e.modes[0].when[0].edge, "handle");
        EXPECT_DOUBLE_EQ(e.modes[0].when[0].lower, -M_PI);
        EXPECT_DOUBLE_EQ(e.modes[0].when[0].upper, 0.5);
        EXPECT_EQ(e.modes[0].joint.type, JointType::kRigid);
        EXPECT_TRUE(e.modes[1].when.empty());
        EXPECT_NE(e.modes[1].joint.type, JointType::kRigid);
      }
      EXPECT_GE(articulated, 1) << m.name;

      // The truth: the world's door hinge as the released joint.
      const Edge* door = nullptr;
      for (const Edge& e : world.truth.edges) {
        if (e.modes.size() == 2) door = &e;
      }
      ASSERT_NE(door, nullptr);
      const Eigen::Isometry3d& X_WF = Find(world.vertices, door->from)->pose;
      const Eigen::Vector3d hinge_axis = (X_WF.linear() * door->modes[1].joint.axis).normalized();
      const Eigen::Vector3d hinge_point = X_WF * door->modes[1].joint.point;
      for (const Edge& e : m.edges) {
        if (e.modes.size() != 2 || e.modes[1].joint.type != JointType::kRevolute) continue;
        const Eigen::Isometry3d& X_WE = Find(p.vertices, e.from)->pose;
        const Eigen::Vector3d a = (X_WE.linear() * e.modes[1].joint.axis).normalized();
        const Eigen::Vector3d q = X_WE * e.modes[1].joint.point - hinge_point;
        if (std::abs(a.dot(hinge_axis)) > std::cos(kAxisAngle) &&
            (q - q.dot(hinge_axis) * hinge_axis).norm() < kPivotLine) {
          true_hinge = true;
        }
      }
    }
    EXPECT_GE(latched, 1);
    EXPECT_EQ(latched, plain) << "one latched variant per plain axis";
    EXPECT_EQ(locked, 1);
    EXPECT_TRUE(true_hinge) << "the true hinge is the released joint of a latched candidate";
    // The prior: "locked" 0.1, the others share 0.9.
    ASSERT_EQ(p.belief.size(), p.candidates.size());
    EXPECT_DOUBLE_EQ(p.belief.back(), 0.1);
    for (std::size_t c = 0; c + 1 < p.belief.size(); ++c) {
      EXPECT_DOUBLE_EQ(p.belief[c], 0.9 / static_cast<double>(p.candidates.size() - 1));
    }
  }
}

// The condition means what the planner's simulator makes of it: the door's
// edges stay in their rigid mode until the lever has turned past the release
// angle (GkGraph::ActiveMode, the same code the SIM uses).
TEST(LatchCandidates, TheDoorIsHeldUntilTheLeverIsPastTheReleaseAngle) {
  const WorldSpec world = MakeWorld(MakeScenario("latched-door", 2));
  const PerceptionResult r = Perceive(world);
  ASSERT_TRUE(r.lever.has_value());
  const Problem& p = r.problem;
  const Mechanism* latched = nullptr;
  for (const Mechanism& m : p.candidates) {
    if (StartsWith(m.name, "latched-")) latched = &m;
  }
  ASSERT_NE(latched, nullptr);
  const VertexTable table(p.vertices);
  const GkGraph graph(table, *latched, "candidates[latched]");
  EXPECT_TRUE(graph.state_dependent());
  const LeverW lever = HandleOf(*latched, p.vertices);
  const int grasp = table.Find("grasp");
  int door_edge = -1, handle_edge = -1;
  for (std::size_t e = 0; e < graph.edges().size(); ++e) {
    if (graph.edges()[e].id == "handle") handle_edge = static_cast<int>(e);
    if (graph.edges()[e].modes.size() == 2) door_edge = static_cast<int>(e);
  }
  ASSERT_GE(door_edge, 0);
  ASSERT_GE(handle_edge, 0);
  for (const double angle : {0.0, 0.3, 0.49, 0.51, 0.7}) {
    // Turn the grasp (the lever's end) about the lever axis; the door stays.
    State x = table.start_state();
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(angle, lever.axis).toRotationMatrix();
    turn.translation() = lever.point - turn.linear() * lever.point;
    x[static_cast<std::size_t>(grasp)] = turn * x[static_cast<std::size_t>(grasp)];
    EXPECT_NEAR(graph.JointCoordinate(handle_edge, x), angle, 1e-9);
    EXPECT_EQ(graph.ActiveMode(door_edge, x), angle <= 0.5 ? 0 : 1) << "lever at " << angle << " rad";
  }
}

// A bar handle grasped in its middle (cabinet, fridge, maybe-locked
// cabinet) or a grasp on the panel itself (the drawer's v7) is no lever: no
// latched candidate, and the locked one is there.
TEST(LatchCandidates, APlainHandleGetsNoLatchedCandidates) {
  for (const char* name : {"cabinet", "drawer", "fridge", "maybe-locked-cabinet"}) {
    for (int seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(std::string(name) + " seed " + std::to_string(seed));
      const PerceptionResult r = Perceive(MakeWorld(MakeScenario(name, static_cast<std::uint64_t>(seed))));
      EXPECT_FALSE(r.lever.has_value());
      ASSERT_FALSE(r.problem.candidates.empty());
      int locked = 0;
      for (const Mechanism& m : r.problem.candidates) {
        EXPECT_FALSE(StartsWith(m.name, "latched-")) << m.name;
        EXPECT_EQ(FindEdge(m, "handle"), nullptr) << m.name;
        locked += m.name == "locked" ? 1 : 0;
      }
      EXPECT_EQ(locked, 1);
      EXPECT_EQ(r.problem.candidates.back().name, "locked");
    }
  }
}

// --locked-prior 0 and --no-latch: the old candidate set, axes only.
TEST(LatchCandidates, BothCanBeTurnedOff) {
  PipelineOptions options;
  options.locked_prior = 0.0;
  options.latch.enabled = false;
  const PerceptionResult r = Perceive(MakeWorld(MakeScenario("latched-door", 1)), options);
  EXPECT_FALSE(r.lever.has_value());
  ASSERT_FALSE(r.problem.candidates.empty());
  for (const Mechanism& m : r.problem.candidates) {
    EXPECT_FALSE(StartsWith(m.name, "latched-")) << m.name;
    EXPECT_NE(m.name, "locked");
  }
  for (double b : r.problem.belief) EXPECT_DOUBLE_EQ(b, 1.0 / static_cast<double>(r.problem.candidates.size()));
}

// ------------------------------------------------------------ DetectLever

/// A 0.6 m × 0.8 m panel 1 m ahead facing the camera (normal −z), and a
/// depth image of it with a 2 × 2 cm bar 6 cm in front of it from (x0, y) to
/// (x1, y) [m, camera frame], no noise.
struct BarFrame {
  Intrinsics K;
  Rectangle panel;
  cv::Mat depth;
};
BarFrame Bar(double x0, double x1, double y) {
  BarFrame f;
  f.panel.center = Eigen::Vector3d(0, 0, 1);
  f.panel.u = Eigen::Vector3d::UnitX();
  f.panel.v = -Eigen::Vector3d::UnitY();
  f.panel.normal = -Eigen::Vector3d::UnitZ();
  f.panel.half_u = 0.3;
  f.panel.half_v = 0.4;
  f.depth = cv::Mat(f.K.height, f.K.width, CV_16UC1);
  constexpr double kFront = 0.94;  // [m] the bar's face
  for (int v = 0; v < f.K.height; ++v) {
    for (int u = 0; u < f.K.width; ++u) {
      const Eigen::Vector3d ray = f.K.Unproject(u, v, 1.0);
      const Eigen::Vector3d hit = ray * kFront;
      const bool on_bar = hit.x() >= x0 && hit.x() <= x1 && std::abs(hit.y() - y) <= 0.01;
      f.depth.at<uint16_t>(v, u) = static_cast<uint16_t>(std::lround((on_bar ? kFront : 1.0) * 1000.0));
    }
  }
  return f;
}

// Grasped at its end, a bar is a lever: the pivot is its other end, the axis
// the panel normal, signed so that a positive turn moves the grasp down
// (+y in the camera frame here, the image's down).
TEST(DetectLever, ABarGraspedAtItsEndIsALeverPivotingAtTheOtherEnd) {
  const BarFrame f = Bar(0.0, 0.1, 0.0);
  const Eigen::Vector3d down_C(0, 1, 0);
  const std::optional<Lever> right_end = DetectLever(f.depth, f.K, {f.panel}, Eigen::Vector3d(0.1, 0, 0.95), down_C);
  ASSERT_TRUE(right_end.has_value());
  EXPECT_NEAR(right_end->pivot.x(), 0.0, 0.005);
  EXPECT_NEAR(right_end->pivot.y(), 0.0, 0.005);
  EXPECT_NEAR(right_end->length, 0.1, 0.005);
  EXPECT_NEAR(right_end->width, 0.02, 0.005);
  EXPECT_EQ(right_end->rectangle, 0);
  // The grasp at +x of the pivot moves to +y (down) for a positive turn: axis × (grasp − pivot) ∥ +y.
  EXPECT_GT(right_end->axis.cross(Eigen::Vector3d(0.1, 0, 0.95) - right_end->pivot).normalized().y(), 0.99);

  const std::optional<Lever> left_end = DetectLever(f.depth, f.K, {f.panel}, Eigen::Vector3d(0.0, 0, 0.95), down_C);
  ASSERT_TRUE(left_end.has_value());
  EXPECT_NEAR(left_end->pivot.x(), 0.1, 0.005);
  EXPECT_NEAR(left_end->axis.dot(right_end->axis), -1.0, 1e-9) << "mirrored lever, opposite sense";

  // The world's down given nearly along the normal (a camera-frame problem):
  // the image's down decides, as with down = +y.
  const std::optional<Lever> along_normal =
      DetectLever(f.depth, f.K, {f.panel}, Eigen::Vector3d(0.1, 0, 0.95), Eigen::Vector3d(0, 0.1, -1));
  ASSERT_TRUE(along_normal.has_value());
  EXPECT_NEAR(along_normal->axis.dot(right_end->axis), 1.0, 1e-9);
}

TEST(DetectLever, ABarGraspedInItsMiddleOrAGraspAwayFromAnyHandleIsNoLever) {
  const BarFrame f = Bar(-0.08, 0.08, 0.0);
  const Eigen::Vector3d down_C(0, 1, 0);
  EXPECT_FALSE(DetectLever(f.depth, f.K, {f.panel}, Eigen::Vector3d(0.0, 0, 0.95), down_C).has_value());
  // 8 cm above the bar, on the panel: nothing at the grasp.
  EXPECT_FALSE(DetectLever(f.depth, f.K, {f.panel}, Eigen::Vector3d(0.0, -0.08, 0.99), down_C).has_value());
  // A short stub (3 cm) grasped at its end: too short for a lever.
  const BarFrame stub = Bar(0.0, 0.03, 0.0);
  EXPECT_FALSE(DetectLever(stub.depth, stub.K, {stub.panel}, Eigen::Vector3d(0.03, 0, 0.95), down_C).has_value());
  // No panel under the grasp.
  EXPECT_FALSE(DetectLever(f.depth, f.K, {}, Eigen::Vector3d(0.08, 0, 0.95), down_C).has_value());
  // Turned off.
  LatchOptions off;
  off.enabled = false;
  const BarFrame lever = Bar(0.0, 0.1, 0.0);
  EXPECT_FALSE(
      DetectLever(lever.depth, lever.K, {lever.panel}, Eigen::Vector3d(0.1, 0, 0.95), down_C, off).has_value());
}

// Options out of range name the option; a depth image of the wrong size too.
TEST(DetectLever, BadOptionsAndFramesNameTheField) {
  const auto message = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "no exception";
  };
  LatchOptions latch;
  latch.release = 0.9;  // past the travel
  EXPECT_EQ(message([&] { CheckLatchOptions(latch); }).rfind("release: 0.9", 0), 0u);
  latch.release = 0.5;
  latch.lever_travel = 4.0;
  EXPECT_EQ(message([&] { CheckLatchOptions(latch); }).rfind("lever_travel: 4", 0), 0u);

  const BarFrame f = Bar(0.0, 0.1, 0.0);
  PipelineOptions options;
  options.locked_prior = 1.0;
  GraspInput g;
  g.p_C = Eigen::Vector3d(0.1, 0, 0.95);
  const cv::Mat color(f.K.height, f.K.width, CV_8UC3, cv::Scalar(128, 128, 128));
  EXPECT_EQ(message([&] { RunPipeline(color, f.depth, f.K, g, options); }).rfind("locked_prior: 1", 0), 0u);

  const cv::Mat small(10, 10, CV_16UC1, cv::Scalar(1000));
  EXPECT_EQ(message([&] { DetectLever(small, f.K, {f.panel}, *g.p_C, Eigen::Vector3d(0, 1, 0)); }).rfind("depth: 10x10", 0),
            0u);
}

}  // namespace
}  // namespace gkplan::perception
