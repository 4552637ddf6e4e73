// SPDX-License-Identifier: Apache-2.0
// Pinhole camera intrinsics shared by perception and the synthetic camera.
#pragma once

#include <Eigen/Core>

namespace gkplan::perception {

/// A pinhole RGB-D camera whose depth image is registered to its colour image.
/// Camera frame C: x right, y down, z forward (the optical frame).
struct Intrinsics {
  int width = 640;           ///< [px]
  int height = 480;          ///< [px]
  double fx = 525.0;         ///< [px]
  double fy = 525.0;         ///< [px]
  double cx = 319.5;         ///< [px]
  double cy = 239.5;         ///< [px]
  double depth_scale = 0.001;  ///< [m per depth unit]; 16-bit millimetres by default

  /// p_C of pixel (u, v) [px] at depth z [m].
  Eigen::Vector3d Unproject(double u, double v, double z) const {
    return {(u - cx) * z / fx, (v - cy) * z / fy, z};
  }
  /// Pixel (u, v) [px] of p_C; p_C.z() must be > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_C) const {
    return {fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy};
  }
  /// Unit ray direction of pixel (u, v), in C.
  Eigen::Vector3d Ray(double u, double v) const { return Unproject(u, v, 1.0).normalized(); }
};

/// Kinect-class intrinsics (640×480, f = 525 px), the synthetic camera's default.
inline Intrinsics KinectIntrinsics() { return Intrinsics{}; }

}  // namespace gkplan::perception
