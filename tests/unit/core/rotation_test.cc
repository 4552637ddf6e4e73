// SPDX-License-Identifier: Apache-2.0
// RotationAbout against Eigen's AngleAxis: the series it uses below 0.5 rad
// must agree with the library's sin and cos to a few ulps, and keep mirrored
// turns mirrored exactly.
#include "core/util/rotation.h"

#include <gtest/gtest.h>

#include <random>

namespace gkplan {
namespace {

TEST(RotationAbout, AgreesWithAngleAxisToAFewUlpsOnEitherSideOfTheSeriesRange) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> small(-0.5, 0.5);
  std::uniform_real_distribution<double> large(-3.2, 3.2);
  double worst_small = 0.0;
  double worst_large = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    // Sub-step sized turns, the whole series range, and beyond it.
    const double angle = i % 3 == 0 ? 0.05 * small(rng) : i % 3 == 1 ? small(rng) : large(rng);
    const Eigen::Matrix3d R = RotationAbout(axis, angle);
    const Eigen::Matrix3d E = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    const double err = (R - E).cwiseAbs().maxCoeff();
    double& worst = std::abs(angle) < 0.5 ? worst_small : worst_large;
    worst = std::max(worst, err);
    // Still a rotation.
    ASSERT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 4e-15) << angle;
    // Mirrored turns mirror exactly: R(-a) = R(a)ᵀ bit for bit.
    ASSERT_EQ(RotationAbout(axis, -angle), R.transpose()) << angle;
  }
  // Entries are at most 1: an ulp of the largest is 2.2e-16.
  EXPECT_LT(worst_small, 5e-16);
  EXPECT_LT(worst_large, 1e-15);
  std::printf("largest entry difference from AngleAxis: %.3g below 0.5 rad, %.3g above\n", worst_small, worst_large);
}

TEST(RotationAbout, TurnsAVectorAboutItsAxisAsTheRightHandRuleSays) {
  const Eigen::Vector3d v = RotationAbout(Eigen::Vector3d::UnitZ(), 0.25) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(v.x(), std::cos(0.25), 1e-16);
  EXPECT_NEAR(v.y(), std::sin(0.25), 1e-16);
  EXPECT_EQ(v.z(), 0.0);
  EXPECT_EQ(RotationAbout(Eigen::Vector3d::UnitY(), 0.0), Eigen::Matrix3d::Identity());
}

}  // namespace
}  // namespace gkplan
