// SPDX-License-Identifier: Apache-2.0
// AprilTag markers (libapriltag) as GK-Graph vertices (docs/design.md §7 step 1).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "perception/intrinsics.h"

namespace gkplan::perception {

struct MarkerOptions {
  std::string family = "tag36h11";  ///< tag36h11, tag25h9, tag16h5, tagCircle21h7, tagStandard41h12 ...
  double tag_size = 0.05;  ///< [m] edge of the black square (libapriltag's convention)
  double quad_decimate = 1.0;  ///< 1 = full resolution: small tags at 2 m need every pixel
  bool refine_edges = false;  ///< on, libapriltag loses one of the 25 tags of the real photo
  int max_hamming = 2;  ///< bit errors corrected (libapriltag supports up to 2; the real photo needs 2)
  /// [m] depth points farther than this from the first plane fit are ignored
  /// when the pose is refined with depth.
  double depth_inlier = 0.01;
  int min_depth_points = 12;  ///< fewer valid depth pixels in a tag: keep the image-only pose
};

/// One detected marker.
///
/// Marker frame M: origin at the tag centre, x along the tag's image-right
/// edge (from corner 0 toward corner 1 as libapriltag orders them), y along
/// its image-up edge, +z out of the tag's face toward the camera — the outward
/// surface normal, as the scenarios' vertices use it. (libapriltag's own pose
/// has z into the tag and y down; X_CM = X_C,apriltag · Rx(π).)
struct MarkerDetection {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners;  ///< [px] libapriltag's det->p[0..3] order
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< [px]
  int hamming = 0;
  double decision_margin = 0.0;
  std::optional<Eigen::Isometry3d> X_CM;  ///< set when intrinsics were given
  bool depth_refined = false;  ///< X_CM was refined with the depth image
};

/// Detects markers in `image` (8UC1 or 8UC3/8UC4). With `K`, estimates each
/// pose with libapriltag's estimate_tag_pose; with `depth` (16UC1, registered
/// to the colour image) too, replaces the position and the normal with a
/// plane fitted to the depth inside the tag and in a ring around it (outliers
/// beyond `depth_inlier` dropped), far more accurate for small tags at 1–2 m,
/// and takes +x from the corners back-projected onto that plane.
/// Results are sorted by id, then by centre x.
/// @throws InvalidArgument for an empty image or wrong type, an unknown
///   family (listing the known ones), a non-positive tag size, or a depth
///   image whose size differs from the colour image.
std::vector<MarkerDetection> DetectMarkers(const cv::Mat& image, const MarkerOptions& options,
                                           const Intrinsics* K = nullptr,
                                           const cv::Mat* depth = nullptr);

/// Snaps a marker's pose onto a plane n·p + d = 0 (C, |n| = 1, n toward the
/// camera) measured over a much larger area than the tag itself: the
/// position becomes the tag centre's ray ∩ plane, +z the plane normal, and +x
/// the direction of the tag's corners back-projected onto the plane. Leaves
/// the pose alone (returns false) when the plane disagrees with it by more
/// than `max_offset` [m] or `max_angle` [rad] — the tag is on another surface.
bool SnapToPlane(MarkerDetection& marker, const Eigen::Vector4d& plane, const Intrinsics& K,
                 double max_offset = 0.02, double max_angle = 0.35);

/// The tag families DetectMarkers accepts.
std::vector<std::string> MarkerFamilies();

/// How MarkerTracker searches a stream of frames.
struct TrackingOptions {
  /// [frames] search the whole frame every N-th frame; between those, only
  /// the regions around the previous frame's tags. 1 = every frame is a
  /// whole-frame search (DetectMarkers exactly). A tag that comes into view
  /// away from the tracked ones is found at the next whole-frame search, at
  /// most N − 1 frames late.
  int full_search_every = 1;
  /// Each tracked tag's region: its bounding box grown on every side by this
  /// times the box's larger side (1 = three times the tag's size across)...
  double roi_margin = 1.0;
  int min_roi_margin = 24;  ///< [px] ...and by at least this much.
};

/// DetectMarkers over a stream of frames of one camera: a whole-frame search
/// every `full_search_every` frames and, in between, a search of the regions
/// around the tags of the previous frame only (merged where they overlap,
/// aligned to libapriltag's 4-pixel threshold tiles so that a tag found in a
/// region gets the corners and pose of a whole-frame search). The next frame
/// searches the whole frame again when this one found no tag, lost a tracked
/// tag, or changed size. Not thread-safe: one tracker per stream.
class MarkerTracker {
 public:
  /// @throws InvalidArgument for full_search_every < 1, a negative or
  ///   non-finite roi_margin or a negative min_roi_margin.
  explicit MarkerTracker(TrackingOptions options = {});

  /// DetectMarkers of `image`, searched as described above; the arguments and
  /// errors are DetectMarkers'.
  std::vector<MarkerDetection> Detect(const cv::Mat& image, const MarkerOptions& options,
                                      const Intrinsics* K = nullptr, const cv::Mat* depth = nullptr);

  /// Forgets the tracked tags: the next frame is a whole-frame search.
  void Reset();
  /// The regions [px] the next frame will search; empty = the whole frame.
  std::vector<cv::Rect> NextRegions() const;
  /// Whether the last Detect searched the whole frame.
  bool last_search_was_full() const { return last_full_; }
  const TrackingOptions& options() const { return options_; }

 private:
  TrackingOptions options_;
  std::vector<cv::Rect> regions_;  ///< [px] around the previous frame's tags
  cv::Size size_;                  ///< of the previous frame
  int since_full_ = 0;             ///< frames since the last whole-frame search
  std::size_t tracked_ = 0;        ///< tags the previous frame found
  bool full_next_ = true;
  bool last_full_ = false;
};

}  // namespace gkplan::perception
