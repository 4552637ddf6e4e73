// SPDX-License-Identifier: Apache-2.0
// NodeTracker in-process on SimWorld frames of every bundled scenario: the
// frames go through the DDS messages (ImageFromMat, CameraInfoFromIntrinsics,
// DecodeFrame) exactly as the node receives them, without a transport.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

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

/// What perception cannot do in a few generated worlds, investigated
/// (docs/perception.md "node"): the world, and the start of the first thing
/// that goes wrong there. The test expects exactly these and nothing else: a
/// finding that goes away (or changes) fails it too, so the list stays true.
struct Finding {
  const char* scenario;
  int seed;
  const char* what;
};
constexpr Finding kFindings[] = {
    // A tag on the drawer's bottom rail, just under the pulled-out drawer:
    // orientation off by 5.2° (position 4 mm) in all three frames. Measured
    // (w4-latch): the tag's centre lies on a plane segment and SnapToPlane
    // takes its normal, which is within 0.01° of the truth; the whole error
    // is the in-plane turn about the normal, taken from the four detected
    // corners (libapriltag's own pose gives 5.1° too). So the corners are
    // off (about 2 px over the 25 px edge), not the depth plane; the tag is
    // seen 26° off its normal. Not fixed: the corner estimate lives in
    // perception/markers.cc. The earlier findings are gone: tags keep their
    // white borders apart (core/scenarios/scenarios.cc), and MakeWorld's
    // camera shows a frame tag on the tall doors (core/scenarios/world.h).
    {"drawer", 3, "tag 6: "},
};

const Finding* KnownFinding(const std::string& name, int seed) {
  for (const Finding& f : kFindings) {
    if (name == f.scenario && seed == f.seed) return &f;
  }
  return nullptr;
}

struct Tally {
  int articulated = 0, proposed = 0, locked = 0;
};

/// One world through the tracker: the first thing that went wrong ("" = all
/// well): an observation off the truth, no candidate set with the
/// kStableFrames-th frame, or no candidate with the true joint. Checks that
/// do not depend on the scene (stamps, frames, seq, prior, goal) are
/// expectations of their own.
std::string RunWorld(const std::string& name, int seed, Tally& tally) {
  const WorldSpec world = MakeWorld(MakeScenario(name, static_cast<std::uint64_t>(seed)));
  const simworld::SimWorld sim(world);
  const std::vector<Vertex> now = VerticesAt(world, sim.vertex_ids(), sim.true_state());
  NodeTracker tracker(OptionsFor(world));
  std::string failure;
  std::optional<Problem> problem;
  for (int k = 0; k < kStableFrames + 1; ++k) {
    const simworld::RgbdFrame frame = sim.Render(static_cast<std::uint64_t>(k));
    const std::int64_t stamp = 1'000'000'000LL * (k + 1);
    const NodeOutput out = tracker.Process(Receive(frame, stamp));
    EXPECT_EQ(out.observation.header.stamp, dds::Time::FromNanoseconds(stamp));
    EXPECT_EQ(out.observation.header.frame_id, "base");
    const ::testing::AssertionResult match = ObservationMatches(out.observation, world, now, frame);
    if (!match && failure.empty()) failure = match.message();
    if (k + 1 == kStableFrames) {
      if (!out.candidates) {
        if (failure.empty()) failure = "no candidate set after 3 stable frames";
        for (const std::string& w : out.warnings) failure += " [" + w + "]";
        continue;
      }
      EXPECT_EQ(out.candidates->seq, 1u);
      EXPECT_EQ(out.candidates->header.stamp, dds::Time::FromNanoseconds(stamp));
      EXPECT_EQ(out.candidates->header.frame_id, "base");
      EXPECT_EQ(dds::Validate(*out.candidates), std::nullopt);
      problem = convert::FromProto(dds::UnpackProblem(*out.candidates));
    } else {
      EXPECT_FALSE(out.candidates.has_value()) << "a candidate set at frame " << k;
    }
  }
  if (!problem) return failure;
  // The prior: "locked" (all rigid, last) 0.1, the others uniform; the goal
  // on the grasp vertex at --grasp, as `problem` writes it.
  const std::size_t n = problem->candidates.size();
  EXPECT_EQ(problem->candidates.back().name, "locked");
  for (std::size_t c = 0; c < n; ++c) {
    EXPECT_DOUBLE_EQ(problem->belief[c], c + 1 == n ? 0.1 : 0.9 / static_cast<double>(n - 1));
  }
  EXPECT_EQ(problem->goal.vertex, "grasp");
  EXPECT_EQ(problem->actions.vertex, "grasp");
  EXPECT_DOUBLE_EQ(problem->goal.displacement, world.goal.displacement);
  const Vertex* grasp = FindVertex(problem->vertices, "grasp");
  EXPECT_TRUE(grasp != nullptr &&
              (grasp->pose.translation() - FindVertex(world.vertices, world.grasp_vertex)->pose.translation()).norm() <
                  1e-9);

  const std::optional<bool> truth = ProposesTruth(world, *problem);
  if (!truth) {
    ++tally.locked;  // a locked truth: the "locked" candidate (checked above) is it
    return failure;
  }
  ++tally.articulated;
  tally.proposed += *truth ? 1 : 0;
  if (!*truth && failure.empty()) {
    failure = "the true joint is not among the " + std::to_string(problem->candidates.size()) + " candidates";
  }
  return failure;
}

// Every scenario, 10 seeds: the observations of every frame match the truth
// (every in-view marker within 1 cm and 3°), the candidate set comes with
// the kStableFrames-th frame and only then, and it proposes the true joint —
// except for the investigated findings above.
TEST(NodeTracker, EveryScenarioAndSeedMatchesTheTruth) {
  Tally tally;
  for (const std::string& name : ScenarioNames()) {
    for (int seed = 1; seed <= kSeeds; ++seed) {
      SCOPED_TRACE(name + " seed " + std::to_string(seed));
      const std::string failure = RunWorld(name, seed, tally);
      if (const Finding* known = KnownFinding(name, seed)) {
        EXPECT_EQ(failure.rfind(known->what, 0), 0u) << "known finding \"" << known->what << "\", got \"" << failure
                                                     << "\"";
      } else {
        EXPECT_EQ(failure, "");
      }
    }
  }
  std::printf("true joint proposed in %d of %d articulated worlds with a candidate set; %d locked worlds (the "
              "\"locked\" candidate)\n",
              tally.proposed, tally.articulated, tally.locked);
}

/// `world` without the marker of tag `tag_id` (as if it were covered).
WorldSpec Without(WorldSpec world, int tag_id) {
  world.markers.erase(std::remove_if(world.markers.begin(), world.markers.end(),
                                     [&](const SceneMarker& m) { return m.tag_id == tag_id; }),
                      world.markers.end());
  return world;
}

/// The marker ids (visible) of an observation.
std::vector<int> Seen(const dds::Observation& obs) {
  std::vector<int> ids;
  for (const auto& m : obs.markers) {
    if (m.visible) ids.push_back(m.marker_id);
  }
  return ids;
}

// A marker that shows up while the object stands still gives a new set; one
// that disappears does not, and is reported with visible = false.
TEST(NodeTracker, ANewMarkerOnAStillObjectGivesANewSetALostOneDoesNot) {
  const WorldSpec world = MakeWorld(MakeScenario("cabinet", 1));
  const int frame_tag = world.markers.front().tag_id;  // on the carcass
  const simworld::SimWorld all(world), covered(Without(world, frame_tag));
  NodeTracker tracker(OptionsFor(world));
  std::int64_t t = 0;
  auto next = [&](const simworld::SimWorld& sim) {
    ++t;
    return tracker.Process(Receive(sim.Render(static_cast<std::uint64_t>(t)), t * 1'000'000));
  };
  for (int k = 0; k < kStableFrames - 1; ++k) EXPECT_FALSE(next(covered).candidates);
  const NodeOutput first = next(covered);
  ASSERT_TRUE(first.candidates);
  EXPECT_EQ(first.candidates->seq, 1u);
  EXPECT_EQ(FindVertex(first.problem->vertices, "tag" + std::to_string(frame_tag)), nullptr);

  // The tag uncovered: a new window, and after kStableFrames a second set with it.
  for (int k = 0; k < kStableFrames - 1; ++k) EXPECT_FALSE(next(all).candidates);
  const NodeOutput second = next(all);
  ASSERT_TRUE(second.candidates);
  EXPECT_EQ(second.candidates->seq, 2u);
  EXPECT_NE(FindVertex(second.problem->vertices, "tag" + std::to_string(frame_tag)), nullptr);

  // Covered again: no third set, and the lost tag is still reported, not visible.
  for (int k = 0; k < 2 * kStableFrames; ++k) {
    const NodeOutput out = next(covered);
    EXPECT_FALSE(out.candidates);
    const auto it = std::find_if(out.observation.markers.begin(), out.observation.markers.end(),
                                 [&](const dds::MarkerObservation& m) { return m.marker_id == frame_tag; });
    ASSERT_NE(it, out.observation.markers.end());
    EXPECT_FALSE(it->visible);
  }
  EXPECT_EQ(tracker.candidate_seq(), 2u);
  EXPECT_FALSE(tracker.frozen());
}

// Once the published markers move (the door is being pulled), no new set,
// even when a new marker comes into view.
TEST(NodeTracker, OnceTheObjectMovesTheSetIsFrozen) {
  const WorldSpec world = MakeWorld(MakeScenario("cabinet", 1));
  const int frame_tag = world.markers.front().tag_id;
  const simworld::SimWorld covered(Without(world, frame_tag));
  simworld::SimWorld all(world);
  NodeTracker tracker(OptionsFor(world));
  std::int64_t t = 0;
  auto next = [&](const simworld::SimWorld& sim) {
    ++t;
    return tracker.Process(Receive(sim.Render(static_cast<std::uint64_t>(t)), t * 1'000'000));
  };
  for (int k = 0; k < kStableFrames; ++k) next(covered);
  ASSERT_EQ(tracker.candidate_seq(), 1u);
  // Pull the handle: the door swings open a little, and the covered tag shows.
  for (std::uint64_t i = 1; i <= 2; ++i) all.Execute({i, Eigen::Vector3d(1, 0, 0), 0.05});
  for (int k = 0; k < 3 * kStableFrames; ++k) {
    const NodeOutput out = next(all);
    EXPECT_FALSE(out.candidates);
    const std::vector<int> seen = Seen(out.observation);
    EXPECT_NE(std::find(seen.begin(), seen.end(), frame_tag), seen.end());
    EXPECT_TRUE(ObservationMatches(out.observation, world, VerticesAt(world, all.vertex_ids(), all.true_state()),
                                   all.Render(static_cast<std::uint64_t>(t))));
  }
  EXPECT_TRUE(tracker.frozen());
  EXPECT_EQ(tracker.candidate_seq(), 1u);
}

// A frame that does not fit is an InvalidArgument naming what is wrong, and
// leaves the state alone.
TEST(NodeTracker, UnusableFramesAreRejectedWithoutChangingTheState) {
  const WorldSpec world = MakeWorld(MakeScenario("drawer", 2));
  const simworld::SimWorld sim(world);
  const simworld::RgbdFrame f = sim.Render(0);
  const dds::Header h{dds::Time{5, 0}, "camera_optical"};
  const dds::Image color = dds::ImageFromMat(f.color, "bgr8", h);
  const dds::Image depth = dds::ImageFromMat(f.depth, "16UC1", h);
  const dds::CameraInfo info = dds::CameraInfoFromIntrinsics(f.K, h);
  auto message = [&](const dds::Image& c, const dds::Image& d, const dds::CameraInfo& k) -> std::string {
    try {
      DecodeFrame(c, d, k, f.X_WC, "base");
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(color, dds::ImageFromMat(f.depth(cv::Rect(0, 0, 320, 240)).clone(), "16UC1", h), info),
            "depth: size 320x240 differs from color 640x480, expected a registered frame of the same size");
  EXPECT_EQ(message(depth, depth, info),
            "color.encoding: \"16UC1\": expected a colour encoding (bgr8, rgb8, bgra8, rgba8, mono8)");
  dds::Image later = depth;
  later.header.stamp = dds::Time{6, 0};
  EXPECT_EQ(message(color, later, info), "depth.header.stamp: 6.000000000: expected the colour image's 5.000000000");
  dds::CameraInfo uncalibrated = info;
  uncalibrated.k[0] = 0.0;
  EXPECT_EQ(message(color, depth, uncalibrated), "camera_info.k[0]: 0: expected fx > 0 (an uncalibrated camera)");

  NodeTracker tracker(OptionsFor(world));
  NodeFrame bad = DecodeFrame(color, depth, info, f.X_WC, "base");
  bad.depth = bad.depth(cv::Rect(0, 0, 320, 240)).clone();
  EXPECT_THROW(tracker.Process(bad), InvalidArgument);
  EXPECT_EQ(tracker.candidate_seq(), 0u);
  // The state is untouched: the first good frame starts the window at 1.
  EXPECT_EQ(tracker.Process(DecodeFrame(color, depth, info, f.X_WC, "base")).stable_count, 1);
}

TEST(NodeTracker, BadOptionsNameTheOption) {
  NodeOptions o;
  o.stable_frames = 0;
  try {
    NodeTracker tracker(o);
    ADD_FAILURE() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "stable_frames: 0: expected at least 1");
  }
  o = NodeOptions{};
  o.stable_position = -1;
  EXPECT_THROW(NodeTracker{o}, InvalidArgument);
}

}  // namespace
}  // namespace gkplan::perception

