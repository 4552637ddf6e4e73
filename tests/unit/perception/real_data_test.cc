// SPDX-License-Identifier: Apache-2.0
// The perception pipeline on real recorded data (/work/shared/data/README.md).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <regex>
#include <string>

#include "perception/io.h"
#include "perception/markers.h"
#include "perception/pipeline.h"
#include "perception/planes.h"
#include "perception/rectangles.h"

namespace gkplan::perception {
namespace {

const std::string kData = GKPLAN_SHARED_DATA;

using Corners = std::array<Eigen::Vector2d, 4>;

std::vector<Corners> ReadReference(const std::string& path) {
  std::ifstream in(path);
  std::vector<Corners> out;
  std::string line;
  const std::regex num(R"([-+]?[0-9]*\.?[0-9]+)");
  while (std::getline(in, line)) {
    std::vector<double> v;
    for (auto it = std::sregex_iterator(line.begin(), line.end(), num); it != std::sregex_iterator(); ++it) {
      v.push_back(std::stod(it->str()));
    }
    if (v.size() != 9) continue;  // id + 4 corners
    Corners c;
    for (int k = 0; k < 4; ++k) c[k] = {v[1 + 2 * k], v[2 + 2 * k]};
    out.push_back(c);
  }
  return out;
}

double MaxCornerError(const Corners& a, const Corners& b) {
  double worst = 0.0;
  for (int k = 0; k < 4; ++k) worst = std::max(worst, (a[k] - b[k]).norm());
  return worst;
}

TEST(RealPhoto, FindsAll25TagsWithCornersWithinOnePixel) {
  const cv::Mat image = LoadColor(kData + "/apriltag/34085369442_304b6bafd9_c.jpg");
  const auto reference = ReadReference(kData + "/apriltag/34085369442_304b6bafd9_c.txt");
  ASSERT_EQ(reference.size(), 25u);
  MarkerOptions options;
  const auto found = DetectMarkers(image, options);
  ASSERT_EQ(found.size(), 25u);
  for (const auto& ref : reference) {
    double best = 1e9;
    for (const auto& det : found) best = std::min(best, MaxCornerError(det.corners, ref));
    EXPECT_LT(best, 1.0) << "reference tag at (" << ref[0].x() << ", " << ref[0].y() << ")";
  }
  for (const auto& det : found) EXPECT_EQ(det.id, 0);
}

TEST(RealScan, DominantPlaneOfSacPlaneTestMatchesPcl) {
  const auto points = LoadPcdPoints(kData + "/pcl/sac_plane_test.pcd");
  ASSERT_EQ(points.size(), 3283u);
  const PlaneFit fit = FitPlane(points, 0.03);
  EXPECT_GT(fit.inliers.size(), 2000u);
  const Eigen::Vector3d expected(-0.896, -0.592, -1.212);  // (a/d, b/d, c/d) from the README
  const Eigen::Vector3d got = fit.coefficients.head<3>() / fit.coefficients[3];
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 0.1) << got.transpose();
}

}  // namespace
}  // namespace gkplan::perception
