// SPDX-License-Identifier: Apache-2.0
// The whole perception pipeline of docs/design.md §7 (paper §V-A): one RGB-D frame
// and a grasp point in, a complete planning problem out.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/problem.h"
#include "perception/candidates.h"
#include "perception/intrinsics.h"
#include "perception/markers.h"
#include "perception/planes.h"
#include "perception/rectangles.h"

namespace gkplan::perception {

/// Where the operator wants to grasp: a point in the camera frame, or a pixel
/// whose depth gives the point. Exactly one is set.
struct GraspInput {
  std::optional<Eigen::Vector3d> p_C;  ///< [m]
  std::optional<Eigen::Vector2d> pixel;  ///< [px]
};

struct PipelineOptions {
  MarkerOptions markers;
  /// How a stream of frames searches for tags (used by whoever holds a
  /// MarkerTracker, as the perception node does; one frame alone is always
  /// searched whole).
  TrackingOptions tracking;
  PlaneOptions planes;
  RectangleOptions rectangles;
  AxisOptions axes;
  CandidateOptions candidates;
  LatchOptions latch;  ///< latched candidates when the grasp is on a lever (docs/perception.md "Latches")
  /// The world's down, in W: the way a lever is pushed. The robot's base frame
  /// has z up (REP 103); for a problem in the camera frame (X_WC identity) it
  /// is along the panel's normal and DetectLever falls back to the image's down.
  Eigen::Vector3d down_W = -Eigen::Vector3d::UnitZ();
  /// Prior of the all-rigid candidate "locked" (a door that does not move),
  /// added when the set has candidates and none is all rigid; the others share
  /// 1 − locked_prior uniformly. 0 = none; in [0, 1).
  double locked_prior = 0.1;
  /// Pose of the camera in the world the problem is expressed in; identity =
  /// the problem lives in the camera's optical frame.
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  double displacement = 0.1;  ///< [m] goal: move the grasp vertex this far
};

/// What one frame shows, before any grasp: the intermediate results of the
/// pipeline, all in the camera frame C.
struct Scene {
  std::vector<MarkerDetection> markers;  ///< poses snapped to the plane they sit on
  std::vector<PlaneSegment> segments;
  std::vector<Rectangle> rectangles;     ///< Rectangle::segment indexes `segments`
  std::vector<Axis> axes;                ///< Axis::rectangle indexes `rectangles`
};

struct PerceptionResult : Scene {
  std::vector<int> axis_of;  ///< per candidate, the index into `axes`; -1 for "locked"
  std::optional<Lever> lever;  ///< the lever at the grasp (C), when one was seen
  Eigen::Vector3d grasp_C = Eigen::Vector3d::Zero();  ///< [m]
  /// Vertices "tag<N>" (X_WV) and "grasp"; candidates; uniform belief; goal
  /// "move grasp by displacement"; default actions (20 sphere forces, 5 cm step).
  Problem problem;
  std::vector<std::string> warnings;  ///< why the candidate set is empty, if it is
};

/// Pixel + depth → p_C: the median of the valid depth in a 5×5 window.
/// @throws InvalidArgument when the pixel is outside the image or has no
///   valid depth around it.
Eigen::Vector3d GraspFromPixel(const Eigen::Vector2d& pixel, const cv::Mat& depth, const Intrinsics& K);

/// Runs markers → planes → rectangles → axes: everything RunPipeline does
/// before it needs the grasp. A marker whose centre lies on a plane segment
/// is snapped to that segment's plane (SnapToPlane).
/// With `tracker`, the markers come from tracker->Detect (regions of
/// interest between whole-frame searches, for a stream of frames) instead of
/// DetectMarkers.
/// @throws InvalidArgument for frames that do not match the intrinsics (CheckFrame).
Scene PerceiveScene(const cv::Mat& color, const cv::Mat& depth, const Intrinsics& K,
                    const PipelineOptions& options = {}, MarkerTracker* tracker = nullptr);

/// Runs markers → planes → rectangles → axes (PerceiveScene) → candidates →
/// latched variants when the grasp is on a lever (DetectLever,
/// AddLatchedCandidates) → the "locked" candidate (options.locked_prior). A marker whose
/// centre lies on a plane segment is snapped to that segment's plane
/// (SnapToPlane). The problem is expressed in W via options.X_WC.
/// Markers that repeat an id keep only the first; no markers or no rectangles
/// give a problem without candidates and a warning, not an exception.
/// `tracker` as for PerceiveScene.
/// @throws InvalidArgument for frames that do not match the intrinsics
///   (CheckFrame), a grasp without exactly one of point/pixel, a grasp
///   pixel without depth, or a locked_prior or latch option out of range
///   (naming the option).
PerceptionResult RunPipeline(const cv::Mat& color, const cv::Mat& depth, const Intrinsics& K,
                             const GraspInput& grasp, const PipelineOptions& options = {},
                             MarkerTracker* tracker = nullptr);

/// `color` with the tags (outline, id), plane outlines, rectangles and axes
/// (hinges orange, slides magenta) and, when given, the grasp point (cyan
/// cross, p_C [m]) drawn on it; 8UC3.
cv::Mat DrawOverlay(const cv::Mat& color, const Intrinsics& K, const Scene& scene,
                    const std::optional<Eigen::Vector3d>& grasp_C = std::nullopt);

/// DrawOverlay of the result's scene and grasp.
cv::Mat DrawOverlay(const cv::Mat& color, const Intrinsics& K, const PerceptionResult& result);

}  // namespace gkplan::perception
