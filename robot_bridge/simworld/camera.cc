// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/simworld/camera.h"

#include <apriltag.h>
#include <tag36h11.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <random>
#include <string>

namespace gkplan::simworld {
namespace {

/// tag36h11 codes rendered by libapriltag itself, so the synthetic markers
/// are exactly what its detector expects.
class TagBook {
 public:
  TagBook() : family_(tag36h11_create(), tag36h11_destroy) {}
  int total_width() const { return family_->total_width; }
  int width_at_border() const { return family_->width_at_border; }
  int ncodes() const { return static_cast<int>(family_->ncodes); }
  /// total_width² cells, row-major, 0 black / 255 white.
  std::vector<uint8_t> Cells(int id) const {
    image_u8_t* im = apriltag_to_image(family_.get(), id);
    std::vector<uint8_t> cells(static_cast<std::size_t>(im->width * im->height));
    for (int r = 0; r < im->height; ++r) {
      for (int c = 0; c < im->width; ++c) cells[static_cast<std::size_t>(r * im->width + c)] = im->buf[r * im->stride + c];
    }
    // libapriltag 3.3 exports no image_u8_destroy; the image and its buffer
    // are two calloc'd blocks.
    std::free(im->buf);
    std::free(im);
    return cells;
  }

 private:
  std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> family_;
};

struct PosedBox {
  Eigen::Matrix3d R_BW;  ///< world → box rotation
  Eigen::Vector3d p_BW;  ///< world origin in the box frame
  Eigen::Matrix3d R_WB;
  Eigen::Vector3d half;  ///< [m]
  double albedo = 0.7;
};

struct PosedMarker {
  Eigen::Isometry3d X_MW;
  Eigen::Vector3d normal_W;
  Eigen::Vector3d origin_W;
  double half_total = 0.0;  ///< [m] half the edge of the white-bordered square
  double cell = 0.0;        ///< [m] one code cell
  std::vector<uint8_t> cells;
};

/// Nearest intersection of the ray o + t d (box frame) with a box, t > 0,
/// and the outward normal there (box frame). Slab method.
bool HitBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& half, double* t_hit,
            Eigen::Vector3d* normal) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  int axis = -1;
  double sign = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (std::abs(o[k]) > half[k]) return false;
      continue;
    }
    double ta = (-half[k] - o[k]) / d[k], tb = (half[k] - o[k]) / d[k];
    double s = -1.0;
    if (ta > tb) {
      std::swap(ta, tb);
      s = 1.0;
    }
    if (ta > t0) {
      t0 = ta;
      axis = k;
      sign = s;
    }
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  if (axis < 0) return false;  // the camera is inside the box
  *t_hit = t0;
  *normal = Eigen::Vector3d::Zero();
  (*normal)[axis] = sign;
  return true;
}

}  // namespace

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

SyntheticCamera::SyntheticCamera(perception::Intrinsics K, CameraNoise noise) : K_(K), noise_(noise) {}

RgbdFrame SyntheticCamera::Render(const Scenario& scenario, const Eigen::Isometry3d& X_WC, std::uint64_t seed) const {
  State x;
  for (const auto& v : scenario.problem.vertices) x.push_back(v.pose);
  return Render(scenario, x, X_WC, seed);
}

RgbdFrame SyntheticCamera::Render(const Scenario& scenario, const State& x, const Eigen::Isometry3d& X_WC,
                                  std::uint64_t seed) const {
  return Render(scenario.problem.vertices, scenario.boxes, scenario.markers, x, X_WC, seed);
}

RgbdFrame SyntheticCamera::Render(const std::vector<Vertex>& vertices, const std::vector<SceneBox>& scene_boxes,
                                  const std::vector<SceneMarker>& scene_markers, const State& x,
                                  const Eigen::Isometry3d& X_WC, std::uint64_t seed) const {
  if (x.size() != vertices.size()) {
    throw InvalidArgument("x: " + std::to_string(x.size()) + " poses, expected one per vertex (" +
                          std::to_string(vertices.size()) + ")");
  }
  auto index_of = [&](const std::string& id, const std::string& where) {
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      if (vertices[i].id == id) return i;
    }
    throw InvalidArgument(where + ": unknown vertex \"" + id + "\"");
  };

  std::vector<PosedBox> boxes;
  for (std::size_t b = 0; b < scene_boxes.size(); ++b) {
    const SceneBox& box = scene_boxes[b];
    Eigen::Isometry3d X_WB = box.X_WB;
    if (!box.attached_to.empty()) {
      const std::size_t i = index_of(box.attached_to, "boxes[" + std::to_string(b) + "].attached_to");
      X_WB = x[i] * vertices[i].pose.inverse() * box.X_WB;
    }
    PosedBox p;
    p.R_WB = X_WB.linear();
    p.R_BW = p.R_WB.transpose();
    p.p_BW = -(p.R_BW * X_WB.translation());
    p.half = 0.5 * box.size;
    p.albedo = 0.55 + 0.1 * static_cast<double>(b % 4);  // neighbouring boxes differ a little
    boxes.push_back(p);
  }

  static const TagBook book;
  std::vector<PosedMarker> markers;
  for (std::size_t m = 0; m < scene_markers.size(); ++m) {
    const SceneMarker& sm = scene_markers[m];
    if (sm.tag_id < 0 || sm.tag_id >= book.ncodes()) {
      throw InvalidArgument("markers[" + std::to_string(m) + "].tag_id: " + std::to_string(sm.tag_id) +
                            ", expected 0.." + std::to_string(book.ncodes() - 1));
    }
    const Eigen::Isometry3d X_WM = x[index_of(sm.vertex, "markers[" + std::to_string(m) + "].vertex")];
    PosedMarker p;
    p.X_MW = X_WM.inverse();
    p.normal_W = X_WM.linear().col(2);
    p.origin_W = X_WM.translation();
    p.cell = sm.size / book.width_at_border();
    p.half_total = 0.5 * p.cell * book.total_width();
    p.cells = book.Cells(sm.tag_id);
    markers.push_back(std::move(p));
  }
  const int W = book.total_width();
  // Albedo of the marker at p_W on its plane, or < 0 when p is outside it.
  auto marker_albedo = [&](const PosedMarker& m, const Eigen::Vector3d& p_W) {
    const Eigen::Vector3d p = m.X_MW * p_W;
    if (std::abs(p.x()) >= m.half_total || std::abs(p.y()) >= m.half_total) return -1.0;
    // Marker x runs along code columns, +y up, so rows count down from +y.
    const int col = std::clamp(static_cast<int>(std::floor(p.x() / m.cell + 0.5 * W)), 0, W - 1);
    const int row = std::clamp(static_cast<int>(std::floor(-p.y() / m.cell + 0.5 * W)), 0, W - 1);
    return m.cells[static_cast<std::size_t>(row * W + col)] ? 0.92 : 0.06;
  };

  RgbdFrame frame;
  frame.K = K_;
  frame.X_WC = X_WC;
  frame.color = cv::Mat(K_.height, K_.width, CV_8UC3);
  frame.depth = cv::Mat::zeros(K_.height, K_.width, CV_16UC1);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);

  const Eigen::Matrix3d R_WC = X_WC.linear();
  const Eigen::Vector3d o_W = X_WC.translation();
  // Rays start at the optical centre; per box, its origin in the box frame.
  std::vector<Eigen::Vector3d> o_B(boxes.size());
  for (std::size_t b = 0; b < boxes.size(); ++b) o_B[b] = boxes[b].R_BW * o_W + boxes[b].p_BW;
  constexpr int kSuper = 3;  // marker pixels are supersampled kSuper² times so tag edges are anti-aliased

  for (int v = 0; v < K_.height; ++v) {
    auto* color = frame.color.ptr<cv::Vec3b>(v);
    auto* depth = frame.depth.ptr<uint16_t>(v);
    for (int u = 0; u < K_.width; ++u) {
      const Eigen::Vector3d d_C((u - K_.cx) / K_.fx, (v - K_.cy) / K_.fy, 1.0);
      const Eigen::Vector3d d_W = R_WC * d_C;
      double best_t = std::numeric_limits<double>::infinity();
      int best = -1;
      Eigen::Vector3d n_B = Eigen::Vector3d::Zero();
      for (std::size_t b = 0; b < boxes.size(); ++b) {
        double t;
        Eigen::Vector3d n;
        if (HitBox(o_B[b], boxes[b].R_BW * d_W, boxes[b].half, &t, &n) && t < best_t) {
          best_t = t;
          best = static_cast<int>(b);
          n_B = n;
        }
      }
      double shade = 0.08;  // background: dark, no reading
      if (best >= 0) {
        const Eigen::Vector3d n_W = boxes[static_cast<std::size_t>(best)].R_WB * n_B;
        const double cos_in = std::abs(n_W.dot(d_W.normalized()));
        const Eigen::Vector3d p_W = o_W + best_t * d_W;
        double albedo = boxes[static_cast<std::size_t>(best)].albedo;
        for (const PosedMarker& m : markers) {
          // Only surfaces in the marker's plane carry it.
          if (std::abs(m.normal_W.dot(p_W - m.origin_W)) > 0.004 || m.normal_W.dot(n_W) < 0.9) continue;
          if (marker_albedo(m, p_W) < 0.0 && (m.X_MW * p_W).head<2>().cwiseAbs().maxCoeff() > m.half_total + 0.01) continue;
          double sum = 0.0;
          int count = 0;
          for (int sv = 0; sv < kSuper; ++sv) {
            for (int su = 0; su < kSuper; ++su) {
              const double uu = u - 0.5 + (su + 0.5) / kSuper, vv = v - 0.5 + (sv + 0.5) / kSuper;
              const Eigen::Vector3d r_W = R_WC * Eigen::Vector3d((uu - K_.cx) / K_.fx, (vv - K_.cy) / K_.fy, 1.0);
              const double denom = m.normal_W.dot(r_W);
              if (std::abs(denom) < 1e-9) continue;
              const Eigen::Vector3d q = o_W + (m.normal_W.dot(m.origin_W - o_W) / denom) * r_W;
              const double a = marker_albedo(m, q);
              sum += a < 0.0 ? albedo : a;
              ++count;
            }
          }
          if (count > 0) albedo = sum / count;
          break;
        }
        shade = albedo * (0.25 + 0.75 * cos_in);  // Lambertian under a light at the camera, plus ambient

        const double z = (best_t * d_C).z();
        bool valid = z >= noise_.min_range && z <= noise_.max_range;
        if (noise_.enabled) {
          valid = valid && cos_in >= noise_.min_cos && uniform(rng) >= noise_.dropout;
        }
        if (valid) {
          double zn = z;
          if (noise_.enabled) zn += (noise_.sigma0 + noise_.sigma2 * (z - noise_.z0) * (z - noise_.z0)) * gauss(rng);
          const double units = std::round(zn / K_.depth_scale);
          depth[u] = static_cast<uint16_t>(std::clamp(units, 0.0, 65535.0));
        }
      }
      double grey = 255.0 * shade;
      if (noise_.enabled) grey += noise_.color_sigma * gauss(rng);
      const auto g = static_cast<uint8_t>(std::clamp(std::round(grey), 0.0, 255.0));
      color[u] = cv::Vec3b(g, g, g);
    }
  }
  return frame;
}

}  // namespace gkplan::simworld
