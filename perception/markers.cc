// SPDX-License-Identifier: Apache-2.0
#include "perception/markers.h"

#include <apriltag.h>
#include <apriltag_pose.h>
#include <common/matd.h>
#include <tag16h5.h>
#include <tag25h9.h>
#include <tag36h11.h>
#include <tagCircle21h7.h>
#include <tagStandard41h12.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/gkgraph/types.h"

namespace gkplan::perception {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

constexpr FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
};

const FamilyEntry& FindFamily(const std::string& name) {
  for (const auto& f : kFamilies) {
    if (name == f.name) return f;
  }
  std::ostringstream os;
  os << "family: unknown tag family \"" << name << "\", expected one of";
  for (const auto& f : kFamilies) os << " " << f.name;
  throw InvalidArgument(os.str());
}

// Rotation taking libapriltag's tag frame (z into the tag, y down) to ours
// (z out of the tag toward the camera, y up): Rx(π).
const Eigen::Matrix3d kFlip = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();

/// X_CM with +z = `n`, origin `p_C`, and +x from the tag's corners
/// back-projected onto the plane n·p + d = 0 (the two corner edges along the
/// tag's x, averaged), which is far steadier for a small tag than the
/// rotation libapriltag infers from the homography.
bool OrientOnPlane(const MarkerDetection& det, const Eigen::Vector3d& n, double d, const Intrinsics& K,
                   const Eigen::Vector3d& p_C, Eigen::Isometry3d* X_CM) {
  std::array<Eigen::Vector3d, 4> q;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d ray = K.Ray(det.corners[k].x(), det.corners[k].y());
    const double denom = n.dot(ray);
    if (std::abs(denom) < 1e-3) return false;
    q[k] = ray * (-d / denom);
  }
  // libapriltag's homography maps the ideal corners (−1, 1), (1, 1), (1, −1),
  // (−1, −1) to p[0..3], and its tag x axis is the ideal +x: p0→p1 and p3→p2.
  // Taken from the corners, not compared with the homography's rotation,
  // which flips at oblique views of small tags.
  Eigen::Vector3d x = (q[1] - q[0]) + (q[2] - q[3]);
  x -= n.dot(x) * n;
  if (x.norm() < 1e-9) return false;
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(2) = n;
  R.col(1) = n.cross(x);
  X_CM->linear() = R;
  X_CM->translation() = p_C;
  return true;
}

/// Replaces position and normal of X_CM with a plane fitted to the depth
/// inside the tag's quad; keeps the image's in-plane direction. Returns false
/// (pose untouched) when there is too little valid depth.
bool RefineWithDepth(const MarkerDetection& det, const cv::Mat& depth, const Intrinsics& K,
                     const MarkerOptions& options, Eigen::Isometry3d* X_CM) {
  // Depth inside the tag (shrunk, so rim pixels that may see the background
  // stay out) and in a ring around it on the same surface (grown): a small tag
  // at 2 m has too few pixels of its own for a steady normal.
  auto collect = [&](double scale) {
    std::vector<cv::Point> quad;
    for (const auto& c : det.corners) {
      const Eigen::Vector2d p = det.center + scale * (c - det.center);
      quad.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
    }
    std::vector<Eigen::Vector3d> pts;
    const cv::Rect box = cv::boundingRect(quad) & cv::Rect(0, 0, depth.cols, depth.rows);
    if (box.empty()) return pts;
    cv::Mat mask = cv::Mat::zeros(box.size(), CV_8UC1);
    std::vector<cv::Point> local;
    for (const auto& p : quad) local.emplace_back(p.x - box.x, p.y - box.y);
    cv::fillConvexPoly(mask, local, cv::Scalar(255));
    for (int v = 0; v < box.height; ++v) {
      for (int u = 0; u < box.width; ++u) {
        if (!mask.at<uint8_t>(v, u)) continue;
        const uint16_t d = depth.at<uint16_t>(v + box.y, u + box.x);
        if (d == 0) continue;
        pts.push_back(K.Unproject(u + box.x, v + box.y, d * K.depth_scale));
      }
    }
    return pts;
  };
  const std::vector<Eigen::Vector3d> pts = collect(0.8);
  const std::vector<Eigen::Vector3d> wide = collect(1.8);
  auto fit = [](const std::vector<Eigen::Vector3d>& p, Eigen::Vector3d* centroid, Eigen::Vector3d* normal) {
    *centroid = Eigen::Vector3d::Zero();
    for (const auto& q : p) *centroid += q;
    *centroid /= static_cast<double>(p.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& q : p) cov += (q - *centroid) * (q - *centroid).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    *normal = es.eigenvectors().col(0);
  };
  if (static_cast<int>(pts.size()) < options.min_depth_points) return false;
  Eigen::Vector3d centroid, normal;
  fit(pts, &centroid, &normal);
  // One round of outlier rejection: flying pixels at the tag's rim and
  // dropouts' neighbours.
  std::vector<Eigen::Vector3d> inliers;
  for (const auto& q : wide) {
    if (std::abs(normal.dot(q - centroid)) < options.depth_inlier) inliers.push_back(q);
  }
  if (static_cast<int>(inliers.size()) < options.min_depth_points) return false;
  fit(inliers, &centroid, &normal);
  if (normal.dot(centroid) > 0.0) normal = -normal;  // toward the camera

  // The tag centre: its pixel ray meets the plane.
  const Eigen::Vector3d ray = K.Ray(det.center.x(), det.center.y());
  const double denom = normal.dot(ray);
  if (std::abs(denom) < 1e-3) return false;
  const Eigen::Vector3d p_C = ray * (normal.dot(centroid) / denom);

  return OrientOnPlane(det, normal, normal.dot(p_C) * -1.0, K, p_C, X_CM);
}

}  // namespace

bool SnapToPlane(MarkerDetection& marker, const Eigen::Vector4d& plane, const Intrinsics& K, double max_offset,
                 double max_angle) {
  if (!marker.X_CM) return false;
  const Eigen::Vector3d n = plane.head<3>();
  const Eigen::Vector3d ray = K.Ray(marker.center.x(), marker.center.y());
  const double denom = n.dot(ray);
  if (std::abs(denom) < 1e-3) return false;
  const Eigen::Vector3d p_C = ray * (-plane[3] / denom);
  if ((p_C - marker.X_CM->translation()).norm() > max_offset) return false;
  if (std::acos(std::clamp(n.dot(marker.X_CM->linear().col(2)), -1.0, 1.0)) > max_angle) return false;
  Eigen::Isometry3d X = *marker.X_CM;
  if (!OrientOnPlane(marker, n, plane[3], K, p_C, &X)) return false;
  marker.X_CM = X;
  return true;
}

std::vector<std::string> MarkerFamilies() {
  std::vector<std::string> names;
  for (const auto& f : kFamilies) names.emplace_back(f.name);
  return names;
}

namespace {

/// The checks every search makes; the 8-bit grey image to search.
cv::Mat CheckedGray(const cv::Mat& image, const MarkerOptions& options, const cv::Mat* depth) {
  if (image.empty()) throw InvalidArgument("image: empty, expected an 8-bit grey or colour image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    throw InvalidArgument("image: expected 8-bit with 1, 3 or 4 channels");
  }
  if (!(options.tag_size > 0.0)) {
    std::ostringstream os;
    os << "tag_size: " << options.tag_size << " m, expected > 0";
    throw InvalidArgument(os.str());
  }
  if (depth && !depth->empty() && (depth->size() != image.size() || depth->type() != CV_16UC1)) {
    throw InvalidArgument("depth: expected 16UC1 of the colour image's size");
  }
  FindFamily(options.family);
  cv::Mat gray;
  if (image.channels() == 1) {
    gray = image.isContinuous() ? image : image.clone();
  } else {
    cv::cvtColor(image, gray, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  }
  return gray;
}

/// libapriltag's detector for `options`, with its decode table built once
/// per thread and family.
apriltag_detector_t* CachedDetector(const MarkerOptions& options) {
  // Adding a family with 2 correctable bits builds libapriltag's decode
  // table, which costs far more than detecting in a 640×480 frame: keep one
  // detector per thread and family (a detector is not safe to share).
  struct Detector {
    std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> family;
    std::unique_ptr<apriltag_detector_t, void (*)(apriltag_detector_t*)> detector;
    int bits = 0;
  };
  const FamilyEntry& entry = FindFamily(options.family);
  thread_local std::map<std::string, Detector> cache;
  auto it = cache.find(entry.name);
  const int bits = std::clamp(options.max_hamming, 0, 2);
  if (it == cache.end() || it->second.bits != bits) {
    Detector d{{entry.create(), entry.destroy}, {apriltag_detector_create(), apriltag_detector_destroy}, bits};
    apriltag_detector_add_family_bits(d.detector.get(), d.family.get(), bits);
    cache.erase(entry.name);
    it = cache.emplace(entry.name, std::move(d)).first;
  }
  apriltag_detector_t* detector = it->second.detector.get();
  detector->quad_decimate = static_cast<float>(options.quad_decimate);
  detector->refine_edges = options.refine_edges;
  detector->nthreads = 1;
  return detector;
}

/// libapriltag's pose of `det` (found in `region`) from the image alone, in
/// our marker frame.
Eigen::Isometry3d ImagePose(apriltag_detection_t* det, double tag_size, const Intrinsics& K, const cv::Rect& region) {
  apriltag_detection_info_t info{det, tag_size, K.fx, K.fy, K.cx - region.x, K.cy - region.y};
  apriltag_pose_t pose{nullptr, nullptr};
  estimate_tag_pose(&info, &pose);
  Eigen::Matrix3d R;
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 3; ++c) R(row, c) = MATD_EL(pose.R, row, c);
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R * kFlip;
  X.translation() = Eigen::Vector3d(MATD_EL(pose.t, 0, 0), MATD_EL(pose.t, 1, 0), MATD_EL(pose.t, 2, 0));
  // libapriltag 3.3 does not export matd_destroy; a matd_t is one calloc'd block.
  std::free(pose.R);
  std::free(pose.t);
  return X;
}

/// Detects in `region` of `gray` (the whole image when empty) and appends to
/// `out` in full-image pixels. libapriltag searches the region in place (its
/// image is a view with the full image's stride); the pose uses the camera's
/// principal point shifted into the region, so it equals a whole-image search.
void DetectIn(const cv::Mat& gray, const cv::Rect& region, apriltag_detector_t* detector,
              const MarkerOptions& options, const Intrinsics* K, const cv::Mat* depth,
              std::vector<MarkerDetection>* out) {
  const cv::Rect r = region.empty() ? cv::Rect(0, 0, gray.cols, gray.rows) : region;
  image_u8_t im{r.width, r.height, static_cast<int32_t>(gray.step[0]),
                const_cast<uint8_t*>(gray.ptr<uint8_t>(r.y)) + r.x};
  std::unique_ptr<zarray_t, void (*)(zarray_t*)> found(apriltag_detector_detect(detector, &im),
                                                       apriltag_detections_destroy);
  const Eigen::Vector2d offset(r.x, r.y);
  for (int i = 0; i < zarray_size(found.get()); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(found.get(), i, &det);
    if (det->hamming > options.max_hamming) continue;
    MarkerDetection m;
    m.id = det->id;
    m.hamming = det->hamming;
    m.decision_margin = det->decision_margin;
    m.center = Eigen::Vector2d(det->c[0], det->c[1]) + offset;
    for (int k = 0; k < 4; ++k) m.corners[k] = Eigen::Vector2d(det->p[k][0], det->p[k][1]) + offset;
    if (K) {
      // The depth refinement, when it succeeds, replaces the whole pose
      // (position, normal and in-plane direction), so libapriltag's own
      // estimate (two orthogonal iterations, a quarter of a tracked frame's
      // time) is only computed for the tags it cannot refine.
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      if (depth && !depth->empty()) m.depth_refined = RefineWithDepth(m, *depth, *K, options, &X);
      if (!m.depth_refined) X = ImagePose(det, options.tag_size, *K, r);
      m.X_CM = X;
    }
    out->push_back(std::move(m));
  }
}

void SortDetections(std::vector<MarkerDetection>* detections) {
  std::sort(detections->begin(), detections->end(), [](const MarkerDetection& a, const MarkerDetection& b) {
    return a.id != b.id ? a.id < b.id : a.center.x() < b.center.x();
  });
}

/// Grows `box` by `margin` [px] on every side, snaps its origin down to a
/// multiple of `align` (libapriltag's threshold tiles then fall where they
/// fall in the whole image) and clips it to `size`.
cv::Rect GrowAligned(const cv::Rect2d& box, double margin, int align, const cv::Size& size) {
  const int x0 = static_cast<int>(std::floor((box.x - margin) / align)) * align;
  const int y0 = static_cast<int>(std::floor((box.y - margin) / align)) * align;
  const int x1 = static_cast<int>(std::ceil(box.x + box.width + margin));
  const int y1 = static_cast<int>(std::ceil(box.y + box.height + margin));
  return cv::Rect(cv::Point(x0, y0), cv::Point(x1, y1)) & cv::Rect(0, 0, size.width, size.height);
}

}  // namespace

std::vector<MarkerDetection> DetectMarkers(const cv::Mat& image, const MarkerOptions& options,
                                           const Intrinsics* K, const cv::Mat* depth) {
  const cv::Mat gray = CheckedGray(image, options, depth);
  std::vector<MarkerDetection> out;
  DetectIn(gray, {}, CachedDetector(options), options, K, depth, &out);
  SortDetections(&out);
  return out;
}

MarkerTracker::MarkerTracker(TrackingOptions options) : options_(options) {
  if (options_.full_search_every < 1) {
    throw InvalidArgument("tracking.full_search_every: " + std::to_string(options_.full_search_every) +
                          ": expected at least 1 [frames]");
  }
  if (!(std::isfinite(options_.roi_margin) && options_.roi_margin >= 0.0)) {
    std::ostringstream os;
    os << "tracking.roi_margin: " << options_.roi_margin << ": expected a finite number >= 0";
    throw InvalidArgument(os.str());
  }
  if (options_.min_roi_margin < 0) {
    throw InvalidArgument("tracking.min_roi_margin: " + std::to_string(options_.min_roi_margin) +
                          ": expected >= 0 [px]");
  }
}

void MarkerTracker::Reset() {
  regions_.clear();
  full_next_ = true;
}

std::vector<cv::Rect> MarkerTracker::NextRegions() const {
  if (full_next_ || options_.full_search_every <= 1 || since_full_ + 1 >= options_.full_search_every) return {};
  return regions_;
}

std::vector<MarkerDetection> MarkerTracker::Detect(const cv::Mat& image, const MarkerOptions& options,
                                                   const Intrinsics* K, const cv::Mat* depth) {
  const cv::Mat gray = CheckedGray(image, options, depth);
  apriltag_detector_t* detector = CachedDetector(options);
  if (gray.size() != size_) Reset();
  size_ = gray.size();
  const std::vector<cv::Rect> regions = NextRegions();
  std::vector<MarkerDetection> out;
  last_full_ = regions.empty();
  if (last_full_) {
    DetectIn(gray, {}, detector, options, K, depth, &out);
    since_full_ = 0;
  } else {
    for (const cv::Rect& r : regions) DetectIn(gray, r, detector, options, K, depth, &out);
    ++since_full_;
  }
  SortDetections(&out);

  // The regions for the next frame, around this frame's tags.
  // libapriltag thresholds in 4×4 tiles of the decimated image.
  const int align = 4 * std::max(1, static_cast<int>(std::ceil(options.quad_decimate)));
  std::vector<cv::Rect> next;
  for (const MarkerDetection& m : out) {
    double x0 = m.corners[0].x(), x1 = x0, y0 = m.corners[0].y(), y1 = y0;
    for (const auto& c : m.corners) {
      x0 = std::min(x0, c.x());
      x1 = std::max(x1, c.x());
      y0 = std::min(y0, c.y());
      y1 = std::max(y1, c.y());
    }
    const double margin = std::max(options_.roi_margin * std::max(x1 - x0, y1 - y0),
                                   static_cast<double>(options_.min_roi_margin));
    next.push_back(GrowAligned(cv::Rect2d(x0, y0, x1 - x0, y1 - y0), margin, align, size_));
  }
  // Overlapping regions merge (to their aligned bounding box), so that no tag
  // is searched, or found, twice.
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < next.size() && !merged; ++i) {
      for (std::size_t j = i + 1; j < next.size(); ++j) {
        if ((next[i] & next[j]).empty()) continue;
        next[i] |= next[j];
        next.erase(next.begin() + static_cast<std::ptrdiff_t>(j));
        merged = true;
        break;
      }
    }
  }
  // A tracked tag not found again (occluded, or gone out of its region):
  // search the whole frame next time rather than lose it for N frames.
  full_next_ = out.empty() || (!last_full_ && out.size() < tracked_);
  tracked_ = out.size();
  regions_ = std::move(next);
  return out;
}

}  // namespace gkplan::perception
