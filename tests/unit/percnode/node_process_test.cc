// SPDX-License-Identifier: Apache-2.0
// `gkplan-perception node` as a real process on Cyclone DDS (loopback): this
// test renders SimWorld frames, publishes them on the camera topics with real
// writers and reads the node's observations and candidate sets.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/image.h"
#include "robot_bridge/dds/topics.h"
#include "robot_bridge/simworld/world.h"
#include "tests/unit/client/run_process.h"
#include "tests/unit/percnode/truth.h"
#include "tests/unit/robot_bridge/dds_test_support.h"

namespace gkplan::perception {
namespace {

using gkplan::testing::DdsTest;
using gkplan::testing::FindVertex;
using gkplan::testing::kPatience;
using gkplan::testing::ObservationMatches;
using gkplan::testing::ProcessResult;
using gkplan::testing::ProposesTruth;
using gkplan::testing::ReadFile;
using gkplan::testing::TestDomainId;
using gkplan::testing::VerticesAt;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

/// A program started in the background (by default `gkplan-perception node
/// args...`), its output in `dir`, killed if the test ends before it does.
class NodeProcess : public gkplan::testing::BackgroundProcess {
 public:
  NodeProcess(const std::vector<std::string>& args, const std::string& dir)
      : NodeProcess(GKPLAN_PERCEPTION_BIN, [&] {
          std::vector<std::string> a{"node"};
          a.insert(a.end(), args.begin(), args.end());
          return a;
        }(), dir) {}
  NodeProcess(const std::string& program, const std::vector<std::string>& args, const std::string& dir)
      : BackgroundProcess(program, args, dir) {}
  /// Waits (at most kPatience) until stderr contains `text`.
  ::testing::AssertionResult Logs(const std::string& text) const {
    const auto deadline = Clock::now() + kPatience;
    while (err().find(text) == std::string::npos) {
      if (Clock::now() > deadline) return ::testing::AssertionFailure() << "no \"" << text << "\" in:\n" << err();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return ::testing::AssertionSuccess();
  }
};

std::string List(const Eigen::Vector3d& v) {
  return std::to_string(v.x()) + "," + std::to_string(v.y()) + "," + std::to_string(v.z());
}

std::string PoseFlag(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.9f,%.9f,%.9f,%.12f,%.12f,%.12f,%.12f", X.translation().x(), X.translation().y(),
                X.translation().z(), q.w(), q.x(), q.y(), q.z());
  return buf;
}

dds::Time StampOf(int k) { return dds::Time{100 + k, 0}; }

class NodeProcessTest : public DdsTest {
 protected:
  void SetUp() override {
    DdsTest::SetUp();
    dir_ = ::testing::TempDir() + "gkplan-percnode-" + std::to_string(getpid()) + "-" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir_);
    participant_.emplace(Options());
    color_.emplace(*participant_);
    depth_.emplace(*participant_);
    info_.emplace(*participant_);
    pose_.emplace(*participant_);
    observations_.emplace(*participant_);
    candidates_.emplace(*participant_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::vector<std::string> Args(const WorldSpec& world, std::vector<std::string> extra) const {
    std::vector<std::string> args{"--domain", std::to_string(TestDomainId()), "--grasp",
                                  List(FindVertex(world.vertices, world.grasp_vertex)->pose.translation()),
                                  "--displacement", std::to_string(world.goal.displacement)};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  /// The node's readers and writers matched with this test's.
  ::testing::AssertionResult Connected() {
    if (!color_->WaitForReaders(1, kPatience) || !depth_->WaitForReaders(1, kPatience) ||
        !info_->WaitForReaders(1, kPatience) || !observations_->WaitForWriters(1, kPatience) ||
        !candidates_->WaitForWriters(1, kPatience)) {
      return ::testing::AssertionFailure() << "the node's readers and writers did not match";
    }
    return ::testing::AssertionSuccess();
  }
  void Publish(const simworld::RgbdFrame& f, const dds::Time& stamp, bool with_pose,
               const std::string& color_encoding = "bgr8", const cv::Mat* depth = nullptr) {
    const dds::Header h{stamp, "camera_optical"};
    info_->Write(dds::CameraInfoFromIntrinsics(f.K, h));
    if (with_pose) pose_->Write({{stamp, "base"}, dds::Pose::FromIsometry(f.X_WC)});
    if (color_encoding == "bgr8") {
      color_->Write(dds::ImageFromMat(f.color, "bgr8", h));
    } else {
      dds::Image raw = dds::ImageFromMat(f.depth, "16UC1", h);  // 2 bytes a pixel
      raw.encoding = color_encoding;
      color_->Write(raw);
    }
    depth_->Write(dds::ImageFromMat(depth ? *depth : f.depth, "16UC1", h));
  }
  /// Calls `publish` (again every half second: best-effort) until the node logs `text`.
  template <class F>
  ::testing::AssertionResult PublishUntilLogged(const NodeProcess& node, F&& publish, const std::string& text) {
    const auto deadline = Clock::now() + kPatience;
    while (Clock::now() < deadline) {
      publish();
      const auto resend = Clock::now() + std::chrono::milliseconds(500);
      while (Clock::now() < resend) {
        if (node.err().find(text) != std::string::npos) return ::testing::AssertionSuccess();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    return ::testing::AssertionFailure() << "no \"" << text << "\" in:\n" << node.err();
  }
  /// Publishes frame `f` with `stamp` (again every second: best-effort) until
  /// the node's observation of it arrives.
  std::optional<dds::Observation> Feed(const simworld::RgbdFrame& f, const dds::Time& stamp, bool with_pose) {
    const auto deadline = Clock::now() + kPatience;
    while (Clock::now() < deadline) {
      Publish(f, stamp, with_pose);
      const auto resend = Clock::now() + std::chrono::seconds(1);
      while (Clock::now() < resend) {
        if (auto obs = observations_->Take(std::chrono::milliseconds(50))) {
          if (obs->header.stamp == stamp) return obs;
        }
      }
    }
    ADD_FAILURE() << "no observation of frame " << stamp.sec;
    return std::nullopt;
  }

  std::string dir_;
  std::optional<dds::Participant> participant_;
  std::optional<dds::Writer<dds::ColorImageTopic>> color_;
  std::optional<dds::Writer<dds::DepthImageTopic>> depth_;
  std::optional<dds::Writer<dds::CameraInfoTopic>> info_;
  std::optional<dds::Writer<dds::CameraPoseTopic>> pose_;
  std::optional<dds::Reader<dds::ObservationTopic>> observations_;
  std::optional<dds::Reader<dds::CandidatesTopic>> candidates_;
};

// simworld frames -> node -> observations every frame, one candidate set
// after 3 stable frames; a late joiner gets it; pulling the door open moves
// the observed markers with the truth and publishes no new set.
TEST_F(NodeProcessTest, CabinetFramesGiveObservationsAndOneLatchedCandidateSet) {
  const WorldSpec world = MakeWorld(MakeScenario("cabinet", 1));
  simworld::SimWorld sim(world);
  NodeProcess node(Args(world, {"--stable-frames", "3"}), dir_);
  ASSERT_TRUE(node.Logs("node ready"));
  ASSERT_TRUE(Connected());

  int k = 0;
  std::optional<dds::CandidateSet> set;
  for (; k < 6; ++k) {
    const simworld::RgbdFrame frame = sim.Render(static_cast<std::uint64_t>(k));
    const auto obs = Feed(frame, StampOf(k), /*with_pose=*/true);
    ASSERT_TRUE(obs.has_value());
    EXPECT_EQ(obs->header.frame_id, "base");
    EXPECT_TRUE(ObservationMatches(*obs, world, VerticesAt(world, sim.vertex_ids(), sim.true_state()), frame));
    if (k == 2) {
      set = candidates_->Take(kPatience);  // written right after the third frame's observation
      ASSERT_TRUE(set.has_value()) << node.err();
    }
  }
  ASSERT_TRUE(set.has_value());
  EXPECT_EQ(set->seq, 1u);
  EXPECT_EQ(set->header.stamp, StampOf(2));
  const Problem problem = convert::FromProto(dds::UnpackProblem(*set));
  EXPECT_EQ(ProposesTruth(world, problem), std::optional<bool>(true));
  EXPECT_EQ(problem.goal.vertex, "grasp");
  EXPECT_DOUBLE_EQ(problem.goal.displacement, world.goal.displacement);

  // Pull the handle toward the camera: the door swings, the markers move.
  for (std::uint64_t i = 1; i <= 2; ++i) sim.Execute({i, Eigen::Vector3d(1, 0, 0), 0.05});
  double moved = 0.0;  // [m] the farthest a marker got from its pose in the set
  for (int j = 0; j < 3; ++j, ++k) {
    const simworld::RgbdFrame frame = sim.Render(static_cast<std::uint64_t>(k));
    const auto obs = Feed(frame, StampOf(k), true);
    ASSERT_TRUE(obs.has_value());
    EXPECT_TRUE(ObservationMatches(*obs, world, VerticesAt(world, sim.vertex_ids(), sim.true_state()), frame));
    for (const dds::MarkerObservation& m : obs->markers) {
      const Vertex* v = FindVertex(problem.vertices, m.vertex_id);
      if (m.visible && v) moved = std::max(moved, (m.pose.position - v->pose.translation()).norm());
    }
  }
  EXPECT_GT(moved, 0.03) << "the door did not visibly move";
  // Nothing after the first set (a set due at frame k−1 was written before frame k's observation).
  EXPECT_EQ(candidates_->Take(std::chrono::milliseconds(500)), std::nullopt);
  EXPECT_THAT(node.err(), HasSubstr("published candidate set 1 "));
  EXPECT_THAT(node.err(), ::testing::Not(HasSubstr("published candidate set 2 ")));

  // A reader that joins now still gets the set (transient-local), and only it.
  dds::Reader<dds::CandidatesTopic> late(*participant_);
  const auto again = late.Take(kPatience);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(*again, *set);
  EXPECT_EQ(late.Take(std::chrono::milliseconds(200)), std::nullopt);
}

// Frames the node cannot use are logged and skipped; the next good one is processed.
TEST_F(NodeProcessTest, MalformedFramesAreSkippedWithALogLine) {
  const WorldSpec world = MakeWorld(MakeScenario("fridge", 2));
  const simworld::SimWorld sim(world);
  const simworld::RgbdFrame frame = sim.Render(0);
  NodeProcess node(Args(world, {"--camera-pose", PoseFlag(frame.X_WC)}), dir_);
  ASSERT_TRUE(node.Logs("node ready"));
  ASSERT_TRUE(Connected());

  // Before any camera info: nothing to project with.
  const dds::Header h0{StampOf(0), "camera_optical"};
  ASSERT_TRUE(PublishUntilLogged(
      node,
      [&] {
        color_->Write(dds::ImageFromMat(frame.color, "bgr8", h0));
        depth_->Write(dds::ImageFromMat(frame.depth, "16UC1", h0));
      },
      "frame 100.000000000 skipped: no camera_info yet"));
  // Depth of another size than colour.
  const cv::Mat small = frame.depth(cv::Rect(0, 0, 320, 240)).clone();
  ASSERT_TRUE(PublishUntilLogged(node, [&] { Publish(frame, StampOf(1), false, "bgr8", &small); },
                                 "frame 101.000000000 skipped: depth: size 320x240 differs from color 640x480"));
  // A colour topic sample in a depth encoding.
  ASSERT_TRUE(PublishUntilLogged(node, [&] { Publish(frame, StampOf(2), false, "16UC1"); },
                                 "frame 102.000000000 skipped: color.encoding: \"16UC1\""));
  // An encoding nobody knows: the DDS reader drops it (gkplan-dds warning).
  ASSERT_TRUE(PublishUntilLogged(node, [&] { Publish(frame, StampOf(3), false, "yuv422"); }, "yuv422"));
  const auto obs = Feed(frame, StampOf(4), false);
  ASSERT_TRUE(obs.has_value());
  EXPECT_TRUE(ObservationMatches(*obs, world, world.vertices, frame));
  EXPECT_FALSE(obs->markers.empty());
  // None of the bad frames produced an observation.
  while (auto other = observations_->Take(std::chrono::milliseconds(100))) EXPECT_EQ(other->header.stamp, StampOf(4));
}

// SIGTERM: exit 0, promptly.
TEST_F(NodeProcessTest, SigtermStopsTheNodeWithExitZero) {
  const WorldSpec world = MakeWorld(MakeScenario("drawer", 1));
  NodeProcess node(Args(world, {}), dir_);
  ASSERT_TRUE(node.Logs("node ready"));
  ASSERT_TRUE(Connected());
  double seconds = 0.0;
  const ProcessResult run = node.Stop(SIGTERM, kPatience, &seconds);
  EXPECT_TRUE(run.exited);
  EXPECT_EQ(run.code, 0) << run.err;
  EXPECT_LT(seconds, 2.0) << "the brief's bound on shutdown";
  EXPECT_THAT(run.err, HasSubstr("node stopped"));
}

// The real gkplan-simworld feeds the real node: frames, camera info and the
// camera pose all from the simulated world's process.
TEST_F(NodeProcessTest, TheSimworldNodeFeedsThePerceptionNode) {
  const WorldSpec world = MakeWorld(MakeScenario("cabinet", 3));
  std::filesystem::create_directories(dir_ + "/sim");
  NodeProcess sim(GKPLAN_SIMWORLD_BIN,
                  {"--scenario", "cabinet", "--seed", "3", "--rate", "5", "--domain", std::to_string(TestDomainId()),
                   "--dds-config", GKPLAN_DDS_LOOPBACK_CONFIG},
                  dir_ + "/sim");
  NodeProcess node(Args(world, {"--dds-config", GKPLAN_DDS_LOOPBACK_CONFIG}), dir_);
  ASSERT_TRUE(node.Logs("node ready"));
  ASSERT_TRUE(observations_->WaitForWriters(1, kPatience));

  const auto set = candidates_->Take(kPatience);
  ASSERT_TRUE(set.has_value()) << node.err() << sim.err();
  EXPECT_EQ(set->seq, 1u);
  EXPECT_EQ(set->header.frame_id, "base");
  const Problem problem = convert::FromProto(dds::UnpackProblem(*set));
  EXPECT_EQ(ProposesTruth(world, problem), std::optional<bool>(true));

  // Observations of the still cabinet match its truth (any frame of it tells what is in view).
  const simworld::SimWorld local(world);
  const auto deadline = Clock::now() + kPatience;
  std::optional<dds::Observation> obs;
  while (!obs && Clock::now() < deadline) obs = observations_->Take(std::chrono::milliseconds(100));
  ASSERT_TRUE(obs.has_value());
  EXPECT_EQ(obs->header.frame_id, "base");
  EXPECT_TRUE(ObservationMatches(*obs, world, world.vertices, local.Render(0)));

  EXPECT_EQ(node.Stop(SIGTERM, kPatience).code, 0);
  EXPECT_EQ(sim.Stop(SIGTERM, kPatience).code, 0);
}

TEST_F(NodeProcessTest, BadFlagsExitTwoNamingTheFlag) {
  const ProcessResult run =
      gkplan::testing::RunProcess(GKPLAN_PERCEPTION_BIN, {"node", "--grasp", "1,2", "--domain", "5"}, dir_);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("--grasp: \"1,2\" has 2 numbers, expected 3"));
}

}  // namespace
}  // namespace gkplan::perception
