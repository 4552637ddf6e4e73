// SPDX-License-Identifier: Apache-2.0
// Articulation axes from rectangles and candidate mechanisms from a minimum
// cut of the vertex graph (docs/design.md §7 steps 2, 4–6; paper §V-A).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/gkgraph/types.h"
#include "perception/rectangles.h"

namespace gkplan::perception {

struct AxisOptions {
  double prismatic_travel = 0.5;  ///< [m] upper limit of a slide (a rectangle has no depth we could see)
  double revolute_upper = 1.75;   ///< [rad] upper limit of a hinge (about 100°)
};

/// A proposed articulation axis, in the camera frame C.
struct Axis {
  JointType type = JointType::kRevolute;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< unit, C
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       ///< on the axis, C [m]
  double lower = 0.0;  ///< [m or rad]
  double upper = 0.0;  ///< [m or rad]
  int rectangle = 0;   ///< index of the rectangle it came from
  std::string name;    ///< e.g. "rect0-hinge-1" (side k from corner k to k+1), "rect0-slide"
};

/// The paper's 5 axes of a rectangle: a hinge along each side, oriented so
/// that a positive angle swings the opposite side toward the camera (+normal),
/// and a slide along the normal (positive = toward the camera, i.e. pulling out).
std::vector<Axis> ProposeAxes(const Rectangle& rect, int index, const AxisOptions& options = {});

struct CandidateOptions {
  double radius = 0.5;  ///< [m] vertices closer than this are connected (the paper's 50 cm)
  /// [1/m] weight on distance: 2/m makes an edge at the 0.5 m radius e¹ times
  /// cheaper to cut than a coincident pair, so near vertices stay together.
  double alpha = 2.0;
  /// Weight on the kinematic term (cos θ prismatic, sin θ revolute). 1 puts a
  /// fully "kinematic" edge on a par with 0.5 m of distance: neither term
  /// can overrule the labels (fixed / on the rectangle), only settle the
  /// vertices in between.
  double beta = 1.0;
  /// [m] a vertex this close to a rectangle's plane lies on it; small, because a
  /// door panel stands only a few cm in front of its frame.
  double plane_tolerance = 0.01;
  double margin = 0.03;           ///< [m] rectangles grown by this for "on the rectangle"
  /// [m] a grasp up to this far in front of a rectangle (a handle) joins the
  /// nearest marker on the rectangle's moving side rather than the nearest overall.
  double grasp_standoff = 0.15;
  double duplicate_angle = 0.035;  ///< [rad] axes closer than this (and 2 cm) with the same split are one
};

/// The candidate set for a vertex set.
struct CandidateSet {
  std::vector<Vertex> vertices;      ///< the markers, then the grasp vertex
  std::vector<Mechanism> candidates;
  std::vector<int> axis_of;          ///< per candidate, the index into the axes
};

/// For every axis, splits the graph of `markers` (poses X_CV, ids unique) with a
/// minimum cut (Boost Graph, Boykov–Kolmogorov) under the paper's weights
/// w_ij = exp(−(α d_ij + β cos θ)) prismatic, exp(−(α d_ij + β sin θ))
/// revolute. Source: the vertices off the rectangle's plane (the fixed side);
/// sink: the vertices on the rectangle; the cut settles vertices in its plane
/// but outside it. Vertices on the fixed side of every kept candidate get
/// fixed = true (none when there is no candidate). Cut edges get the axis (expressed in
/// the edge's `from` vertex frame, `from` on the fixed side), others are
/// rigid. The grasp vertex at p_C `grasp` [m] joins its nearest marker
/// rigidly — its nearest moving marker when it lies over the rectangle. A
/// grasp over a rectangle (inside it, at most grasp_standoff in front) names
/// the panel to move: only that rectangle's axes are used (the frontmost, if
/// it is over several). Candidates that cannot move the grasp (it hangs on the fixed
/// side) and duplicates are dropped. The graph's edges are the pairs closer
/// than `radius` plus a minimum spanning tree over all pairs (Boost Graph's
/// Kruskal), so that groups farther apart are joined by their shortest link
/// and every vertex is reachable.
/// The grasp vertex gets id "grasp" and the camera's orientation.
/// @throws InvalidArgument when a marker id repeats or is "grasp".
CandidateSet BuildCandidates(const std::vector<Vertex>& markers, const std::vector<Rectangle>& rects,
                             const std::vector<Axis>& axes, const Eigen::Vector3d& grasp,
                             const CandidateOptions& options = {});

}  // namespace gkplan::perception
