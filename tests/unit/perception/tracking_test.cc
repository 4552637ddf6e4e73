// SPDX-License-Identifier: Apache-2.0
// MarkerTracker: tag detection in regions of interest between whole-frame
// searches, on synthetic sequences of the bundled scenes (a camera drifting a
// few millimetres per frame, as a robot's head camera does while it waits).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "core/scenarios/scenarios.h"
#include "perception/markers.h"
#include "robot_bridge/simworld/camera.h"

namespace gkplan::perception {
namespace {

constexpr int kFrames = 12;
constexpr double kDrift = 0.004;  // [m] camera motion per frame, sideways and up

/// Where the camera looks: the moving panel of the scene, from 1.2 m in
/// front and a little to the side.
Eigen::Isometry3d CameraAt(const Scenario& s, int frame) {
  Eigen::Vector3d target(0.0, 0.0, 0.75);
  for (const SceneBox& b : s.boxes) {
    if (b.name == "door" || b.name == "drawer-front") target = b.X_WB.translation();
  }
  const Eigen::Vector3d eye = target + Eigen::Vector3d(1.2, 0.25 + kDrift * frame, 0.2 + 0.5 * kDrift * frame);
  return simworld::LookAt(eye, target);
}

void ExpectSameDetections(const std::vector<MarkerDetection>& tracked, const std::vector<MarkerDetection>& full,
                          int frame) {
  ASSERT_EQ(tracked.size(), full.size()) << "frame " << frame;
  for (std::size_t i = 0; i < full.size(); ++i) {
    EXPECT_EQ(tracked[i].id, full[i].id) << "frame " << frame;
    EXPECT_EQ(tracked[i].hamming, full[i].hamming) << "frame " << frame;
    // Equal up to libapriltag's float rounding, which the region's offset
    // changes (seen: 2e-5 px, 3e-8 m, 1e-6 in the rotation).
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((tracked[i].corners[k] - full[i].corners[k]).norm(), 1e-3)
          << "frame " << frame << " tag " << full[i].id << " corner " << k;
    }
    ASSERT_TRUE(tracked[i].X_CM && full[i].X_CM);
    EXPECT_LT((tracked[i].X_CM->translation() - full[i].X_CM->translation()).norm(), 1e-6);  // [m]
    EXPECT_LT((tracked[i].X_CM->linear() - full[i].X_CM->linear()).norm(), 1e-4);
    EXPECT_EQ(tracked[i].depth_refined, full[i].depth_refined);
  }
}

TEST(MarkerTracker, RegionSearchesFindWhatWholeFrameSearchesFind) {
  const simworld::SyntheticCamera camera;
  TrackingOptions tracking;
  tracking.full_search_every = 5;
  int region_frames = 0, tags_compared = 0, new_tags = 0;
  for (const char* name : {"cabinet", "drawer", "fridge"}) {
    for (std::uint64_t seed : {1u, 2u}) {
      SCOPED_TRACE(std::string(name) + " seed " + std::to_string(seed));
      const Scenario s = MakeScenario(name, seed);
      MarkerTracker tracker(tracking);
      std::vector<int> previous;  // ids the tracker found in the previous frame
      for (int k = 0; k < kFrames; ++k) {
        const simworld::RgbdFrame f = camera.Render(s, CameraAt(s, k), static_cast<std::uint64_t>(k));
        std::vector<MarkerDetection> full = DetectMarkers(f.color, {}, &f.K, &f.depth);
        const auto tracked = tracker.Detect(f.color, {}, &f.K, &f.depth);
        if (!tracker.last_search_was_full()) {
          ++region_frames;
          // A region search looks for the tags it tracks; one the whole frame
          // shows only now (coming into view at the border) waits for the next
          // whole-frame search.
          const auto untracked = std::remove_if(full.begin(), full.end(), [&](const MarkerDetection& m) {
            return std::find(previous.begin(), previous.end(), m.id) == previous.end();
          });
          new_tags += static_cast<int>(full.end() - untracked);
          full.erase(untracked, full.end());
        }
        ExpectSameDetections(tracked, full, k);
        tags_compared += static_cast<int>(full.size());
        previous.clear();
        for (const auto& m : tracked) previous.push_back(m.id);
      }
    }
  }
  // Every 5th frame searches the whole image: 12 frames give 3 whole-frame
  // searches (0, 5, 10) and 9 region searches per sequence.
  EXPECT_EQ(region_frames, 6 * 9);
  EXPECT_GT(tags_compared, 6 * kFrames * 2);
  EXPECT_LE(new_tags, 3) << "the sequences are meant to keep their tags in view";
  std::printf("%d tags compared, %d region frames, %d tags new in a region frame\n", tags_compared, region_frames,
              new_tags);
}

TEST(MarkerTracker, ATagAppearingOutsideTheRegionsIsFoundAtTheNextWholeFrameSearch) {
  const simworld::SyntheticCamera camera;
  const Scenario all = MakeScenario("cabinet", 1);
  const Eigen::Isometry3d X_WC = CameraAt(all, 0);
  const simworld::RgbdFrame whole = camera.Render(all, X_WC, 3);
  const auto full = DetectMarkers(whole.color, {}, &whole.K, &whole.depth);
  TrackingOptions tracking;
  tracking.full_search_every = 4;
  auto has = [](const std::vector<MarkerDetection>& found, int id) {
    return std::any_of(found.begin(), found.end(), [&](const MarkerDetection& m) { return m.id == id; });
  };
  // Cover each tag in turn until one lies outside the regions tracked around
  // the others (a tag next to another one shares its region).
  int tried = 0;
  for (std::size_t hidden = 0; hidden < all.markers.size(); ++hidden) {
    const int id = all.markers[hidden].tag_id;
    const auto it = std::find_if(full.begin(), full.end(), [&](const MarkerDetection& m) { return m.id == id; });
    if (it == full.end()) continue;  // not in view
    Scenario covered = all;
    covered.markers.erase(covered.markers.begin() + static_cast<std::ptrdiff_t>(hidden));
    MarkerTracker tracker(tracking);
    // Frame 0 searches the whole frame without the tag; 1 and 2 search regions.
    for (int k = 0; k < 3; ++k) {
      const auto f = camera.Render(covered, X_WC, static_cast<std::uint64_t>(k));
      const auto found = tracker.Detect(f.color, {}, &f.K, &f.depth);
      EXPECT_EQ(found.size() + 1, full.size());
      EXPECT_FALSE(has(found, id));
      EXPECT_EQ(tracker.last_search_was_full(), k == 0);
    }
    const cv::Point centre(static_cast<int>(it->center.x()), static_cast<int>(it->center.y()));
    const auto regions = tracker.NextRegions();
    ASSERT_FALSE(regions.empty());
    if (std::any_of(regions.begin(), regions.end(), [&](const cv::Rect& r) { return r.contains(centre); })) continue;
    ++tried;
    SCOPED_TRACE("tag " + std::to_string(id));
    // Uncovered at frame 3: the region search misses it...
    const auto found3 = tracker.Detect(whole.color, {}, &whole.K, &whole.depth);
    EXPECT_FALSE(tracker.last_search_was_full());
    EXPECT_FALSE(has(found3, id));
    EXPECT_EQ(found3.size() + 1, full.size());
    // ...and the whole-frame search of frame 4 finds it.
    const auto f4 = camera.Render(all, X_WC, 4);
    const auto found4 = tracker.Detect(f4.color, {}, &f4.K, &f4.depth);
    EXPECT_TRUE(tracker.last_search_was_full());
    EXPECT_TRUE(has(found4, id));
    ExpectSameDetections(found4, DetectMarkers(f4.color, {}, &f4.K, &f4.depth), 4);
  }
  EXPECT_GT(tried, 0) << "every tag lies inside another one's region: no tag to test with";
}

TEST(MarkerTracker, ALostTagMakesTheNextFrameAWholeFrameSearch) {
  const simworld::SyntheticCamera camera;
  const Scenario all = MakeScenario("cabinet", 1);
  Scenario covered = all;
  covered.markers.erase(covered.markers.begin());
  TrackingOptions tracking;
  tracking.full_search_every = 100;
  MarkerTracker tracker(tracking);
  auto detect = [&](const Scenario& s, std::uint64_t seed) {
    const auto f = camera.Render(s, CameraAt(s, 0), seed);
    return tracker.Detect(f.color, {}, &f.K, &f.depth);
  };
  const std::size_t n = detect(all, 0).size();
  EXPECT_TRUE(tracker.last_search_was_full());
  EXPECT_EQ(detect(all, 1).size(), n);
  EXPECT_FALSE(tracker.last_search_was_full());
  EXPECT_EQ(detect(covered, 2).size(), n - 1);  // a tracked tag is gone...
  EXPECT_FALSE(tracker.last_search_was_full());
  EXPECT_EQ(detect(all, 3).size(), n);          // ...so the next frame searches everywhere
  EXPECT_TRUE(tracker.last_search_was_full());
  EXPECT_EQ(detect(all, 4).size(), n);
  EXPECT_FALSE(tracker.last_search_was_full());
  tracker.Reset();
  EXPECT_TRUE(tracker.NextRegions().empty());
  EXPECT_EQ(detect(all, 5).size(), n);
  EXPECT_TRUE(tracker.last_search_was_full());
}

TEST(MarkerTracker, BadTrackingOptionsNameTheOption) {
  auto message = [](TrackingOptions o) {
    try {
      MarkerTracker tracker(o);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  TrackingOptions o;
  o.full_search_every = 0;
  EXPECT_EQ(message(o), "tracking.full_search_every: 0: expected at least 1 [frames]");
  o = {};
  o.roi_margin = -1.0;
  EXPECT_EQ(message(o), "tracking.roi_margin: -1: expected a finite number >= 0");
  o = {};
  o.min_roi_margin = -3;
  EXPECT_EQ(message(o), "tracking.min_roi_margin: -3: expected >= 0 [px]");
}

}  // namespace
}  // namespace gkplan::perception
