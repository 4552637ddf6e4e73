// SPDX-License-Identifier: Apache-2.0
// The perception pipeline on real recorded data (tests/data/README.md).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>

#include "perception/io.h"
#include "perception/markers.h"
#include "perception/pipeline.h"
#include "perception/planes.h"
#include "perception/rectangles.h"

namespace gkplan::perception {
namespace {

const std::string kData = GKPLAN_TEST_DATA;

using Corners = std::array<Eigen::Vector2d, 4>;

std::vector<Corners> ReadReference(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the reference detections");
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

/// Least-squares plane n·p + d = 0 (|n| = 1, d > 0) of the depth pixels in `window`.
Eigen::Vector4d WindowPlane(const cv::Mat& depth, const Intrinsics& K, const cv::Rect& window) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> pts;
  for (int v = window.y; v < window.y + window.height; ++v) {
    for (int u = window.x; u < window.x + window.width; ++u) {
      if (const uint16_t d = depth.at<uint16_t>(v, u)) pts.push_back(K.Unproject(u, v, d * K.depth_scale));
    }
  }
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  if (n.dot(mean) > 0) n = -n;
  return {n.x(), n.y(), n.z(), -n.dot(mean)};
}

class KinectLaptop : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string base = kData + "/pcl/kinect_laptop/frame_20121214T142255.814212";
    color_ = LoadColor(base + "_rgb.tiff");
    depth_ = LoadDepth(base + "_depth.tiff");
    K_ = LoadIntrinsics(base + ".xml");
  }
  cv::Mat color_, depth_;
  Intrinsics K_;
};

TEST_F(KinectLaptop, GrabberXmlIntrinsicsLoadAsTheyAre) {
  EXPECT_EQ(K_.fx, 525.0);
  EXPECT_EQ(K_.fy, 525.0);
  EXPECT_EQ(K_.cx, 320.0);
  EXPECT_EQ(K_.cy, 240.0);
  EXPECT_EQ(K_.depth_scale, 0.001);
  EXPECT_EQ(color_.size(), cv::Size(640, 480));
  EXPECT_EQ(depth_.type(), CV_16UC1);
}

// Reference hinge, derived from the depth image independently of the
// pipeline: least-squares planes through two hand-picked windows, one on the
// carpet in front of the laptop (rows 400–460, columns 100–500) and one in the
// middle of the lid's back (rows 180–280, columns 160–350; both checked on the
// colour and depth images converted to PNG). The lid stands on the floor with
// the base behind it, so its lower edge — the hinge — is where the lid plane
// meets the floor plane, raised by the base's thickness (about 1–2 cm, well
// inside the 5 cm tolerance).
TEST_F(KinectLaptop, FindsFloorAndLidAndProposesTheLidHinge) {
  const Eigen::Vector4d floor = WindowPlane(depth_, K_, cv::Rect(100, 400, 400, 60));
  const Eigen::Vector4d lid = WindowPlane(depth_, K_, cv::Rect(160, 180, 190, 100));
  const Eigen::Vector3d hinge_dir = floor.head<3>().cross(lid.head<3>()).normalized();
  // A point on both planes: least-norm solution of the 2×3 system.
  Eigen::Matrix<double, 2, 3> A;
  A.row(0) = floor.head<3>().transpose();
  A.row(1) = lid.head<3>().transpose();
  const Eigen::Vector3d hinge_point = A.transpose() * (A * A.transpose()).inverse() * Eigen::Vector2d(-floor[3], -lid[3]);
  auto distance_to_hinge = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d r = p - hinge_point;
    return (r - r.dot(hinge_dir) * hinge_dir).norm();
  };

  GraspInput grasp;
  grasp.pixel = Eigen::Vector2d(250, 230);  // on the lid
  const PerceptionResult r = RunPipeline(color_, depth_, K_, grasp);

  auto segment_at = [&](int u, int v) {
    for (std::size_t i = 0; i < r.segments.size(); ++i) {
      if (r.segments[i].mask.at<uint8_t>(v, u)) return static_cast<int>(i);
    }
    return -1;
  };
  const int floor_seg = segment_at(300, 430);
  const int lid_seg = segment_at(250, 230);
  ASSERT_GE(floor_seg, 0) << "no plane covers the floor";
  ASSERT_GE(lid_seg, 0) << "no plane covers the lid";
  EXPECT_NE(floor_seg, lid_seg);
  EXPECT_GT(r.segments[floor_seg].coefficients.head<3>().dot(floor.head<3>()), std::cos(5.0 * M_PI / 180.0));
  EXPECT_GT(r.segments[lid_seg].coefficients.head<3>().dot(lid.head<3>()), std::cos(5.0 * M_PI / 180.0));

  int lid_rect = -1;
  for (std::size_t i = 0; i < r.rectangles.size(); ++i) {
    if (r.rectangles[i].segment == lid_seg) lid_rect = static_cast<int>(i);
  }
  ASSERT_GE(lid_rect, 0) << "the lid got no rectangle";

  int hinges = 0;
  for (const auto& axis : r.axes) {
    if (axis.rectangle != lid_rect || axis.type != JointType::kRevolute) continue;
    const double angle = std::acos(std::min(1.0, std::abs(axis.direction.dot(hinge_dir))));
    if (angle < 10.0 * M_PI / 180.0 && distance_to_hinge(axis.point) < 0.05) {
      ++hinges;
      std::printf("lid hinge %s: %.1f deg, %.3f m from the reference\n", axis.name.c_str(), angle * 180.0 / M_PI,
                  distance_to_hinge(axis.point));
    }
  }
  EXPECT_EQ(hinges, 1);
}

/// Rows of a whitespace-separated numeric file with exactly `columns` columns.
std::vector<std::vector<double>> ReadRows(const std::string& path, std::size_t columns) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the recording");
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::vector<double> row;
    for (double v; fields >> v;) row.push_back(v);
    if (row.empty()) continue;
    if (row.size() != columns) throw std::runtime_error(path + ": a row without " + std::to_string(columns) + " columns");
    rows.push_back(row);
  }
  return rows;
}

/// RMS distance [m] of `points` from the best curve of degree `degree` (1: a
/// line, 2: a parabola) through them, parameterised by the position along
/// their principal direction. A straight track gains nothing from degree 2;
/// a curved one does.
double CurveFitRms(const std::vector<Eigen::Vector3d>& points, int degree) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::Matrix3d axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors();
  const auto n = static_cast<Eigen::Index>(points.size());
  Eigen::MatrixXd A(n, degree + 1), B(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d r = points[i] - mean;
    for (int k = 0; k <= degree; ++k) A(i, k) = std::pow(r.dot(axes.col(2)), k);
    B(i, 0) = r.dot(axes.col(0));
    B(i, 1) = r.dot(axes.col(1));
  }
  const Eigen::MatrixXd X = A.colPivHouseholderQr().solve(B);
  return std::sqrt((A * X - B).squaredNorm() / static_cast<double>(n));
}

// The TUM recordings are what later model fitting is checked against; these
// checks pin down that the files hold what tests/data/README.md says. Seen
// here: drawer RMS 10.5 mm about a line and 10.4 mm about a parabola (noise,
// no curvature); door 7.2 mm about a line and 1.6 mm about a parabola.
TEST(RealArticulation, DrawerCornerMovesAlongALineWithNearlyConstantOrientation) {
  const auto rows = ReadRows(kData + "/articulation/drawer.txt", 9);
  ASSERT_EQ(rows.size(), 19u);
  std::vector<Eigen::Vector3d> points;
  double travel = 0.0, worst_angle = 0.0;
  const Eigen::Quaterniond q0(rows[0][6], rows[0][3], rows[0][4], rows[0][5]);  // file order: qx qy qz qw
  for (const auto& r : rows) {
    points.emplace_back(r[0], r[1], r[2]);
    travel = std::max(travel, (points.back() - points.front()).norm());
    const Eigen::Quaterniond q(r[6], r[3], r[4], r[5]);
    worst_angle = std::max(worst_angle, q0.normalized().angularDistance(q.normalized()));
  }
  const double line = CurveFitRms(points, 1), parabola = CurveFitRms(points, 2);
  std::printf("drawer: travel %.3f m, RMS about a line %.4f m, a parabola %.4f m, orientation spread %.1f deg\n",
              travel, line, parabola, worst_angle * 180.0 / M_PI);
  EXPECT_GT(travel, 0.2);
  EXPECT_LT(line, 1.2 * parabola);
  // The rectangle detections are noisy (17° seen); a hinged front swept over
  // 0.27 m would turn far more than that.
  EXPECT_LT(worst_angle, 20.0 * M_PI / 180.0);
}

TEST(RealArticulation, CabinetDoorGripperPathCurves) {
  const auto rows = ReadRows(kData + "/articulation/tracking-1.log", 3);
  ASSERT_EQ(rows.size(), 32u);
  std::vector<Eigen::Vector3d> points;
  for (const auto& r : rows) points.emplace_back(r[0], r[1], r[2]);
  const double line = CurveFitRms(points, 1), parabola = CurveFitRms(points, 2);
  std::printf("door: RMS about a line %.4f m, a parabola %.4f m\n", line, parabola);
  EXPECT_GT(line, 2.0 * parabola);
}

}  // namespace
}  // namespace gkplan::perception
