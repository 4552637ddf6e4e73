// SPDX-License-Identifier: Apache-2.0
// NodeTracker in-process on SimWorld frames of every bundled scenario: the
// frames go through the DDS messages (ImageFromMat, CameraInfoFromIntrinsics,
// DecodeFrame) exactly as the node receives them, without a transport.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

#include "core/scenarios/scenarios.h"
#include "perception/node.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/image.h"
#include "robot_bridge/simworld/world.h"
#include "tests/unit/percnode/truth.h"

namespace gkplan::perception {
namespace {

using gkplan::testing::FindVertex;
using gkplan::testing::ObservationMatches;
using gkplan::testing::ProposesTruth;
using gkplan::testing::VerticesAt;

constexpr int kSeeds = 10;
constexpr int kStableFrames = 3;

NodeFrame Receive(const simworld::RgbdFrame& f, std::int64_t stamp_ns) {
  const dds::Header h{dds::Time::FromNanoseconds(stamp_ns), "camera_optical"};
  return DecodeFrame(dds::ImageFromMat(f.color, "bgr8", h), dds::ImageFromMat(f.depth, "16UC1", h),
                     dds::CameraInfoFromIntrinsics(f.K, h), f.X_WC, "base");
}

NodeOptions OptionsFor(const WorldSpec& world) {
  NodeOptions o;
  o.stable_frames = kStableFrames;
  o.grasp_W = FindVertex(world.vertices, world.grasp_vertex)->pose.translation();
  o.pipeline.displacement = world.goal.displacement;
  return o;
}

struct Tally {
  int articulated = 0, proposed = 0, locked = 0;
};

// One world: the observations of every frame match the truth, the candidate
// set comes with the kStableFrames-th frame and only then, and it proposes
// the true joint.
void CheckWorld(const std::string& name, int seed, Tally& tally) {
      SCOPED_TRACE(name + " seed " + std::to_string(seed));
      const WorldSpec world = MakeWorld(MakeScenario(name, static_cast<std::uint64_t>(seed)));
      const simworld::SimWorld sim(world);
      const std::vector<Vertex> now = VerticesAt(world, sim.vertex_ids(), sim.true_state());
      NodeTracker tracker(OptionsFor(world));
      std::optional<Problem> problem;
      for (int k = 0; k < kStableFrames + 1; ++k) {
        const simworld::RgbdFrame frame = sim.Render(static_cast<std::uint64_t>(k));
        const NodeOutput out = tracker.Process(Receive(frame, 1'000'000'000LL * (k + 1)));
        EXPECT_EQ(out.observation.header.stamp, dds::Time::FromNanoseconds(1'000'000'000LL * (k + 1)));
        EXPECT_EQ(out.observation.header.frame_id, "base");
        const ::testing::AssertionResult match = ObservationMatches(out.observation, world, now, frame);
        EXPECT_TRUE(match) << "frame " << k;
        if (const char* dump = std::getenv("GKPLAN_PERCNODE_DUMP"); dump && !match && k == 0) {
          cv::imwrite(std::string(dump) + "/" + name + std::to_string(seed) + ".png", frame.color);
        }
        if (!match) std::printf("FINDING %s seed %d frame %d: %s\n", name.c_str(), seed, k, match.message());
        for (const std::string& w : out.warnings) std::printf("%s seed %d: %s\n", name.c_str(), seed, w.c_str());
        if (k + 1 == kStableFrames) {
          ASSERT_TRUE(out.candidates.has_value()) << "no candidate set after " << kStableFrames << " stable frames";
          EXPECT_EQ(out.candidates->seq, 1u);
          EXPECT_EQ(out.candidates->header.frame_id, "base");
          EXPECT_EQ(dds::Validate(*out.candidates), std::nullopt);
          problem = convert::FromProto(dds::UnpackProblem(*out.candidates));
        } else {
          EXPECT_FALSE(out.candidates.has_value()) << "a candidate set at frame " << k;
        }
      }
      ASSERT_TRUE(problem.has_value());
      // Uniform prior; the goal on the grasp vertex, as `problem` writes it.
      for (double b : problem->belief) EXPECT_DOUBLE_EQ(b, 1.0 / static_cast<double>(problem->candidates.size()));
      EXPECT_EQ(problem->goal.vertex, "grasp");
      EXPECT_DOUBLE_EQ(problem->goal.displacement, world.goal.displacement);
      const Vertex* grasp = FindVertex(problem->vertices, "grasp");
      ASSERT_NE(grasp, nullptr);
      EXPECT_LT((grasp->pose.translation() - FindVertex(world.vertices, world.grasp_vertex)->pose.translation()).norm(),
                1e-9);

      const std::optional<bool> truth = ProposesTruth(world, *problem);
      if (!truth) {
        ++tally.locked;  // a locked truth: perception proposes axes only (docs/perception.md "node")
        return;
      }
      ++tally.articulated;
      tally.proposed += *truth ? 1 : 0;
      EXPECT_TRUE(*truth) << "the true joint is not among the " << problem->candidates.size() << " candidates";
}

TEST(NodeTracker, EveryScenarioAndSeedMatchesTheTruth) {
  Tally tally;
  for (const std::string& name : ScenarioNames()) {
    for (int seed = 1; seed <= kSeeds; ++seed) CheckWorld(name, seed, tally);
  }
  std::printf("true joint proposed in %d of %d articulated worlds; %d locked worlds (no joint to propose)\n",
              tally.proposed, tally.articulated, tally.locked);
}

}  // namespace
}  // namespace gkplan::perception
