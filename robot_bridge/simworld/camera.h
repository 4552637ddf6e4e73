// SPDX-License-Identifier: Apache-2.0
// The synthetic RGB-D camera of gkplan-simworld: ray-casts a scenario's boxes
// and tag36h11 markers into a Kinect-class colour + depth frame.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>

#include "core/scenarios/scenarios.h"
#include "perception/intrinsics.h"

namespace gkplan::simworld {

/// Depth noise of a structured-light sensor: σ(z) = sigma0 + sigma2 (z − z0)²
/// [m], plus random dropouts and no reading at grazing angles or out of range.
struct CameraNoise {
  bool enabled = true;
  double sigma0 = 0.0012;  ///< [m] at z0
  double sigma2 = 0.0019;  ///< [1/m] growth with (z − z0)²
  double z0 = 0.4;         ///< [m]
  double dropout = 0.01;   ///< probability that a pixel has no reading
  double min_cos = 0.15;   ///< no reading when |cos| of the incidence angle is below
  double min_range = 0.4;  ///< [m]
  double max_range = 5.0;  ///< [m]
  double color_sigma = 2.0;  ///< [grey levels] image noise
};

/// One rendered frame. Depth is registered to colour (same intrinsics).
struct RgbdFrame {
  cv::Mat color;  ///< 8UC3 BGR
  cv::Mat depth;  ///< 16UC1, depth units of K.depth_scale; 0 = no reading
  perception::Intrinsics K;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  ///< camera optical frame in W
};

/// X_WC of a camera at `eye` [m] looking at `target` [m] (optical frame: z
/// forward, x right, y down), with `up` [W] pointing up in the image.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

class SyntheticCamera {
 public:
  explicit SyntheticCamera(perception::Intrinsics K = perception::KinectIntrinsics(), CameraNoise noise = {});

  /// Renders `scenario` with its vertices at `x` (X_WV in the problem's
  /// vertex order; a box attached to a vertex moves rigidly with it from its
  /// start pose, markers sit at their vertex) from camera pose X_WC. `seed`
  /// draws the noise; the same arguments give the same frame.
  /// @throws InvalidArgument when `x` does not have one pose per vertex, or a
  ///   box or marker names an unknown vertex.
  RgbdFrame Render(const Scenario& scenario, const State& x, const Eigen::Isometry3d& X_WC,
                   std::uint64_t seed = 0) const;
  /// Renders the scenario in its start state.
  RgbdFrame Render(const Scenario& scenario, const Eigen::Isometry3d& X_WC, std::uint64_t seed = 0) const;
  /// Renders a scene given as its parts (a world's boxes and markers over its
  /// start-state `vertices`) with the vertices at `x`; as above otherwise.
  /// @throws InvalidArgument as above, with paths `boxes[k].attached_to`,
  ///   `markers[k].vertex` and `markers[k].tag_id`.
  RgbdFrame Render(const std::vector<Vertex>& vertices, const std::vector<SceneBox>& boxes,
                   const std::vector<SceneMarker>& markers, const State& x, const Eigen::Isometry3d& X_WC,
                   std::uint64_t seed = 0) const;

  const perception::Intrinsics& intrinsics() const { return K_; }

 private:
  perception::Intrinsics K_;
  CameraNoise noise_;
};

}  // namespace gkplan::simworld
