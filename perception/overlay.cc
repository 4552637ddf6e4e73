// SPDX-License-Identifier: Apache-2.0
#include <opencv2/imgproc.hpp>

#include "perception/pipeline.h"

namespace gkplan::perception {
namespace {

cv::Point Px(const Intrinsics& K, const Eigen::Vector3d& p_C) {
  const Eigen::Vector2d uv = K.Project(p_C);
  return {static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y()))};
}

}  // namespace

cv::Mat DrawOverlay(const cv::Mat& color, const Intrinsics& K, const Scene& r,
                    const std::optional<Eigen::Vector3d>& grasp_C) {
  cv::Mat out;
  if (color.channels() == 1) {
    cv::cvtColor(color, out, cv::COLOR_GRAY2BGR);
  } else {
    out = color.clone();
  }
  const cv::Scalar palette[] = {{255, 200, 0}, {0, 200, 255}, {200, 0, 255}, {0, 255, 120}, {255, 80, 80}};
  for (std::size_t i = 0; i < r.segments.size(); ++i) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(r.segments[i].mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(out, contours, -1, palette[i % 5], 1);
    // "P<i>" (the index in the scene JSON's planes) at the pixel deepest inside the segment.
    cv::Mat inside;
    cv::distanceTransform(r.segments[i].mask, inside, cv::DIST_L2, 3);
    cv::Point deepest;
    cv::minMaxLoc(inside, nullptr, nullptr, nullptr, &deepest);
    cv::putText(out, "P" + std::to_string(i), deepest, cv::FONT_HERSHEY_SIMPLEX, 0.4, palette[i % 5], 1);
  }
  for (std::size_t i = 0; i < r.rectangles.size(); ++i) {
    const auto c = r.rectangles[i].Corners();
    bool visible = true;
    for (const auto& p : c) visible = visible && p.z() > 0.05;
    if (!visible) continue;
    for (int k = 0; k < 4; ++k) cv::line(out, Px(K, c[k]), Px(K, c[(k + 1) % 4]), {0, 255, 0}, 2);
    cv::putText(out, "R" + std::to_string(i), Px(K, c[0]) + cv::Point(4, -4), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                {0, 255, 0}, 1);
  }
  for (const auto& axis : r.axes) {
    if (axis.type == JointType::kRevolute) {
      const Eigen::Vector3d a = axis.point - 0.1 * axis.direction, b = axis.point + 0.1 * axis.direction;
      if (a.z() > 0.05 && b.z() > 0.05) cv::arrowedLine(out, Px(K, a), Px(K, b), {0, 140, 255}, 2, cv::LINE_AA, 0, 0.2);
    } else {
      const Eigen::Vector3d b = axis.point + 0.15 * axis.direction;
      if (axis.point.z() > 0.05 && b.z() > 0.05) {
        cv::arrowedLine(out, Px(K, axis.point), Px(K, b), {255, 0, 255}, 2, cv::LINE_AA, 0, 0.2);
      }
    }
  }
  for (const auto& m : r.markers) {
    for (int k = 0; k < 4; ++k) {
      cv::line(out, cv::Point2d(m.corners[k].x(), m.corners[k].y()),
               cv::Point2d(m.corners[(k + 1) % 4].x(), m.corners[(k + 1) % 4].y()), {0, 0, 255}, 2);
    }
    cv::putText(out, std::to_string(m.id), cv::Point2d(m.center.x() - 6, m.center.y() + 5),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 255}, 2);
  }
  if (grasp_C && grasp_C->z() > 0.05) cv::drawMarker(out, Px(K, *grasp_C), {255, 255, 0}, cv::MARKER_CROSS, 16, 2);
  return out;
}

cv::Mat DrawOverlay(const cv::Mat& color, const Intrinsics& K, const PerceptionResult& result) {
  return DrawOverlay(color, K, static_cast<const Scene&>(result), result.grasp_C);
}

}  // namespace gkplan::perception
