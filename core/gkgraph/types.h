// SPDX-License-Identifier: Apache-2.0
// Plain value types of the Generalized Kinematic Graph (paper §III, docs/design.md §3).
//
// Frame notation: X_AB is the pose of frame B measured in frame A; W is the
// world. p_A is a point expressed in frame A. All lengths in metres, angles in
// radians.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gkplan {

/// Bad input from a caller. The message names the field path, the value and
/// what was expected, e.g.
/// `candidates[2].edges[0].modes[0].joint.axis: not a unit vector (|axis| = 0)`.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A well-formed request for something this build lacks (a simulator backend
/// that was not compiled in). The message names the field and what is there.
class Unimplemented : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class JointType { kRigid, kPrismatic, kRevolute };

/// A joint between the `from` vertex i and the `to` vertex j of an edge,
/// expressed in vertex i's frame.
struct Joint {
  JointType type = JointType::kRigid;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  ///< unit, in frame i
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< revolute: a point on the axis, frame i [m]
  double lower = 0.0;  ///< limit on the joint coordinate [m or rad]
  double upper = 0.0;  ///< limit on the joint coordinate [m or rad]
};

/// "The joint coordinate of edge `edge` lies in [lower, upper]".
struct Condition {
  std::string edge;
  double lower = 0.0;
  double upper = 0.0;
};

/// One mode of a state-dependent edge: applies when every condition holds.
struct EdgeMode {
  std::vector<Condition> when;
  Joint joint;
};

struct Edge {
  std::string id;
  std::string from;
  std::string to;
  /// Ordered; the first mode whose conditions all hold applies.
  std::vector<EdgeMode> modes;
  /// X_ij at joint coordinate 0; absent = the relative pose in the problem's
  /// vertices.
  std::optional<Eigen::Isometry3d> reference;
};

struct Vertex {
  std::string id;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< X_WV
  bool fixed = false;  ///< attached to the world
};

/// A candidate mechanism θ: a full set of edges over the problem's vertices.
struct Mechanism {
  std::string name;
  std::vector<Edge> edges;
};

/// The GK-Graph state x: X_WV of every vertex, in the problem's vertex order.
using State = std::vector<Eigen::Isometry3d>;

}  // namespace gkplan
