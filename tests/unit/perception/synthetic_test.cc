// SPDX-License-Identifier: Apache-2.0
// Perception on synthetic frames of the bundled scenes: random marker
// placements (MakeScenario seeds) seen from random viewpoints at 1–2 m.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>

#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "perception/io.h"
#include "perception/pipeline.h"
#include "robot_bridge/simworld/camera.h"

namespace gkplan::perception {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kScenes = 100;
constexpr double kMarkerPosition = 0.01;     // [m]
constexpr double kMarkerAngle = 3.0 * kDeg;  // [rad]
constexpr double kAxisAngle = 3.0 * kDeg;    // [rad]
constexpr double kHingeOffset = 0.03;        // [m] hinge line within this of the true one: the right side

struct WorldAxis {
  JointType type = JointType::kRigid;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  ///< W
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      ///< W [m]
};

/// The articulated joint of a mechanism, in W (all its articulated edges agree).
WorldAxis AxisOf(const Mechanism& m, const std::vector<Vertex>& vertices) {
  for (const Edge& e : m.edges) {
    const Joint& j = e.modes.front().joint;
    if (j.type == JointType::kRigid) continue;
    for (const Vertex& v : vertices) {
      if (v.id != e.from) continue;
      return {j.type, (v.pose.linear() * j.axis).normalized(), v.pose * j.point};
    }
  }
  return {};
}

std::string Str(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f %.3f %.3f)", v.x(), v.y(), v.z());
  return buf;
}

bool SameAxis(const WorldAxis& a, const WorldAxis& b) {
  if (a.type != b.type) return false;
  if (std::acos(std::clamp(a.direction.dot(b.direction), -1.0, 1.0)) > kAxisAngle) return false;
  if (a.type == JointType::kPrismatic) return true;
  const Eigen::Vector3d r = b.point - a.point;
  return (r - r.dot(a.direction) * a.direction).norm() < kHingeOffset;
}

/// The centre of the moving panel, where the camera looks.
Eigen::Vector3d PanelCentre(const Scenario& s) {
  for (const SceneBox& b : s.boxes) {
    if (b.name == "door" || b.name == "drawer-front") return b.X_WB.translation();
  }
  return Eigen::Vector3d(0, 0, 1);
}

TEST(SyntheticScenes, MarkersAreAccurateAndTheTrueMechanismIsProposed) {
  const char* names[] = {"cabinet", "drawer", "fridge"};
  const simworld::SyntheticCamera camera;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const char* dump = std::getenv("GKPLAN_PERCEPTION_DUMP");  // a folder: write overlays to look at failures

  // GKPLAN_PERCEPTION_SCENES=n runs the first n scenes only (debugging; the thresholds are for all 100).
  const char* limit = std::getenv("GKPLAN_PERCEPTION_SCENES");
  const int scenes = limit ? std::atoi(limit) : kScenes;
  int found_truth = 0, markers_seen = 0, markers_placed = 0, markers_accurate = 0;
  for (int k = 0; k < scenes; ++k) {
    const std::string name = names[k % 3];
    const Scenario s = MakeScenario(name, static_cast<std::uint64_t>(k / 3 + 1));
    // Viewpoint: 1–2 m from the panel centre, within ±35° azimuth and
    // −10°..+25° elevation of its outward normal (+x).
    const double distance = 1.0 + uniform(rng);
    const double azimuth = (-35.0 + 70.0 * uniform(rng)) * kDeg;
    const double elevation = (-10.0 + 35.0 * uniform(rng)) * kDeg;
    const Eigen::Vector3d target = PanelCentre(s);
    const Eigen::Vector3d eye =
        target + distance * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                            std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
    const simworld::RgbdFrame frame = camera.Render(s, simworld::LookAt(eye, target), static_cast<std::uint64_t>(k));

    const Vertex* grasp = nullptr;
    for (const Vertex& v : s.problem.vertices) {
      if (v.id == s.problem.goal.vertex) grasp = &v;
    }
    ASSERT_NE(grasp, nullptr);
    PipelineOptions options;
    options.X_WC = frame.X_WC;
    GraspInput g;
    g.p_C = frame.X_WC.inverse() * grasp->pose.translation();
    const PerceptionResult r = RunPipeline(frame.color, frame.depth, frame.K, g, options);

    // Marker accuracy, for every marker the detector reported.
    // Markers whose centre is in view (10 px margin) and faces the camera.
    for (const auto& m : s.markers) {
      for (const Vertex& v : s.problem.vertices) {
        if (v.id != m.vertex) continue;
        const Eigen::Vector3d p_C = frame.X_WC.inverse() * v.pose.translation();
        const Eigen::Vector3d n_C = frame.X_WC.linear().transpose() * v.pose.linear().col(2);
        if (p_C.z() <= 0.1 || n_C.dot(-p_C.normalized()) < 0.3) continue;
        const Eigen::Vector2d uv = frame.K.Project(p_C);
        if (uv.x() > 10 && uv.y() > 10 && uv.x() < frame.K.width - 10 && uv.y() < frame.K.height - 10) ++markers_placed;
      }
    }
    for (const auto& det : r.markers) {
      const SceneMarker* sm = nullptr;
      for (const auto& m : s.markers) {
        if (m.tag_id == det.id) sm = &m;
      }
      ASSERT_NE(sm, nullptr) << name << " scene " << k << ": tag " << det.id << " is not in the scene";
      const Vertex* truth = nullptr;
      for (const Vertex& v : s.problem.vertices) {
        if (v.id == sm->vertex) truth = &v;
      }
      ASSERT_TRUE(det.X_CM.has_value());
      const Eigen::Isometry3d X_WM = frame.X_WC * *det.X_CM;
      const double position = (X_WM.translation() - truth->pose.translation()).norm();
      const double angle = Eigen::AngleAxisd(truth->pose.linear().transpose() * X_WM.linear()).angle();
      if (position < kMarkerPosition && angle < kMarkerAngle) {
        ++markers_accurate;
      } else {
        std::printf("%s scene %d tag %d: position error %.4f m, angle error %.4f rad (normal %.4f rad)\n",
                    name.c_str(), k, det.id, position, angle,
                    std::acos(std::clamp(truth->pose.linear().col(2).dot(X_WM.linear().col(2)), -1.0, 1.0)));
      }
      ++markers_seen;
    }

    // At most 5 candidates per rectangle.
    std::vector<int> per_rect(r.rectangles.size(), 0);
    for (int a : r.axis_of) {
      if (a >= 0) ++per_rect[static_cast<std::size_t>(r.axes[static_cast<std::size_t>(a)].rectangle)];  // -1: "locked"
    }
    for (int n : per_rect) EXPECT_LE(n, 5);

    // What perception hands the planner must be a valid problem.
    if (!r.problem.candidates.empty()) {
      try {
        ValidateProblem(r.problem);
      } catch (const InvalidArgument& e) {
        ADD_FAILURE() << name << " scene " << k << ": invalid problem: " << e.what();
      }
    }

    const WorldAxis want = AxisOf(s.problem.candidates[s.truth], s.problem.vertices);
    bool ok = false;
    for (const Mechanism& m : r.problem.candidates) ok = ok || SameAxis(AxisOf(m, r.problem.vertices), want);
    found_truth += ok ? 1 : 0;
    if (!ok) {
      std::string why;
      for (const auto& w : r.warnings) why += " [" + w + "]";
      // Not a failure by itself: the requirement is on the fraction of scenes.
      std::printf("%s scene %d: true mechanism %s not among %zu candidates;%s\n", name.c_str(), k,
                  s.problem.candidates[s.truth].name.c_str(), r.problem.candidates.size(), why.c_str());
    }
    if (dump && !ok) {
      std::printf("  want type %d dir %s point %s\n", static_cast<int>(want.type), Str(want.direction).c_str(), Str(want.point).c_str());
      for (const Mechanism& m : r.problem.candidates) {
        const WorldAxis a = AxisOf(m, r.problem.vertices);
        std::printf("  %s type %d dir %s point %s\n", m.name.c_str(), static_cast<int>(a.type), Str(a.direction).c_str(), Str(a.point).c_str());
      }
      cv::imwrite(std::string(dump) + "/scene" + std::to_string(k) + ".png", DrawOverlay(frame.color, frame.K, r));
      cv::imwrite(std::string(dump) + "/depth" + std::to_string(k) + ".png", frame.depth);
    }
  }
  EXPECT_GE(markers_seen, markers_placed * 9 / 10) << "markers detected of those in view";
  EXPECT_GE(found_truth, scenes * 95 / 100);
  // Within 1 cm and 3°: all but a few small, oblique tags at 2 m whose
  // surface got no plane segment of its own (their normal then comes from the
  // tag's few depth pixels). Measured: 605 of 612 (98.9%).
  EXPECT_GE(markers_accurate, markers_seen * 98 / 100) << "markers within 1 cm and 3 degrees";
  std::printf("true mechanism proposed in %d of %d scenes; %d of %d markers in view detected, %d of them within 1 cm "
              "and 3 degrees\n",
              found_truth, scenes, markers_seen, markers_placed, markers_accurate);
}

}  // namespace
}  // namespace gkplan::perception

namespace gkplan::perception {
namespace {

// The node reads frames from files: PNG colour, 16-bit PNG depth, JSON
// intrinsics must give the same result as the frame in memory.
TEST(SyntheticScenes, FramesRoundTripThroughFiles) {
  const Scenario s = MakeScenario("cabinet", 5);
  const Eigen::Vector3d target(0.0, 0.0, 0.75);
  const simworld::RgbdFrame frame =
      simworld::SyntheticCamera().Render(s, simworld::LookAt(target + Eigen::Vector3d(1.3, -0.3, 0.3), target), 3);
  const char* dump = std::getenv("GKPLAN_PERCEPTION_DUMP");
  const std::string dir = dump ? dump : ::testing::TempDir();
  ASSERT_TRUE(cv::imwrite(dir + "/cabinet_rgb.png", frame.color));
  ASSERT_TRUE(cv::imwrite(dir + "/cabinet_depth.png", frame.depth));
  {
    std::ofstream k(dir + "/cabinet_k.json");
    k << "{\"fx\": " << frame.K.fx << ", \"fy\": " << frame.K.fy << ", \"cx\": " << frame.K.cx << ", \"cy\": " << frame.K.cy
      << ", \"depthScale\": " << frame.K.depth_scale << "}\n";
  }
  const Eigen::Vector3d grasp_W = s.problem.vertices.back().pose.translation();
  const Eigen::Vector3d grasp_C = frame.X_WC.inverse() * grasp_W;
  std::ofstream(dir + "/cabinet_grasp.txt") << grasp_C.x() << "," << grasp_C.y() << "," << grasp_C.z() << "\n";

  GraspInput g;
  g.p_C = grasp_C;
  const PerceptionResult direct = RunPipeline(frame.color, frame.depth, frame.K, g);
  const PerceptionResult loaded = RunPipeline(LoadColor(dir + "/cabinet_rgb.png"), LoadDepth(dir + "/cabinet_depth.png"),
                                              LoadIntrinsics(dir + "/cabinet_k.json"), g);
  EXPECT_EQ(loaded.markers.size(), direct.markers.size());
  ASSERT_EQ(loaded.problem.candidates.size(), direct.problem.candidates.size());
  EXPECT_GT(loaded.problem.candidates.size(), 0u);
  for (std::size_t i = 0; i < loaded.problem.candidates.size(); ++i) {
    EXPECT_EQ(loaded.problem.candidates[i].name, direct.problem.candidates[i].name);
  }
}

}  // namespace
}  // namespace gkplan::perception

namespace gkplan::simworld {
namespace {

// A box attached to a vertex moves rigidly with it: pull every door vertex
// 0.1 m toward a camera straight in front, and the door's depth drops by 0.1 m
// while the frame's stays.
TEST(SyntheticCamera, BoxesMoveWithTheirVertex) {
  const Scenario s = MakeScenario("cabinet", 2);
  CameraNoise quiet;
  quiet.enabled = false;
  const SyntheticCamera camera(perception::KinectIntrinsics(), quiet);
  const Eigen::Vector3d target(0.0, 0.0, 0.75);
  const Eigen::Isometry3d X_WC = LookAt(target + Eigen::Vector3d(1.5, 0, 0), target);
  State moved;
  for (const Vertex& v : s.problem.vertices) {
    Eigen::Isometry3d X = v.pose;
    if (!v.fixed) X.translation().x() += 0.1;
    moved.push_back(X);
  }
  const RgbdFrame before = camera.Render(s, X_WC);
  const RgbdFrame after = camera.Render(s, moved, X_WC);
  ASSERT_EQ(before.depth.type(), CV_16UC1);
  ASSERT_EQ(before.color.type(), CV_8UC3);
  const int u = static_cast<int>(before.K.cx), v = static_cast<int>(before.K.cy);  // the door's middle
  EXPECT_NEAR(static_cast<double>(before.depth.at<uint16_t>(v, u)) - after.depth.at<uint16_t>(v, u), 100.0, 2.0);
  EXPECT_EQ(before.depth.at<uint16_t>(5, 5), after.depth.at<uint16_t>(5, 5));  // the wall behind
}

TEST(SyntheticCamera, StateOfTheWrongSizeIsRejected) {
  const Scenario s = MakeScenario("drawer", 1);
  try {
    SyntheticCamera().Render(s, State(2), Eigen::Isometry3d::Identity());
    ADD_FAILURE() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()), "x: 2 poses, expected one per vertex (" + std::to_string(s.problem.vertices.size()) + ")");
  }
}

}  // namespace
}  // namespace gkplan::simworld
