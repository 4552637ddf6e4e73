// SPDX-License-Identifier: Apache-2.0
// One of the two translation units that include PCL (see CMakeLists.txt):
// RANSAC plane segmentation with pcl::SACSegmentation.
#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "core/gkgraph/types.h"
#include "perception/planes.h"

namespace gkplan::perception {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

/// RANSAC over `indices` of `cloud`; coefficients normalised so |n| = 1, d ≥ 0.
bool Ransac(const Cloud::ConstPtr& cloud, const pcl::IndicesPtr& indices, double distance,
            int max_iterations, Eigen::Vector4d* coefficients, std::vector<int>* inliers) {
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(distance);
  seg.setMaxIterations(max_iterations);
  seg.setInputCloud(cloud);
  if (indices) seg.setIndices(indices);
  pcl::PointIndices found;
  pcl::ModelCoefficients model;
  seg.segment(found, model);
  if (found.indices.empty() || model.values.size() != 4) return false;
  Eigen::Vector4d c(model.values[0], model.values[1], model.values[2], model.values[3]);
  const double n = c.head<3>().norm();
  if (!(n > 0.0)) return false;
  c /= n;
  if (c[3] < 0.0) c = -c;
  *coefficients = c;
  inliers->assign(found.indices.begin(), found.indices.end());
  return true;
}

/// One connected piece of a round's labels: its area, its bounding box and
/// the first and second moments of its unprojected pixels on the even rows
/// and columns, from which its least-squares plane follows.
struct Piece {
  int area = 0;  ///< [px]
  int u0 = 0, v0 = 0, u1 = -1, v1 = -1;  ///< [px] bounding box, inclusive
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  double count = 0.0;
};

/// The pieces of `labels` (CV_32S, 0 = none, 1..n-1 the components), all in
/// one pass over the image, so that a round costs one scan whatever the
/// number of its pieces.
std::vector<Piece> MeasurePieces(const cv::Mat& labels, int n, const cv::Mat& depth, const Intrinsics& K) {
  std::vector<Piece> pieces(static_cast<std::size_t>(n));
  for (int v = 0; v < labels.rows; ++v) {
    const int32_t* l = labels.ptr<int32_t>(v);
    const uint16_t* d = depth.ptr<uint16_t>(v);
    // Row by row, run by run: a run of one label costs one update of its
    // piece, and its pixels are still visited in the order of the image.
    for (int u = 0; u < labels.cols;) {
      const int32_t label = l[u];
      if (!label) {
        ++u;
        continue;
      }
      int end = u + 1;
      while (end < labels.cols && l[end] == label) ++end;
      Piece& p = pieces[static_cast<std::size_t>(label)];
      if (p.area == 0) {
        p.u0 = u;
        p.v0 = v;
      }
      p.area += end - u;
      p.u0 = std::min(p.u0, u);
      p.u1 = std::max(p.u1, end - 1);
      p.v1 = v;
      // The refit's sample: every other pixel in u and v with a reading.
      if (v % 2 == 0) {
        for (int x = u + (u & 1); x < end; x += 2) {
          if (!d[x]) continue;
          const Eigen::Vector3d q = K.Unproject(x, v, d[x] * K.depth_scale);
          p.sum += q;
          p.outer += q * q.transpose();
          p.count += 1.0;
        }
      }
      u = end;
    }
  }
  return pieces;
}

/// Least-squares plane of a piece's sampled pixels, facing the camera;
/// `fallback` when it has too few.
Eigen::Vector4d RefitPlane(const Piece& piece, const Eigen::Vector4d& fallback) {
  if (piece.count < 10.0) return fallback;
  const Eigen::Vector3d mean = piece.sum / piece.count;
  const Eigen::Matrix3d cov = piece.outer / piece.count - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  double d = -n.dot(mean);
  if (d < 0.0) {
    n = -n;
    d = -d;
  }
  return {n.x(), n.y(), n.z(), d};
}

}  // namespace

PlaneFit FitPlane(const std::vector<Eigen::Vector3f>& points, double distance, int max_iterations) {
  PlaneFit fit;
  if (points.size() < 3) return fit;
  auto cloud = std::make_shared<Cloud>();
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->emplace_back(p.x(), p.y(), p.z());
  Ransac(cloud, nullptr, distance, max_iterations, &fit.coefficients, &fit.inliers);
  return fit;
}

std::vector<PlaneSegment> SegmentPlanes(const cv::Mat& depth, const Intrinsics& K,
                                        const PlaneOptions& options) {
  if (depth.empty() || depth.type() != CV_16UC1 || depth.cols != K.width || depth.rows != K.height) {
    throw InvalidArgument("depth: expected a 16UC1 image of the intrinsics' size");
  }
  const int stride = std::max(options.stride, 1);
  auto cloud = std::make_shared<Cloud>();
  std::vector<cv::Point> pixel_of;
  for (int v = 0; v < depth.rows; v += stride) {
    const uint16_t* row = depth.ptr<uint16_t>(v);
    for (int u = 0; u < depth.cols; u += stride) {
      const double z = row[u] * K.depth_scale;
      if (row[u] == 0 || z > options.max_depth) continue;
      const Eigen::Vector3d p = K.Unproject(u, v, z);
      cloud->emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
      pixel_of.emplace_back(u, v);
    }
  }
  std::vector<PlaneSegment> segments;
  if (static_cast<int>(cloud->size()) < options.min_inliers) return segments;

  // Depth steps: pixels whose right or lower neighbour differs by more than
  // depth_step belong to no segment, so coplanar surfaces at different
  // distances, or separated by a gap, fall apart.
  cv::Mat taken = cv::Mat::zeros(depth.size(), CV_8UC1);
  const double step_units = options.depth_step / K.depth_scale;
  for (int v = 0; v + 1 < depth.rows; ++v) {
    const uint16_t* a = depth.ptr<uint16_t>(v);
    const uint16_t* b = depth.ptr<uint16_t>(v + 1);
    uint8_t* t = taken.ptr<uint8_t>(v);
    for (int u = 0; u + 1 < depth.cols; ++u) {
      if (std::abs(static_cast<double>(a[u]) - a[u + 1]) > step_units ||
          std::abs(static_cast<double>(a[u]) - b[u]) > step_units) {
        t[u] = 1;
      }
    }
  }

  auto remaining = std::make_shared<pcl::Indices>(cloud->size());
  for (std::size_t i = 0; i < cloud->size(); ++i) (*remaining)[i] = static_cast<pcl::index_t>(i);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  // Per-column and per-row ray terms: pixel (u, v) at depth z is
  // z · (ray_u[u], ray_v[v], 1), so a plane's distance is one multiply-add.
  std::vector<double> ray_u(static_cast<std::size_t>(depth.cols)), ray_v(static_cast<std::size_t>(depth.rows));
  for (int u = 0; u < depth.cols; ++u) ray_u[static_cast<std::size_t>(u)] = (u - K.cx) / K.fx;
  for (int v = 0; v < depth.rows; ++v) ray_v[static_cast<std::size_t>(v)] = (v - K.cy) / K.fy;
  std::vector<float> a_u(static_cast<std::size_t>(depth.cols));  // per round: the labelling's column terms
  const int ransac_points = std::max(options.ransac_points, 3);
  for (int round = 0; round < options.max_planes; ++round) {
    if (static_cast<int>(remaining->size()) < options.min_inliers) break;
    // RANSAC scores its hypotheses on an even subsample of the remaining
    // points; the refits and the inliers below use all of them.
    pcl::IndicesPtr sample = remaining;
    if (static_cast<int>(remaining->size()) > ransac_points) {
      sample = std::make_shared<pcl::Indices>();
      const double step = static_cast<double>(remaining->size()) / ransac_points;
      sample->reserve(static_cast<std::size_t>(ransac_points));
      for (int k = 0; k < ransac_points; ++k) {
        sample->push_back((*remaining)[static_cast<std::size_t>(k * step)]);
      }
    }
    Eigen::Vector4d c;
    std::vector<int> inliers;
    if (!Ransac(cloud, sample, options.distance, options.max_iterations, &c, &inliers)) break;
    if (static_cast<double>(inliers.size()) * static_cast<double>(remaining->size()) / sample->size() <
        0.5 * options.min_inliers) {
      break;  // far too small even before the refits: nothing left worth a plane
    }
    // RANSAC's model comes from a minimal sample, slightly tilted at best; with
    // a threshold of a few σ a tilted plane keeps only a band of the surface.
    // Least-squares refits over the points it explains straighten it.
    for (int pass = 0; pass < 3; ++pass) {
      // The points' first and second moments (the upper triangle).
      double sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0, count = 0;
      for (auto i : *remaining) {
        const auto& q = (*cloud)[static_cast<std::size_t>(i)];
        const double x = q.x, y = q.y, z = q.z;
        if (std::abs(c[0] * x + c[1] * y + c[2] * z + c[3]) >= options.distance) continue;
        sx += x;
        sy += y;
        sz += z;
        sxx += x * x;
        sxy += x * y;
        sxz += x * z;
        syy += y * y;
        syz += y * z;
        szz += z * z;
        count += 1.0;
      }
      if (count < 3.0) break;
      const Eigen::Vector3d mean = Eigen::Vector3d(sx, sy, sz) / count;
      Eigen::Matrix3d outer;
      outer << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, szz;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(outer / count - mean * mean.transpose());
      Eigen::Vector3d n = es.eigenvectors().col(0);
      if (n.dot(c.head<3>()) < 0.0) n = -n;
      c = Eigen::Vector4d(n.x(), n.y(), n.z(), -n.dot(mean));
    }
    inliers.clear();
    for (auto i : *remaining) {
      const auto& q = (*cloud)[static_cast<std::size_t>(i)];
      if (std::abs(c.head<3>().dot(Eigen::Vector3d(q.x, q.y, q.z)) + c[3]) < options.distance) inliers.push_back(i);
    }
    if (static_cast<int>(inliers.size()) < options.min_inliers) break;

    // Label the plane at full resolution, not only at the sampled pixels:
    // pixel (u, v) with raw depth r is at distance r·(a[u] + b_v) + c[3] from
    // the plane, a[u] and b_v the plane's terms times the depth scale.
    cv::Mat mask = cv::Mat::zeros(depth.size(), CV_8UC1);
    {
      const int cols = depth.cols;
      for (int u = 0; u < cols; ++u) {
        a_u[static_cast<std::size_t>(u)] =
            static_cast<float>(K.depth_scale * c[0] * ray_u[static_cast<std::size_t>(u)]);
      }
      const float offset = static_cast<float>(c[3]);
      const float limit = static_cast<float>(options.label_distance);
      const float* __restrict a = a_u.data();
      for (int v = 0; v < depth.rows; ++v) {
        const uint16_t* __restrict row = depth.ptr<uint16_t>(v);
        uint8_t* __restrict m = mask.ptr<uint8_t>(v);
        const uint8_t* __restrict t = taken.ptr<uint8_t>(v);
        const float b = static_cast<float>(K.depth_scale * (c[1] * ray_v[static_cast<std::size_t>(v)] + c[2]));
        for (int u = 0; u < cols; ++u) {
          const float distance = static_cast<float>(row[u]) * (a[u] + b) + offset;
          // Bitwise, not short-circuit: the loop vectorises.
          const bool on = (row[u] != 0) & (t[u] == 0) & (std::abs(distance) < limit);
          m[u] = static_cast<uint8_t>(on ? 255 : 0);
        }
      }
    }
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kernel);
    cv::bitwise_or(taken, mask, taken);
    std::vector<char> used(cloud->size(), 0);
    for (int i : inliers) used[i] = 1;
    auto next = std::make_shared<pcl::Indices>();
    for (auto i : *remaining) {
      const cv::Point& px = pixel_of[i];
      if (!used[i] && !taken.at<uint8_t>(px)) next->push_back(i);
    }
    remaining = next;
    if (cv::countNonZero(mask) == 0) continue;  // a plane of scattered points: the opening left nothing

    // Components without OpenCV's statistics: those visit every pixel,
    // background included, and cost several times the labelling itself.
    cv::Mat labels;
    const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
    const std::vector<Piece> pieces = MeasurePieces(labels, n, depth, K);
    for (int label = 1; label < n; ++label) {
      const Piece& piece = pieces[static_cast<std::size_t>(label)];
      if (piece.area < options.min_segment_pixels) continue;
      PlaneSegment s;
      s.mask = cv::Mat::zeros(depth.size(), CV_8UC1);
      const cv::Rect box(piece.u0, piece.v0, piece.u1 - piece.u0 + 1, piece.v1 - piece.v0 + 1);
      cv::Mat(s.mask, box).setTo(255, cv::Mat(labels, box) == label);
      s.pixels = piece.area;
      s.plane = round;
      s.coefficients = RefitPlane(piece, c);
      segments.push_back(std::move(s));
    }
  }
  std::sort(segments.begin(), segments.end(),
            [](const PlaneSegment& a, const PlaneSegment& b) { return a.pixels > b.pixels; });
  return segments;
}

}  // namespace gkplan::perception
