// SPDX-License-Identifier: Apache-2.0
// The real gkplan-perception binary on frames written to files: --camera-pose
// expresses the problem in the world frame; `scene` reports what perception
// found, on the real Kinect laptop frame and on a synthetic frame with markers.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "core/scenarios/scenarios.h"
#include "perception/io.h"
#include "perception/scene.pb.h"
#include "proto/convert/convert.h"
#include "robot_bridge/simworld/camera.h"

namespace gkplan::perception {
namespace {

struct CliRun {
  int code = -1;
  std::string err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs gkplan-perception with `args`; a crash (exit by signal) fails the test.
CliRun Perception(const std::string& dir, const std::string& args) {
  const std::string err = dir + "/stderr.txt";
  const std::string cmd = std::string(GKPLAN_PERCEPTION_BIN) + " " + args + " > /dev/null 2> " + err;
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status)) << cmd;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(err)};
}

class PerceptionCli : public ::testing::Test {
 protected:
  void SetUp() override {
    scenario_ = MakeScenario("cabinet", 5);
    const Eigen::Vector3d target(0.0, 0.0, 0.75);
    const simworld::RgbdFrame frame = simworld::SyntheticCamera().Render(
        scenario_, simworld::LookAt(target + Eigen::Vector3d(1.3, -0.3, 0.3), target), 3);
    X_WC_ = frame.X_WC;
    // ctest runs each test in a process of its own, two at a time: one folder per process.
    dir_ = ::testing::TempDir() + "/perception_cli_" + std::to_string(::getpid());
    ASSERT_EQ(std::system(("mkdir -p " + dir_).c_str()), 0);
    ASSERT_TRUE(cv::imwrite(dir_ + "/rgb.png", frame.color));
    ASSERT_TRUE(cv::imwrite(dir_ + "/depth.png", frame.depth));
    std::ofstream(dir_ + "/k.json") << "{\"fx\": " << frame.K.fx << ", \"fy\": " << frame.K.fy << ", \"cx\": "
                                     << frame.K.cx << ", \"cy\": " << frame.K.cy
                                     << ", \"depthScale\": " << frame.K.depth_scale << "}\n";
    const Eigen::Vector3d grasp_C = X_WC_.inverse() * scenario_.problem.vertices.back().pose.translation();
    std::ostringstream g;
    g.precision(17);
    g << grasp_C.x() << "," << grasp_C.y() << "," << grasp_C.z();
    grasp_ = g.str();
    base_args_ = "problem " + FrameArgs() + " --grasp " + grasp_;
  }

  std::string PoseArg() const {
    const Eigen::Quaterniond q(X_WC_.linear());
    std::ostringstream p;
    p.precision(17);
    p << X_WC_.translation().x() << "," << X_WC_.translation().y() << "," << X_WC_.translation().z() << "," << q.w()
      << "," << q.x() << "," << q.y() << "," << q.z();
    return p.str();
  }

  gkplan::v1::PlanRequest Load(const std::string& path) const {
    gkplan::v1::PlanRequest request;
    convert::ParseJson(Slurp(path), &request, path);
    return request;
  }

  std::string FrameArgs() const {
    return "--color " + dir_ + "/rgb.png --depth " + dir_ + "/depth.png --intrinsics " + dir_ + "/k.json";
  }

  Scenario scenario_;
  Eigen::Isometry3d X_WC_ = Eigen::Isometry3d::Identity();
  std::string dir_;
  std::string base_args_;
  std::string grasp_;  ///< "X,Y,Z" of the scenario's grasp vertex in C [m]
};

/// The scene JSON, parsed against its schema: an unknown field fails the test.
v1::Scene LoadScene(const std::string& path) {
  v1::Scene scene;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(Slurp(path), &scene, options);
  EXPECT_TRUE(status.ok()) << path << ": " << status.message();
  return scene;
}

Eigen::Vector3d Vec(const google::protobuf::RepeatedField<double>& v) {
  EXPECT_EQ(v.size(), 3);
  return v.size() == 3 ? Eigen::Vector3d(v[0], v[1], v[2]) : Eigen::Vector3d::Zero();
}

Eigen::Vector3d Vec(const google::protobuf::ListValue& v) {
  EXPECT_EQ(v.values_size(), 3);
  if (v.values_size() != 3) return Eigen::Vector3d::Zero();
  return {v.values(0).number_value(), v.values(1).number_value(), v.values(2).number_value()};
}

/// Every plane's normal is unit, every rectangle's corners lie on its plane,
/// every axis direction is unit and its rectangle exists.
void ExpectConsistent(const v1::Scene& scene) {
  for (const auto& p : scene.planes()) EXPECT_NEAR(Vec(p.normal()).norm(), 1.0, 1e-9);
  for (const auto& r : scene.rectangles()) {
    ASSERT_GE(r.plane(), 0);
    ASSERT_LT(r.plane(), scene.planes_size());
    const auto& plane = scene.planes(r.plane());
    ASSERT_EQ(r.corners_size(), 4);
    for (const auto& c : r.corners()) EXPECT_NEAR(Vec(plane.normal()).dot(Vec(c)) + plane.offset(), 0.0, 1e-9);
  }
  for (const auto& a : scene.axes()) {
    EXPECT_TRUE(a.type() == v1::REVOLUTE || a.type() == v1::PRISMATIC) << a.name();
    EXPECT_NEAR(Vec(a.direction()).norm(), 1.0, 1e-9) << a.name();
    EXPECT_GE(a.rectangle(), 0);
    EXPECT_LT(a.rectangle(), scene.rectangles_size());
  }
}

TEST_F(PerceptionCli, CameraPosePutsTheProblemInTheWorldFrame) {
  ASSERT_EQ(Perception(dir_, base_args_ + " --out " + dir_ + "/camera.json").code, 0);
  ASSERT_EQ(Perception(dir_, base_args_ + " --camera-pose " + PoseArg() + " --out " + dir_ + "/world.json").code, 0);
  const gkplan::v1::PlanRequest in_camera = Load(dir_ + "/camera.json");
  const gkplan::v1::PlanRequest in_world = Load(dir_ + "/world.json");
  ASSERT_EQ(in_camera.problem().vertices_size(), in_world.problem().vertices_size());
  ASSERT_GT(in_world.problem().vertices_size(), 2);
  int matched = 0;
  for (int k = 0; k < in_world.problem().vertices_size(); ++k) {
    const Eigen::Isometry3d X_CV = convert::PoseFromProto(in_camera.problem().vertices(k).pose(), "camera");
    const Eigen::Isometry3d X_WV = convert::PoseFromProto(in_world.problem().vertices(k).pose(), "world");
    EXPECT_TRUE((X_WC_ * X_CV).isApprox(X_WV, 1e-9)) << in_world.problem().vertices(k).id();
    // The detected markers land where the scenario put them in the world.
    for (const Vertex& truth : scenario_.problem.vertices) {
      if (truth.id != in_world.problem().vertices(k).id()) continue;
      EXPECT_LT((X_WV.translation() - truth.pose.translation()).norm(), 0.02) << truth.id;
      ++matched;
    }
  }
  EXPECT_GE(matched, 2);
  // Joints are relative to their vertices: the candidates do not change.
  ASSERT_EQ(in_camera.problem().candidates_size(), in_world.problem().candidates_size());
  for (int c = 0; c < in_world.problem().candidates_size(); ++c) {
    EXPECT_EQ(in_camera.problem().candidates(c).DebugString(), in_world.problem().candidates(c).DebugString());
  }
}

TEST_F(PerceptionCli, CameraPoseWithTooFewNumbersIsRejected) {
  const CliRun run = Perception(dir_, base_args_ + " --camera-pose 1,2,3 --out " + dir_ + "/bad.json");
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("--camera-pose: \"1,2,3\" has 3 numbers, expected 7"), std::string::npos) << run.err;
}

TEST_F(PerceptionCli, CameraPoseWithAZeroQuaternionIsRejected) {
  const CliRun run = Perception(dir_, base_args_ + " --camera-pose 0,0,1,0,0,0,0 --out " + dir_ + "/bad.json");
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("--camera-pose: quaternion (qw, qx, qy, qz) = (0, 0, 0, 0) is not a unit quaternion"),
            std::string::npos)
      << run.err;
}

TEST_F(PerceptionCli, SceneListsTheMarkersWhereTheScenarioPutThem) {
  ASSERT_EQ(Perception(dir_, "scene " + FrameArgs() + " --grasp " + grasp_ + " --out " + dir_ + "/scene.json --overlay " +
                                 dir_ + "/scene.png")
                .code,
            0);
  const v1::Scene scene = LoadScene(dir_ + "/scene.json");
  ExpectConsistent(scene);
  int matched = 0;
  for (const auto& m : scene.markers()) {
    const SceneMarker* placed = nullptr;
    for (const auto& sm : scenario_.markers) {
      if (sm.tag_id == m.id()) placed = &sm;
    }
    ASSERT_NE(placed, nullptr) << "tag " << m.id() << " is not in the scenario";
    for (const Vertex& truth : scenario_.problem.vertices) {
      if (truth.id != placed->vertex) continue;
      const Eigen::Isometry3d X_CV = X_WC_.inverse() * truth.pose;
      ASSERT_EQ(m.pose().orientation_size(), 4);
      const Eigen::Quaterniond q(m.pose().orientation(0), m.pose().orientation(1), m.pose().orientation(2),
                                 m.pose().orientation(3));
      EXPECT_NEAR(q.norm(), 1.0, 1e-9) << "tag " << m.id();
      EXPECT_LT((Vec(m.pose().position()) - X_CV.translation()).norm(), 0.02) << "tag " << m.id();
      EXPECT_LT(q.angularDistance(Eigen::Quaterniond(X_CV.linear())), 5.0 * M_PI / 180.0) << "tag " << m.id();
      ++matched;
    }
  }
  EXPECT_GE(matched, 2);
  // The grasp report: the point given, and the candidates `problem` would write.
  ASSERT_TRUE(scene.has_grasp());
  const Eigen::Vector3d grasp_C = X_WC_.inverse() * scenario_.problem.vertices.back().pose.translation();
  EXPECT_LT((Vec(scene.grasp().point()) - grasp_C).norm(), 1e-12);
  ASSERT_EQ(Perception(dir_, base_args_ + " --out " + dir_ + "/problem.json").code, 0);
  const gkplan::v1::PlanRequest request = Load(dir_ + "/problem.json");
  ASSERT_EQ(scene.grasp().candidates_size(), request.problem().candidates_size());
  for (int c = 0; c < scene.grasp().candidates_size(); ++c) {
    const auto& candidate = scene.grasp().candidates(c);
    EXPECT_EQ(candidate.name(), request.problem().candidates(c).name());
    if (candidate.name() == "locked") {  // the all-rigid candidate has no axis
      EXPECT_EQ(candidate.axis(), -1);
      continue;
    }
    ASSERT_GE(candidate.axis(), 0);
    ASSERT_LT(candidate.axis(), scene.axes_size());
    EXPECT_EQ(scene.axes(candidate.axis()).name(), candidate.name());
  }
  const cv::Mat overlay = cv::imread(dir_ + "/scene.png", cv::IMREAD_COLOR);
  EXPECT_EQ(overlay.size(), cv::Size(640, 480));
}

TEST_F(PerceptionCli, SceneWithoutAGraspHasNoGraspReport) {
  ASSERT_EQ(Perception(dir_, "scene " + FrameArgs() + " --out " + dir_ + "/nograsp.json").code, 0);
  const v1::Scene scene = LoadScene(dir_ + "/nograsp.json");
  EXPECT_FALSE(scene.has_grasp());
  EXPECT_GE(scene.markers_size(), 2);
  EXPECT_GE(scene.rectangles_size(), 1);
}

struct BadFlag {
  std::string args;      ///< after "scene <frame>"
  std::string expected;  ///< in stderr
};

TEST_F(PerceptionCli, SceneBadFlagsExitTwoNamingTheFlag) {
  const std::string out = " --out " + dir_ + "/bad.json";
  const BadFlag cases[] = {
      {"", "--out is required"},
      {out + " --grasp 1,2", "--grasp: \"1,2\" has 2 numbers, expected 3"},
      {out + " --grasp 1,2,x", "--grasp: \"1,2,x\" is not a list of numbers"},
      {out + " --grasp-pixel 9999,5", "--grasp-pixel: grasp pixel (9999, 5): outside the 640x480 image"},
      {out + " --grasp 0,0,1 --grasp-pixel 3,4", "--grasp excludes --grasp-pixel"},
      {out + " --tag-size -1", "--tag-size: \"-1\" is not a positive number"},
      {out + " --family tag99h1", "--family: tag99h1 not in"},
      {out + " --bogus", "--bogus"},
      {" --out /nonexistent/dir/s.json", "--out: cannot write /nonexistent/dir/s.json"},
      {out + " --overlay /nonexistent/dir/o.png", "--overlay: cannot write /nonexistent/dir/o.png"},
  };
  for (const BadFlag& c : cases) {
    const CliRun run = Perception(dir_, "scene " + FrameArgs() + c.args);
    EXPECT_EQ(run.code, 2) << c.args;
    EXPECT_NE(run.err.find(c.expected), std::string::npos) << c.args << "\n" << run.err;
  }
  const CliRun missing = Perception(dir_, "scene --color " + dir_ + "/none.png --depth " + dir_ + "/depth.png --intrinsics " +
                                              dir_ + "/k.json" + out);
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("--color: " + dir_ + "/none.png: cannot open file"), std::string::npos) << missing.err;
}

TEST_F(PerceptionCli, ProblemAndMarkersNameTheFlagOfAnUnreadableFile) {
  const CliRun problem = Perception(dir_, "problem --color " + dir_ + "/rgb.png --depth " + dir_ +
                                              "/none.png --intrinsics " + dir_ + "/k.json --grasp 0,0,1 --out " + dir_ +
                                              "/p.json");
  EXPECT_EQ(problem.code, 2);
  EXPECT_NE(problem.err.find("--depth: " + dir_ + "/none.png: cannot open file"), std::string::npos) << problem.err;
  const CliRun markers = Perception(dir_, "markers --color " + dir_ + "/rgb.png --intrinsics " + dir_ + "/none.json");
  EXPECT_EQ(markers.code, 2);
  EXPECT_NE(markers.err.find("--intrinsics: " + dir_ + "/none.json: cannot open file"), std::string::npos)
      << markers.err;
}

/// Least-squares plane n·p + d = 0 (|n| = 1, toward the camera) of the depth
/// pixels in `window`, and those pixels' points.
struct WindowFit {
  Eigen::Vector4d plane;
  std::vector<Eigen::Vector3d> points;
};

WindowFit FitWindow(const cv::Mat& depth, const Intrinsics& K, const cv::Rect& window) {
  WindowFit fit;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int v = window.y; v < window.y + window.height; ++v) {
    for (int u = window.x; u < window.x + window.width; ++u) {
      if (const uint16_t d = depth.at<uint16_t>(v, u)) fit.points.push_back(K.Unproject(u, v, d * K.depth_scale));
    }
  }
  for (const auto& p : fit.points) mean += p;
  mean /= static_cast<double>(fit.points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : fit.points) cov += (p - mean) * (p - mean).transpose();
  Eigen::Vector3d n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
  if (n.dot(mean) > 0) n = -n;
  fit.plane = {n.x(), n.y(), n.z(), -n.dot(mean)};
  return fit;
}

/// The index of the plane in `scene` that the window's points lie on: normal
/// within 5° of the window's, median |n·p + d| under 1 cm; -1 if none.
int PlaneOf(const v1::Scene& scene, const WindowFit& window) {
  for (int i = 0; i < scene.planes_size(); ++i) {
    const Eigen::Vector3d n = Vec(scene.planes(i).normal());
    if (n.dot(window.plane.head<3>()) < std::cos(5.0 * M_PI / 180.0)) continue;
    std::vector<double> residual;
    for (const auto& p : window.points) residual.push_back(std::abs(n.dot(p) + scene.planes(i).offset()));
    std::nth_element(residual.begin(), residual.begin() + residual.size() / 2, residual.end());
    if (residual[residual.size() / 2] < 0.01) return i;
  }
  return -1;
}

// The real Kinect frame (no markers): the floor and the lid are among the
// planes, and the lid hinge among the axes. The reference is derived from the
// depth image as in real_data_test.cc: least-squares planes through a window
// on the carpet and one on the lid's back; the hinge is where they meet.
TEST(PerceptionCliKinect, SceneShowsFloorLidAndTheLidHinge) {
  const std::string base = std::string(GKPLAN_TEST_DATA) + "/pcl/kinect_laptop/frame_20121214T142255.814212";
  const std::string dir = ::testing::TempDir() + "/perception_cli_kinect_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  const CliRun run = Perception(dir, "scene --color " + base + "_rgb.tiff --depth " + base + "_depth.tiff --intrinsics " +
                                         base + ".xml --out " + dir + "/scene.json --overlay " + dir + "/overlay.png");
  ASSERT_EQ(run.code, 0) << run.err;
  const v1::Scene scene = LoadScene(dir + "/scene.json");
  ExpectConsistent(scene);
  EXPECT_EQ(scene.markers_size(), 0);
  EXPECT_FALSE(scene.has_grasp());

  const cv::Mat depth = LoadDepth(base + "_depth.tiff");
  const Intrinsics K = LoadIntrinsics(base + ".xml");
  const WindowFit floor = FitWindow(depth, K, cv::Rect(100, 400, 400, 60));
  const WindowFit lid = FitWindow(depth, K, cv::Rect(160, 180, 190, 100));
  const int floor_plane = PlaneOf(scene, floor);
  const int lid_plane = PlaneOf(scene, lid);
  ASSERT_GE(floor_plane, 0) << "no plane in the JSON holds the floor's points";
  ASSERT_GE(lid_plane, 0) << "no plane in the JSON holds the lid's points";
  EXPECT_NE(floor_plane, lid_plane);
  EXPECT_GT(scene.planes(floor_plane).inliers(), scene.planes(lid_plane).inliers());  // the carpet fills the view

  const Eigen::Vector3d hinge_dir = floor.plane.head<3>().cross(lid.plane.head<3>()).normalized();
  Eigen::Matrix<double, 2, 3> A;
  A.row(0) = floor.plane.head<3>().transpose();
  A.row(1) = lid.plane.head<3>().transpose();
  const Eigen::Vector3d hinge_point =
      A.transpose() * (A * A.transpose()).inverse() * Eigen::Vector2d(-floor.plane[3], -lid.plane[3]);
  int hinges = 0;
  for (const auto& axis : scene.axes()) {
    if (axis.type() != v1::REVOLUTE || scene.rectangles(axis.rectangle()).plane() != lid_plane) continue;
    const double angle = std::acos(std::min(1.0, std::abs(Vec(axis.direction()).dot(hinge_dir))));
    const Eigen::Vector3d r = Vec(axis.point()) - hinge_point;
    if (angle < 10.0 * M_PI / 180.0 && (r - r.dot(hinge_dir) * hinge_dir).norm() < 0.05) ++hinges;
  }
  EXPECT_EQ(hinges, 1);
  const cv::Mat overlay = cv::imread(dir + "/overlay.png", cv::IMREAD_COLOR);
  EXPECT_EQ(overlay.size(), cv::Size(640, 480));
}

}  // namespace
}  // namespace gkplan::perception
