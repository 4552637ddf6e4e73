// SPDX-License-Identifier: Apache-2.0
// The real gkplan-perception binary on a synthetic frame written to files:
// --camera-pose expresses the problem in the world frame.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "core/scenarios/scenarios.h"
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
    dir_ = ::testing::TempDir() + "/perception_cli";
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
    base_args_ = "problem --color " + dir_ + "/rgb.png --depth " + dir_ + "/depth.png --intrinsics " + dir_ +
                 "/k.json --grasp " + g.str();
  }

  std::string PoseArg() const {
    const Eigen::Quaterniond q(X_WC_.linear());
    std::ostringstream p;
    p.precision(17);
    p << X_WC_.translation().x() << "," << X_WC_.translation().y() << "," << X_WC_.translation().z() << "," << q.w()
      << "," << q.x() << "," << q.y() << "," << q.z();
    return p.str();
  }

  v1::PlanRequest Load(const std::string& path) const {
    v1::PlanRequest request;
    convert::ParseJson(Slurp(path), &request, path);
    return request;
  }

  Scenario scenario_;
  Eigen::Isometry3d X_WC_ = Eigen::Isometry3d::Identity();
  std::string dir_;
  std::string base_args_;
};

TEST_F(PerceptionCli, CameraPosePutsTheProblemInTheWorldFrame) {
  ASSERT_EQ(Perception(dir_, base_args_ + " --out " + dir_ + "/camera.json").code, 0);
  ASSERT_EQ(Perception(dir_, base_args_ + " --camera-pose " + PoseArg() + " --out " + dir_ + "/world.json").code, 0);
  const v1::PlanRequest in_camera = Load(dir_ + "/camera.json");
  const v1::PlanRequest in_world = Load(dir_ + "/world.json");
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

}  // namespace
}  // namespace gkplan::perception
