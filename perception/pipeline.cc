// SPDX-License-Identifier: Apache-2.0
#include "perception/pipeline.h"

#include <algorithm>
#include <set>
#include <sstream>

#include "perception/io.h"

namespace gkplan::perception {

Eigen::Vector3d GraspFromPixel(const Eigen::Vector2d& pixel, const cv::Mat& depth, const Intrinsics& K) {
  const int u = static_cast<int>(std::lround(pixel.x())), v = static_cast<int>(std::lround(pixel.y()));
  std::ostringstream where;
  where << "grasp pixel (" << pixel.x() << ", " << pixel.y() << ")";
  if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) {
    throw InvalidArgument(where.str() + ": outside the " + std::to_string(depth.cols) + "x" +
                          std::to_string(depth.rows) + " image");
  }
  std::vector<uint16_t> values;
  for (int dv = -2; dv <= 2; ++dv) {
    for (int du = -2; du <= 2; ++du) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= depth.cols || vv >= depth.rows) continue;
      if (const uint16_t d = depth.at<uint16_t>(vv, uu)) values.push_back(d);
    }
  }
  if (values.empty()) throw InvalidArgument(where.str() + ": no valid depth within 2 px, expected a pixel on a surface");
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return K.Unproject(pixel.x(), pixel.y(), values[values.size() / 2] * K.depth_scale);
}

Scene PerceiveScene(const cv::Mat& color, const cv::Mat& depth, const Intrinsics& K,
                    const PipelineOptions& options, MarkerTracker* tracker) {
  CheckFrame(color, depth, K);
  Scene r;
  r.markers = tracker ? tracker->Detect(color, options.markers, &K, &depth)
                      : DetectMarkers(color, options.markers, &K, &depth);
  r.segments = SegmentPlanes(depth, K, options.planes);
  // A tag's own few dozen depth pixels give a noisy normal; the plane segment
  // it sits on gives a far better one.
  for (auto& m : r.markers) {
    const cv::Point px(static_cast<int>(std::lround(m.center.x())), static_cast<int>(std::lround(m.center.y())));
    for (const auto& seg : r.segments) {
      if (px.x >= 0 && px.y >= 0 && px.x < seg.mask.cols && px.y < seg.mask.rows && seg.mask.at<uint8_t>(px) &&
          SnapToPlane(m, seg.coefficients, K)) {
        break;
      }
    }
  }
  r.rectangles = FitRectangles(r.segments, K, options.rectangles);
  for (std::size_t i = 0; i < r.rectangles.size(); ++i) {
    for (auto& a : ProposeAxes(r.rectangles[i], static_cast<int>(i), options.axes)) r.axes.push_back(std::move(a));
  }
  return r;
}

PerceptionResult RunPipeline(const cv::Mat& color, const cv::Mat& depth, const Intrinsics& K,
                             const GraspInput& grasp, const PipelineOptions& options, MarkerTracker* tracker) {
  CheckFrame(color, depth, K);
  if (grasp.p_C.has_value() == grasp.pixel.has_value()) {
    throw InvalidArgument("grasp: expected exactly one of a point (X,Y,Z) or a pixel (U,V)");
  }
  if (!(options.locked_prior >= 0.0 && options.locked_prior < 1.0)) {
    throw InvalidArgument("locked_prior: " + std::to_string(options.locked_prior) + ": expected 0 <= p < 1");
  }
  if (options.latch.enabled) CheckLatchOptions(options.latch);  // not only when a lever happens to be seen
  PerceptionResult r;
  r.grasp_C = grasp.p_C ? *grasp.p_C : GraspFromPixel(*grasp.pixel, depth, K);
  static_cast<Scene&>(r) = PerceiveScene(color, depth, K, options, tracker);

  std::vector<Vertex> vertices;
  std::set<int> seen;
  for (const auto& m : r.markers) {
    if (!m.X_CM || !seen.insert(m.id).second) {
      r.warnings.push_back("tag" + std::to_string(m.id) + ": seen more than once, keeping the first");
      continue;
    }
    Vertex v;
    v.id = "tag" + std::to_string(m.id);
    v.pose = *m.X_CM;
    vertices.push_back(v);
  }
  if (vertices.empty()) r.warnings.push_back("no markers found: no vertices to build mechanisms on");
  if (r.rectangles.empty()) r.warnings.push_back("no rectangles found: no axes to propose");

  CandidateSet set = BuildCandidates(vertices, r.rectangles, r.axes, r.grasp_C, options.candidates);
  if (!set.candidates.empty() &&
      std::none_of(set.vertices.begin(), set.vertices.end(), [](const Vertex& v) { return v.fixed; })) {
    r.warnings.push_back("no marker is on the fixed side of every candidate: no vertex marked fixed");
  }
  if (set.candidates.empty() && !vertices.empty() && !r.rectangles.empty()) {
    r.warnings.push_back("no axis moves the grasp vertex: no candidates");
    // The usual cause: the grasped panel carries no marker in view, so no cut
    // has a moving marker to hang the grasp on. Say so.
    const int grasped = GraspedRectangle(r.rectangles, r.grasp_C, options.candidates);
    if (grasped >= 0) {
      const Rectangle& rect = r.rectangles[static_cast<std::size_t>(grasped)];
      const bool marked = std::any_of(vertices.begin(), vertices.end(), [&](const Vertex& v) {
        return rect.Contains(v.pose.translation(), options.candidates.plane_tolerance, options.candidates.margin);
      });
      if (!marked) {
        r.warnings.push_back("no marker seen on the grasped panel (rectangle " + std::to_string(grasped) + ", " +
                             std::to_string(vertices.size()) +
                             " markers seen, all off it): expected at least one marker on the part that moves");
      }
    }
  }
  if (!set.candidates.empty()) {
    const Eigen::Vector3d down_C = options.X_WC.linear().transpose() * options.down_W;
    r.lever = DetectLever(depth, K, r.rectangles, r.grasp_C, down_C, options.latch, options.candidates);
    if (r.lever) AddLatchedCandidates(set, *r.lever, options.latch);
  }
  const bool any_rigid = std::any_of(set.candidates.begin(), set.candidates.end(), [](const Mechanism& m) {
    return std::all_of(m.edges.begin(), m.edges.end(), [](const Edge& e) {
      return std::all_of(e.modes.begin(), e.modes.end(),
                         [](const EdgeMode& mode) { return mode.joint.type == JointType::kRigid; });
    });
  });
  const std::size_t movable = set.candidates.size();
  const bool add_locked = options.locked_prior > 0.0 && movable > 0 && !any_rigid;
  if (add_locked) {
    set.candidates.push_back(LockedCandidate(set.candidates.front()));
    set.axis_of.push_back(-1);
  }
  r.axis_of = set.axis_of;

  Problem& p = r.problem;
  p.vertices = std::move(set.vertices);
  for (auto& v : p.vertices) v.pose = options.X_WC * v.pose;  // joints are relative: unchanged
  p.candidates = std::move(set.candidates);
  if (add_locked) {
    p.belief.assign(movable, (1.0 - options.locked_prior) / static_cast<double>(movable));
    p.belief.push_back(options.locked_prior);
  } else {
    p.belief.assign(p.candidates.size(), p.candidates.empty() ? 0.0 : 1.0 / static_cast<double>(p.candidates.size()));
  }
  p.goal.vertex = "grasp";
  p.goal.kind = Goal::Kind::kDisplacement;
  p.goal.displacement = options.displacement;
  p.actions.vertex = "grasp";
  return r;
}

}  // namespace gkplan::perception
