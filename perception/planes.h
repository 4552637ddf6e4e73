// SPDX-License-Identifier: Apache-2.0
// Plane segmentation of a depth image (docs/design.md §7 step 3), PCL RANSAC
// inside; no PCL type crosses this header.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "perception/intrinsics.h"

namespace gkplan::perception {

struct PlaneOptions {
  int max_planes = 6;             ///< RANSAC rounds: the few largest planes (wall, frame, sides, panel, ...)
  /// [m] RANSAC inlier threshold. A door panel stands only 2 cm proud of its
  /// frame: with a threshold near 1 cm a plane midway between the two explains
  /// both and wins, so the search uses a tight one...
  double distance = 0.006;
  /// [m] ...and pixels join the found plane within this looser one, so noisy
  /// far readings (σ ≈ 6 mm at 2 m) still do.
  double label_distance = 0.012;
  int max_iterations = 300;       ///< RANSAC iterations per round
  /// RANSAC scores its hypotheses on at most this many of the sampled points
  /// (an even subsample); the least-squares refits, the inlier count and the
  /// labels use every sampled point and pixel. Fewer: faster, a coarser model
  /// for the refits to start from.
  int ransac_points = 2000;
  int stride = 3;                 ///< [px] RANSAC samples every stride-th pixel in u and v (labels are full resolution)
  double max_depth = 4.0;         ///< [m] ignore readings beyond (Kinect-class range)
  int min_inliers = 350;          ///< stop when a plane has fewer sampled points
  int min_segment_pixels = 400;   ///< [px at full resolution] drop smaller connected pieces
  /// [m] neighbouring pixels whose depth differs more are not connected, so two
  /// coplanar surfaces with a step between them (a door in its frame) split.
  double depth_step = 0.03;
};

/// One connected planar segment of the depth image.
struct PlaneSegment {
  /// n·p + d = 0 in the camera frame, |n| = 1, n pointing toward the camera (d > 0).
  Eigen::Vector4d coefficients = Eigen::Vector4d::Zero();
  cv::Mat mask;          ///< 8UC1 at full resolution, 255 on the segment
  int pixels = 0;        ///< [px] set pixels in `mask`
  int plane = 0;         ///< index of the RANSAC round that found it (0 = largest)
};

/// Segments the few largest planes of `depth` and splits each into connected
/// pieces. Empty when the depth has too few valid readings.
/// @throws InvalidArgument when depth is not 16UC1 of the intrinsics' size.
std::vector<PlaneSegment> SegmentPlanes(const cv::Mat& depth, const Intrinsics& K,
                                        const PlaneOptions& options = {});

/// RANSAC plane fit (PCL SACSegmentation) of a point set.
struct PlaneFit {
  Eigen::Vector4d coefficients = Eigen::Vector4d::Zero();  ///< n·p + d = 0, |n| = 1
  std::vector<int> inliers;
};
/// @param distance [m] inlier threshold. Empty inliers when no plane was found.
PlaneFit FitPlane(const std::vector<Eigen::Vector3f>& points, double distance,
                  int max_iterations = 1000);

/// The xyz of every finite point of a PCD file (ASCII or binary).
/// @throws InvalidArgument naming `path` when PCL cannot read it.
std::vector<Eigen::Vector3f> LoadPcdPoints(const std::string& path);

}  // namespace gkplan::perception
