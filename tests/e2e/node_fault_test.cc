// SPDX-License-Identifier: Apache-2.0
// Robot-side faults with the real robot nodes (docs/reliability.md):
// gkplan-server, gkplan-simworld, gkplan-perception node and gkplan-bridge
// as processes over Cyclone DDS on loopback, as `gkplan episode` starts
// them, with the perception node killed and restarted mid-episode, and with
// broken camera frames published among the camera's. The episode succeeds or
// stops with a reason; it never hangs, and no bad frame stops the node.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/scenarios/world.h"
#include "proto/convert/world.h"
#include "robot_bridge/dds/image.h"
#include "robot_bridge/dds/participant.h"
#include "robot_bridge/dds/topics.h"
#include "tests/e2e/fault_stack.h"
#include "tests/e2e/process.h"

namespace gkplan::e2e {
namespace {

using ::testing::AnyOf;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

/// "%.9g" of `v` (the flags of a node's command line).
std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

/// The robot side of `gkplan episode` as real processes: gkplan-simworld on
/// `world` and the gkplan-perception node, started with the arguments
/// `gkplan episode` gives them, their output in `dir`. The perception node can
/// be killed and started again.
class RobotNodes {
 public:
  RobotNodes(const WorldSpec& world, std::uint32_t domain, const std::string& dir) : dir_(dir) {
    const std::string world_file = dir + "/world.json";
    WriteText(world_file, convert::ToJson(convert::WorldToProto(world)));
    const std::string d = std::to_string(domain);
    simworld_ = std::make_unique<Process>(
        std::vector<std::string>{std::string(GKPLAN_BIN_DIR) + "/gkplan-simworld", "--world", world_file, "--domain",
                                 d, "--dds-config", kConfig},
        dir + "/simworld.out", dir + "/simworld.err");
    const auto grasp = std::find_if(world.vertices.begin(), world.vertices.end(),
                                    [&](const Vertex& v) { return v.id == world.grasp_vertex; });
    if (grasp == world.vertices.end()) throw std::runtime_error("world without its grasp vertex");
    const Eigen::Vector3d g = grasp->pose.translation();
    const double displacement = world.goal.kind == Goal::Kind::kTarget
                                    ? (world.goal.target.translation() - g).norm()
                                    : world.goal.displacement;
    perception_argv_ = {std::string(GKPLAN_BIN_DIR) + "/gkplan-perception", "node", "--grasp",
                        Num(g.x()) + "," + Num(g.y()) + "," + Num(g.z()), "--displacement", Num(displacement),
                        "--tag-size", Num(world.markers.empty() ? 0.05 : world.markers.front().size), "--domain", d,
                        "--dds-config", kConfig};
    StartPerception();
  }

  /// Starts a perception node (again); its stderr in dir/perceptionN.err.
  /// @returns whether it said "node ready" within 60 s.
  bool StartPerception() {
    const std::string stem = dir_ + "/perception" + std::to_string(perception_logs_.size());
    perception_logs_.push_back(stem + ".err");
    perception_ = std::make_unique<Process>(perception_argv_, stem + ".out", stem + ".err");
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (perception_->err().find("node ready") == std::string::npos) {
      if (std::chrono::steady_clock::now() > deadline || perception_->Wait(0ms)) return false;
      std::this_thread::sleep_for(20ms);
    }
    return true;
  }
  Process& perception() { return *perception_; }
  /// The current perception node's stderr.
  std::string perception_log() const { return perception_->err(); }
  /// gkplan-simworld's stderr.
  std::string simworld_log() const { return simworld_->err(); }

 private:
  std::string dir_;
  std::unique_ptr<Process> simworld_;
  std::vector<std::string> perception_argv_;
  std::vector<std::string> perception_logs_;
  std::unique_ptr<Process> perception_;
};

/// Waits (at most `timeout`) until `process`'s stderr holds `text`, or it exited.
bool ErrHolds(Process& process, const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (process.err().find(text) == std::string::npos) {
    if (std::chrono::steady_clock::now() > deadline || process.Wait(0ms)) return false;
    std::this_thread::sleep_for(50ms);
  }
  return true;
}

// The perception node SIGKILLed after the second step and started again a
// second later: the new node re-detects the markers and publishes
// observations again (the bridge waits for one up to its observation
// timeout, 10 s); the episode finishes, or stops with a reason; never hangs.
TEST(NodeFaultTest, PerceptionNodeKilledAndRestartedMidEpisodeTheEpisodeFinishesOrStopsWithAReason) {
  ScratchDir dir;
  Server server(dir.path());
  const std::uint32_t domain = FreshDomain();
  RobotNodes nodes(MakeWorld(MakeScenario("cabinet", 3)), domain, dir.path());
  ASSERT_TRUE(ErrHolds(nodes.perception(), "node ready", 60s)) << nodes.perception_log();
  Process bridge(BridgeArgv(domain, server.address, dir.path() + "/r"), dir.path() + "/bridge.out",
                 dir.path() + "/bridge.err");
  ASSERT_TRUE(ErrHolds(bridge, "executing: step 2:", 300s)) << bridge.err() << nodes.perception_log();
  nodes.perception().Kill();
  std::this_thread::sleep_for(1s);
  ASSERT_TRUE(nodes.StartPerception()) << nodes.perception_log();
  const auto code = bridge.Wait(300s);
  ASSERT_TRUE(code.has_value()) << "the bridge hung after the perception node restarted:\n" << bridge.err();
  ASSERT_THAT(*code, AnyOf(0, 3)) << bridge.err();
  const v1::Episode episode = ReadEpisode(dir.path() + "/r");
  EXPECT_FALSE(episode.stop().empty());
  if (*code == 0) {
    EXPECT_TRUE(episode.success()) << bridge.err();
    EXPECT_GT(episode.steps_size(), 2) << "no step after the restart";
  } else {
    // The new node was not seeing the markers yet when the bridge's
    // observation timeout ran out: the reason names what was missing.
    EXPECT_EQ(episode.stop(), "WORLD_ERROR") << bridge.err();
    EXPECT_THAT(bridge.err(), HasSubstr("no rt/gkplan/observation stamped after the ee_state"));
  }
  EXPECT_FALSE(nodes.perception().Wait(0ms).has_value()) << "the restarted node exited:\n" << nodes.perception_log();
  EXPECT_THAT(nodes.perception_log(), HasSubstr("published candidate set")) << "the restarted node saw no markers";
  std::printf("perception restart: killed after step 2; exit %d, stop %s, %d steps\n", *code, episode.stop().c_str(),
              episode.steps_size());
}

/// A broken camera frame of kind `k` (mod 4), stamped now: a truncated colour
/// image, a depth image of another size, a colour topic sample in a depth
/// encoding, a depth image that is NaN everywhere. Each is published as the
/// colour and depth halves of one frame.
void PublishBadFrame(int k, int width, int height, dds::Writer<dds::ColorImageTopic>& color,
                     dds::Writer<dds::DepthImageTopic>& depth) {
  const dds::Header h{dds::Time::Now(), "camera_optical"};
  const cv::Mat bgr(height, width, CV_8UC3, cv::Scalar(40, 80, 120));
  const cv::Mat mm(height, width, CV_16UC1, cv::Scalar(1500));
  dds::Image c = dds::ImageFromMat(bgr, "bgr8", h);
  dds::Image d = dds::ImageFromMat(mm, "16UC1", h);
  switch (k % 4) {
    case 0:  // truncated: half the bytes
      c.data.resize(c.data.size() / 2);
      break;
    case 1:  // depth of another size
      d = dds::ImageFromMat(mm(cv::Rect(0, 0, width / 2, height / 2)).clone(), "16UC1", h);
      break;
    case 2:  // a colour sample in a depth encoding
      c = dds::ImageFromMat(mm, "16UC1", h);
      break;
    default:  // NaN depth
      d = dds::ImageFromMat(cv::Mat(height, width, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN())),
                            "32FC1", h);
      break;
  }
  color.Write(c);
  depth.Write(d);
}

// Broken frames among the camera's, five a second while the episode runs:
// the perception node reports each kind (the DDS reader's warning for the
// truncated one, a "skipped" line naming the field for the others), never
// stops, and the cabinet still opens or the episode stops with a reason.
TEST(NodeFaultTest, BadCameraFramesOnDdsAreReportedAndNeverStopThePerceptionNode) {
  ScratchDir dir;
  Server server(dir.path());
  const std::uint32_t domain = FreshDomain();
  const WorldSpec world = MakeWorld(MakeScenario("cabinet", 3));
  RobotNodes nodes(world, domain, dir.path());
  ASSERT_TRUE(ErrHolds(nodes.perception(), "node ready", 60s)) << nodes.perception_log();
  dds::Participant participant({domain, kConfig});
  dds::Writer<dds::ColorImageTopic> color(participant);
  dds::Writer<dds::DepthImageTopic> depth(participant);
  ASSERT_TRUE(color.WaitForReaders(1, 60s) && depth.WaitForReaders(1, 60s));
  const std::vector<std::string> reports = {
      "dropped a sample: data: ",                                 // truncated
      "skipped: depth: size ",                                    // another size
      "skipped: color.encoding: \"16UC1\"",                       // depth encoding on the colour topic
      "skipped: depth.data: no finite depth in any of the",       // NaN everywhere
  };
  std::atomic<bool> stop{false};
  std::atomic<int> sent{0};
  std::thread injector([&] {
    for (int k = 0; !stop.load(); ++k) {
      PublishBadFrame(k, world.camera.width, world.camera.height, color, depth);
      ++sent;
      std::this_thread::sleep_for(200ms);
    }
  });
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address, dir.path() + "/r"), dir.path(), 300s);
  // Until every kind was reported at least once (pairing with the camera's
  // own frames loses some of them: the node keeps the newest half).
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  auto all_reported = [&] {
    const std::string log = nodes.perception_log();
    return std::all_of(reports.begin(), reports.end(),
                       [&](const std::string& r) { return log.find(r) != std::string::npos; });
  };
  while (!all_reported() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(100ms);
  stop = true;
  injector.join();
  const std::string log = nodes.perception_log();
  for (const std::string& r : reports) EXPECT_THAT(log, HasSubstr(r));
  EXPECT_FALSE(nodes.perception().Wait(0ms).has_value()) << "the perception node exited:\n" << log;
  ASSERT_THAT(run.code, AnyOf(0, 3)) << run.err;
  const v1::Episode episode = ReadEpisode(dir.path() + "/r");
  EXPECT_FALSE(episode.stop().empty());
  if (run.code == 0) {
    EXPECT_TRUE(episode.success()) << run.err;
  }
  std::printf("bad frames: %d sent; exit %d, stop %s after %d steps\n", sent.load(), run.code,
              episode.stop().c_str(), episode.steps_size());
}

}  // namespace
}  // namespace gkplan::e2e
