// SPDX-License-Identifier: Apache-2.0
// Articulation axes from rectangles and candidate mechanisms from a minimum
// cut of the vertex graph (docs/design.md §7 steps 2, 4–6; paper §V-A).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/gkgraph/types.h"
#include "perception/intrinsics.h"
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
/// rigid; each side is one body (parts of a side the graph leaves apart are
/// joined by rigid edges between their nearest vertices, ids "e<N>" after the
/// graph's). The grasp vertex at p_C `grasp` [m] joins its nearest marker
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

/// The rectangle the grasp at p_C `grasp` [m] lies over (inside its outline
/// grown by options.margin, at most options.grasp_standoff in front of it; the
/// frontmost of several), or -1: the panel the task moves.
int GraspedRectangle(const std::vector<Rectangle>& rects, const Eigen::Vector3d& grasp,
                     const CandidateOptions& options = {});

/// Latched candidates (docs/perception.md "Latches"): when the grasp sits at
/// the free end of a lever, the door may be held by a latch that the lever
/// releases, as a room door's is.
struct LatchOptions {
  bool enabled = true;  ///< look for a lever at the grasp and propose latched candidates
  /// [rad] lever angle past which the latch lets the door's joint move; below
  /// it (from −π) the door's edges are rigid.
  double release = 0.5;
  double lever_travel = 0.8;  ///< [rad] upper limit of the lever's turn (lower 0)
  /// [m] depth pixels this far or more in front of the panel (and at most
  /// CandidateOptions::grasp_standoff) belong to something standing on it,
  /// a handle; nearer ones are the panel and its tags.
  double min_height = 0.015;
  double search_radius = 0.25;  ///< [m] handle pixels are looked for this close to the grasp
  double grasp_gap = 0.03;      ///< [m] the grasp lies within this of the handle's nearest pixel
  double max_width = 0.05;      ///< [m] a lever is narrower than this across its length
  double min_length = 0.05;     ///< [m] a lever reaches at least this far from the grasp to its pivot
  /// A lever is grasped near its free end: the grasp within this fraction of
  /// the handle's length from one end (a bar is grasped in its middle).
  double end_fraction = 0.25;
  int min_pixels = 30;  ///< [px] smaller handle blobs are noise
};

/// A lever handle seen in the depth image, in the camera frame C.
struct Lever {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  ///< p_C [m], the end away from the grasp, on the turning axis
  /// Unit, C: along the panel's normal, signed so that a positive angle moves
  /// the grasped end toward `down` (a lever is pushed down to open).
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double length = 0.0;  ///< [m] pivot to the grasp, along the lever
  double width = 0.0;   ///< [m] across the lever, in the panel's plane
  int rectangle = -1;   ///< the panel it stands on (index into the rectangles)
  int pixels = 0;       ///< [px] depth pixels of the handle
};

/// Looks for a lever at the grasp p_C `grasp` [m] in `depth` (16UC1, the
/// intrinsics' size): the depth pixels standing min_height..grasp_standoff in
/// front of the grasped rectangle (GraspedRectangle) within search_radius of
/// the grasp, the 8-connected blob nearest the grasp (within grasp_gap), its
/// length and width along and across its principal direction in the panel's
/// plane. A lever is narrow (width ≤ max_width), reaches min_length or more
/// past the grasp, and the grasp is at one end (end_fraction); the pivot is
/// the other end. `down_C` (C, need not be unit) is the direction a lever is
/// pushed; when it is nearly along the panel normal (less than half of it
/// in the panel's plane across the lever), the image's down (+y of C) is used.
/// nullopt when there is no grasped rectangle, no handle at the grasp, or the
/// handle is not a lever (e.g. a bar grasped in its middle, a knob).
std::optional<Lever> DetectLever(const cv::Mat& depth, const Intrinsics& K, const std::vector<Rectangle>& rects,
                                 const Eigen::Vector3d& grasp, const Eigen::Vector3d& down_C,
                                 const LatchOptions& latch = {}, const CandidateOptions& options = {});

/// @throws InvalidArgument when latch.release is not in (0, lever_travel] or
///   latch.lever_travel is not in (0, π] (naming the option).
void CheckLatchOptions(const LatchOptions& latch);

/// Adds, before each candidate of `set` (whose grasp edge is "e-grasp"), its
/// latched variant "latched-<name>": the grasp edge becomes the lever, edge
/// "handle", revolute about `lever` (pivot, axis; C, as the set's vertices)
/// with limits [0, latch.lever_travel]; every articulated edge gets two
/// modes, rigid while the handle's coordinate lies in [−π, latch.release],
/// then its joint (the planner's conditional edges, core/gkgraph/types.h).
/// axis_of repeats the plain candidate's axis.
/// @throws InvalidArgument as CheckLatchOptions.
void AddLatchedCandidates(CandidateSet& set, const Lever& lever, const LatchOptions& latch);

/// The all-rigid candidate "locked": the edges of `like`, every one a single
/// rigid mode (a door that does not move at all).
Mechanism LockedCandidate(const Mechanism& like);

}  // namespace gkplan::perception
