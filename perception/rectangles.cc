// SPDX-License-Identifier: Apache-2.0
#include "perception/rectangles.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace gkplan::perception {
namespace {

/// The q-quantile of `values` (`values` is reordered).
double Quantile(std::vector<double>& values, double q) {
  const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[static_cast<std::size_t>(k)];
}

struct Box2 {
  double angle = 0.0;  ///< [rad] direction of the first side in the plane basis
  double lo_x = 0, hi_x = 0, lo_y = 0, hi_y = 0;  ///< [m] extents in the rotated basis
  int support = 0;
};

/// The rectangle with sides along `angle` that the contour spans (robust
/// quantiles, so a spur does not stretch it), and how many points lie on it.
Box2 Hypothesis(const std::vector<Eigen::Vector2d>& pts, double angle, double tol) {
  const double c = std::cos(angle), s = std::sin(angle);
  std::vector<double> xs(pts.size()), ys(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    xs[i] = c * pts[i].x() + s * pts[i].y();
    ys[i] = -s * pts[i].x() + c * pts[i].y();
  }
  Box2 b;
  b.angle = angle;
  // The quantiles reorder a copy; the support below pairs xs[i] with ys[i].
  std::vector<double> order(xs);
  b.lo_x = Quantile(order, 0.02);
  b.hi_x = Quantile(order, 0.98);
  order = ys;
  b.lo_y = Quantile(order, 0.02);
  b.hi_y = Quantile(order, 0.98);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double dx = std::min(std::abs(xs[i] - b.lo_x), std::abs(xs[i] - b.hi_x));
    const double dy = std::min(std::abs(ys[i] - b.lo_y), std::abs(ys[i] - b.hi_y));
    const bool inside_x = xs[i] > b.lo_x - tol && xs[i] < b.hi_x + tol;
    const bool inside_y = ys[i] > b.lo_y - tol && ys[i] < b.hi_y + tol;
    if ((dx < tol && inside_y) || (dy < tol && inside_x)) ++b.support;
  }
  return b;
}

}  // namespace

std::array<Eigen::Vector3d, 4> Rectangle::Corners() const {
  return {center - half_u * u - half_v * v, center + half_u * u - half_v * v,
          center + half_u * u + half_v * v, center - half_u * u + half_v * v};
}

bool Rectangle::Contains(const Eigen::Vector3d& p, double plane_tol, double margin) const {
  const Eigen::Vector3d r = p - center;
  return std::abs(r.dot(normal)) <= plane_tol && std::abs(r.dot(u)) <= half_u + margin &&
         std::abs(r.dot(v)) <= half_v + margin;
}

std::vector<Rectangle> FitRectangles(const std::vector<PlaneSegment>& segments, const Intrinsics& K,
                                     const RectangleOptions& options) {
  std::vector<Rectangle> out;
  std::mt19937_64 rng(options.seed);
  for (std::size_t si = 0; si < segments.size(); ++si) {
    const PlaneSegment& seg = segments[si];
    const Eigen::Vector3d n = seg.coefficients.head<3>();
    const double d = seg.coefficients[3];
    if (seg.mask.empty() || !(n.norm() > 0.5)) continue;

    // Traced inside the segment's bounding box: the same contours in the
    // same order, without copying and scanning the whole frame.
    const cv::Rect box = cv::boundingRect(seg.mask);
    if (box.empty()) continue;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(cv::Mat(seg.mask, box), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, box.tl());
    if (contours.empty()) continue;
    const auto& contour = *std::max_element(contours.begin(), contours.end(), [](const auto& a, const auto& b) {
      return a.size() < b.size();
    });
    if (contour.size() < 20) continue;

    // Contour pixels back-projected onto the plane (ray ∩ plane), which works
    // at the rim where depth readings are missing or mixed.
    const Eigen::Vector3d e1 = n.unitOrthogonal();
    const Eigen::Vector3d e2 = n.cross(e1);
    const Eigen::Vector3d origin = -d * n;
    const std::size_t step = std::max<std::size_t>(1, contour.size() / static_cast<std::size_t>(options.max_contour_points));
    std::vector<Eigen::Vector2d> pts;
    for (std::size_t i = 0; i < contour.size(); i += step) {
      const Eigen::Vector3d ray = K.Ray(contour[i].x, contour[i].y);
      const double denom = n.dot(ray);
      if (std::abs(denom) < 0.05) continue;  // grazing: the intersection is meaningless
      const double t = -d / denom;
      if (!(t > 0.0)) continue;
      const Eigen::Vector3d p = t * ray - origin;
      pts.emplace_back(p.dot(e1), p.dot(e2));
    }
    if (pts.size() < 20) continue;

    // RANSAC over side directions: two contour points a few steps apart give
    // a local tangent, which on a straight side is that side's direction.
    Box2 best;
    best.support = -1;
    std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
    const std::size_t gap = std::max<std::size_t>(3, pts.size() / 40);
    for (int it = 0; it < options.iterations; ++it) {
      const std::size_t i = pick(rng);
      const Eigen::Vector2d t = pts[(i + gap) % pts.size()] - pts[i];
      if (t.norm() < 1e-4) continue;
      // Directions modulo 90°: a rectangle has the same sides either way.
      double angle = std::fmod(std::atan2(t.y(), t.x()) + 2.0 * M_PI, M_PI / 2.0);
      const Box2 b = Hypothesis(pts, angle, options.tolerance);
      if (b.support > best.support) best = b;
    }
    if (best.support < 0) continue;
    // Local refinement of the winning direction.
    for (double delta = -0.02; delta <= 0.0201; delta += 0.005) {
      const Box2 b = Hypothesis(pts, best.angle + delta, options.tolerance);
      if (b.support > best.support) best = b;
    }
    const double support = static_cast<double>(best.support) / static_cast<double>(pts.size());
    const double size_x = best.hi_x - best.lo_x, size_y = best.hi_y - best.lo_y;
    if (support < options.min_support) continue;
    if (std::min(size_x, size_y) < options.min_side || std::max(size_x, size_y) > options.max_side) continue;

    const double c = std::cos(best.angle), s = std::sin(best.angle);
    Rectangle r;
    r.normal = n;
    r.u = (c * e1 + s * e2).normalized();
    r.v = n.cross(r.u);
    const double mx = 0.5 * (best.lo_x + best.hi_x), my = 0.5 * (best.lo_y + best.hi_y);
    r.center = origin + (mx * c - my * s) * e1 + (mx * s + my * c) * e2;
    r.half_u = 0.5 * size_x;
    r.half_v = 0.5 * size_y;
    r.support = support;
    r.segment = static_cast<int>(si);
    out.push_back(r);
  }
  return out;
}

}  // namespace gkplan::perception
