// SPDX-License-Identifier: Apache-2.0
// MakeWorld's camera (core/scenarios/world.h): every bundled scenario's
// grasp and at least one fixed marker in view, every tag in view large
// enough to be detected.
#include <gtest/gtest.h>

#include <string>

#include "core/scenarios/scenarios.h"
#include "core/scenarios/world.h"

namespace gkplan {
namespace {

TEST(WorldCamera, EveryScenarioShowsTheGraspAndAFixedMarkerLargeEnough) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 0; seed < 30; ++seed) {
      const WorldSpec world = MakeWorld(MakeScenario(name, seed));
      const CameraView view = ViewOf(world, world.camera.X_WC);
      EXPECT_TRUE(view.grasp_in_view) << name << " seed " << seed;
      EXPECT_GE(view.fixed_in_view, 1) << name << " seed " << seed;
      EXPECT_GE(view.min_tag_pixels, kMinTagPixels) << name << " seed " << seed;
    }
  }
}

// ViewOf can fail: a camera turned away sees nothing, one too far sees tags too small.
TEST(WorldCamera, ViewOfSeesNothingBehindAndSmallTagsFarAway) {
  const WorldSpec world = MakeWorld(MakeScenario("cabinet", 1));
  Eigen::Isometry3d away = world.camera.X_WC;
  away.linear() = away.linear() * Eigen::AngleAxisd(3.14159, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const CameraView behind = ViewOf(world, away);
  EXPECT_FALSE(behind.grasp_in_view);
  EXPECT_EQ(behind.fixed_in_view + behind.moving_in_view, 0);

  Eigen::Isometry3d far = world.camera.X_WC;
  far.translation() += 4.0 * (far.translation() - Eigen::Vector3d(0, 0, 0.65)).normalized();
  const CameraView small = ViewOf(world, far);
  EXPECT_GT(small.fixed_in_view, 0);
  EXPECT_LT(small.min_tag_pixels, kMinTagPixels);
}

}  // namespace
}  // namespace gkplan
