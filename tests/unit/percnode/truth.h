// SPDX-License-Identifier: Apache-2.0
// What the perception node tests compare against: the world's truth (its
// marker poses and its door/drawer joint), expressed in the world frame.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/scenarios/world.h"
#include "robot_bridge/dds/messages.h"
#include "robot_bridge/simworld/camera.h"

namespace gkplan::testing {

inline constexpr double kDeg = M_PI / 180.0;
inline constexpr double kMarkerPosition = 0.01;     ///< [m] observed marker vs truth
inline constexpr double kMarkerAngle = 3.0 * kDeg;  ///< [rad]
inline constexpr double kAxisAngle = 5.0 * kDeg;    ///< [rad] proposed vs true joint axis
inline constexpr double kHingeLine = 0.02;          ///< [m] proposed vs true hinge line

/// A joint in W.
struct WorldJointW {
  JointType type = JointType::kRigid;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  ///< unit
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      ///< [m]
};

inline const Vertex* FindVertex(const std::vector<Vertex>& vertices, const std::string& id) {
  for (const Vertex& v : vertices) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

/// The articulated joints of `m` in W, one per articulated mode of an edge
/// from a fixed vertex to a moving one: the door's or drawer's joint (a
/// latched door's hinge is its edges' released mode; its lever, on the
/// door–grasp edge, is not counted). Empty for a locked (all rigid) mechanism.
inline std::vector<WorldJointW> ObjectJoints(const Mechanism& m, const std::vector<Vertex>& vertices) {
  std::vector<WorldJointW> out;
  for (const Edge& e : m.edges) {
    const Vertex* from = FindVertex(vertices, e.from);
    const Vertex* to = FindVertex(vertices, e.to);
    if (from == nullptr || to == nullptr || from->fixed == to->fixed) continue;
    for (const auto& mode : e.modes) {
      const Joint& j = mode.joint;
      if (j.type == JointType::kRigid) continue;
      out.push_back({j.type, (from->pose.linear() * j.axis).normalized(), from->pose * j.point});
    }
  }
  return out;
}

/// Same type, axes within kAxisAngle (either sense), hinge lines within kHingeLine.
inline bool SameJoint(const WorldJointW& a, const WorldJointW& b) {
  if (a.type != b.type) return false;
  if (std::acos(std::min(1.0, std::abs(a.direction.dot(b.direction)))) > kAxisAngle) return false;
  if (a.type == JointType::kPrismatic) return true;
  const Eigen::Vector3d r = b.point - a.point;
  return (r - r.dot(a.direction) * a.direction).norm() < kHingeLine;
}

/// Whether some candidate of `problem` has a joint matching the truth's
/// object joint. nullopt when the truth has none (a locked object).
inline std::optional<bool> ProposesTruth(const WorldSpec& world, const Problem& problem) {
  const std::vector<WorldJointW> want = ObjectJoints(world.truth, world.vertices);
  if (want.empty()) return std::nullopt;
  for (const Mechanism& m : problem.candidates) {
    for (const WorldJointW& got : ObjectJoints(m, problem.vertices)) {
      if (SameJoint(got, want.front())) return true;
    }
  }
  return false;
}

/// The true X_WV of the vertex carrying tag `tag_id`, or nullopt.
inline std::optional<Eigen::Isometry3d> TruePose(const WorldSpec& world, const std::vector<Vertex>& vertices_now,
                                                int tag_id) {
  for (const SceneMarker& m : world.markers) {
    if (m.tag_id != tag_id) continue;
    if (const Vertex* v = FindVertex(vertices_now, m.vertex)) return v->pose;
  }
  return std::nullopt;
}

/// Whether p_W is in the image (10 px margin) and not hidden behind something
/// nearer: the frame's depth there (a 5×5 median) not 2 cm short of p_W's.
inline bool Visible(const Eigen::Vector3d& p_W, const simworld::RgbdFrame& frame) {
  const Eigen::Vector3d p_C = frame.X_WC.inverse() * p_W;
  if (p_C.z() <= 0.1) return false;
  const Eigen::Vector2d uv = frame.K.Project(p_C);
  if (!(uv.x() > 10 && uv.y() > 10 && uv.x() < frame.K.width - 10 && uv.y() < frame.K.height - 10)) return false;
  std::vector<double> z;
  for (int dv = -2; dv <= 2; ++dv) {
    for (int du = -2; du <= 2; ++du) {
      const std::uint16_t d = frame.depth.at<std::uint16_t>(static_cast<int>(uv.y()) + dv, static_cast<int>(uv.x()) + du);
      if (d > 0) z.push_back(d * frame.K.depth_scale);
    }
  }
  if (z.empty()) return true;  // no reading: nothing seen in front of it either
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  return z[z.size() / 2] >= p_C.z() - 0.02;
}

/// Tag ids a detector can be asked to find: the face turns toward the camera
/// (cos > 0.3), and the centre and the four outer corners of the white
/// border (a tag36h11 tag is 10/8 of its black square) are in the image and
/// unoccluded (Visible).
inline std::vector<int> InViewTags(const WorldSpec& world, const std::vector<Vertex>& vertices_now,
                                   const simworld::RgbdFrame& frame) {
  std::vector<int> ids;
  for (const SceneMarker& m : world.markers) {
    const Vertex* v = FindVertex(vertices_now, m.vertex);
    if (v == nullptr) continue;
    const Eigen::Vector3d p_C = frame.X_WC.inverse() * v->pose.translation();
    const Eigen::Vector3d n_C = frame.X_WC.linear().transpose() * v->pose.linear().col(2);
    if (n_C.dot(-p_C.normalized()) < 0.3) continue;
    const double h = 0.5 * m.size * 10.0 / 8.0;
    bool all = Visible(v->pose.translation(), frame);
    for (double sx : {-h, h}) {
      for (double sy : {-h, h}) all = all && Visible(v->pose * Eigen::Vector3d(sx, sy, 0.0), frame);
    }
    if (all) ids.push_back(m.tag_id);
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

/// Every visible marker of `obs` within kMarkerPosition / kMarkerAngle of the
/// truth, and every in-view tag among them.
inline ::testing::AssertionResult ObservationMatches(const dds::Observation& obs, const WorldSpec& world,
                                                     const std::vector<Vertex>& vertices_now,
                                                     const simworld::RgbdFrame& frame) {
  std::vector<int> seen;
  for (const dds::MarkerObservation& m : obs.markers) {
    if (m.vertex_id != "tag" + std::to_string(m.marker_id)) {
      return ::testing::AssertionFailure() << "vertex id " << m.vertex_id << " for marker " << m.marker_id;
    }
    if (!m.visible) continue;
    seen.push_back(m.marker_id);
    const auto truth = TruePose(world, vertices_now, m.marker_id);
    if (!truth) return ::testing::AssertionFailure() << "tag " << m.marker_id << " is not in the world";
    const Eigen::Isometry3d X = m.pose.isometry();
    const double position = (X.translation() - truth->translation()).norm();
    const double angle = Eigen::AngleAxisd(truth->linear().transpose() * X.linear()).angle();
    if (position > kMarkerPosition || angle > kMarkerAngle) {
      return ::testing::AssertionFailure() << "tag " << m.marker_id << ": " << position * 1000 << " mm, "
                                           << angle / kDeg << " deg from the truth";
    }
  }
  for (int id : InViewTags(world, vertices_now, frame)) {
    if (std::find(seen.begin(), seen.end(), id) == seen.end()) {
      return ::testing::AssertionFailure() << "tag " << id << " is in view but was not observed";
    }
  }
  return ::testing::AssertionSuccess();
}

/// The world's vertices at `state`, whose poses follow the order of `ids`
/// (SimWorld's vertex_ids() and true_state()).
inline std::vector<Vertex> VerticesAt(const WorldSpec& world, const std::vector<std::string>& ids,
                                      const State& state) {
  std::vector<Vertex> out = world.vertices;
  for (Vertex& v : out) {
    for (std::size_t i = 0; i < ids.size() && i < state.size(); ++i) {
      if (ids[i] == v.id) v.pose = state[i];
    }
  }
  return out;
}

}  // namespace gkplan::testing
