// SPDX-License-Identifier: Apache-2.0
// The tag size MakeWorld's camera keeps in view (kMinTagPixels,
// core/scenarios/world.h), measured with the real detector: SimWorld frames of
// the cabinet, the camera backed off along its line of sight until the tags
// are a few pixels wide. Every tag in view (ViewOf) whose black square spans
// kMinTagPixels or more is detected; the smallest detected and the largest
// missed are printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <set>
#include <string>

#include "core/scenarios/scenarios.h"
#include "core/scenarios/world.h"
#include "perception/markers.h"
#include "robot_bridge/simworld/world.h"

namespace gkplan {
namespace {

TEST(MinTagPixels, EveryInViewTagOfAtLeastTheMinimumIsDetected) {
  double smallest_found = std::numeric_limits<double>::infinity();
  double largest_missed = 0.0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const WorldSpec base = MakeWorld(MakeScenario("cabinet", seed));
    const Eigen::Vector3d eye = base.camera.X_WC.translation();
    const Eigen::Vector3d look = base.camera.X_WC.linear().col(2);
    for (double back = 0.0; back <= 3.01; back += 0.25) {
      WorldSpec world = base;
      world.camera.X_WC.translation() = eye - back * look;
      world.camera.noise_seed = seed;
      const simworld::SimWorld sim(world);
      const simworld::RgbdFrame frame = sim.Render(0);
      perception::MarkerOptions options;
      std::set<int> found;
      for (const perception::MarkerDetection& d : perception::DetectMarkers(frame.color, options)) found.insert(d.id);
      for (const SceneMarker& m : world.markers) {
        WorldSpec one = world;
        one.markers = {m};
        const CameraView view = ViewOf(one, world.camera.X_WC);
        if (view.fixed_in_view + view.moving_in_view == 0) continue;
        const bool detected = found.count(m.tag_id) != 0;
        if (detected) smallest_found = std::min(smallest_found, view.min_tag_pixels);
        if (!detected) largest_missed = std::max(largest_missed, view.min_tag_pixels);
        if (view.min_tag_pixels >= kMinTagPixels) {
          EXPECT_TRUE(detected) << "cabinet seed " << seed << " backed off " << back << " m: tag " << m.tag_id
                                << " spans " << view.min_tag_pixels << " px";
        }
      }
    }
  }
  std::printf("smallest tag detected: %.1f px; largest missed: %.1f px (kMinTagPixels = %.1f)\n", smallest_found,
              largest_missed, kMinTagPixels);
  EXPECT_LT(largest_missed, kMinTagPixels);
}

}  // namespace
}  // namespace gkplan
