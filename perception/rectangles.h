// SPDX-License-Identifier: Apache-2.0
// Rectangles fitted by RANSAC to the contour of each planar segment
// (docs/design.md §7 step 3).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "perception/intrinsics.h"
#include "perception/planes.h"

namespace gkplan::perception {

struct RectangleOptions {
  int iterations = 150;        ///< RANSAC hypotheses (edge directions) per contour
  double tolerance = 0.015;    ///< [m] a contour point within this of a side supports it
  double min_side = 0.08;      ///< [m] shorter sides are implausible for a door or drawer
  double max_side = 3.0;       ///< [m] longer ones too (floors and walls are kept up to this)
  double min_support = 0.45;   ///< fraction of contour points on the sides, else rejected
  int max_contour_points = 400;  ///< contour subsampled to this many points
  std::uint64_t seed = 1;      ///< RANSAC sampling, for repeatable results
};

/// A rectangle in the camera frame C. Corners, in order: c − a·u − b·v,
/// c + a·u − b·v, c + a·u + b·v, c − a·u + b·v (a = half_u, b = half_v).
struct Rectangle {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< p_C [m]
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();      ///< unit, in the plane
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();      ///< unit, in the plane, u × v = normal
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitZ();  ///< unit, toward the camera
  double half_u = 0.0;  ///< [m]
  double half_v = 0.0;  ///< [m]
  double support = 0.0;  ///< fraction of contour points within tolerance of a side
  int segment = 0;       ///< index into the segments it was fitted to

  std::array<Eigen::Vector3d, 4> Corners() const;
  /// Whether p_C lies within `plane_tol` [m] of the plane and inside the
  /// rectangle grown by `margin` [m].
  bool Contains(const Eigen::Vector3d& p_C, double plane_tol, double margin) const;
};

/// At most one rectangle per segment; segments whose contour is not
/// rectangle-like or whose sides are implausible get none.
std::vector<Rectangle> FitRectangles(const std::vector<PlaneSegment>& segments, const Intrinsics& K,
                                     const RectangleOptions& options = {});

}  // namespace gkplan::perception
