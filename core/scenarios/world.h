// SPDX-License-Identifier: Apache-2.0
// A simulated world: the core-side twin of gkplan.v1.World (docs/worlds.md).
// One scene for gkplan-simworld: the true mechanism, the geometry the camera
// renders, the camera, the hand's grasp and the physics the Bullet truth
// integrates with. The truth only: no candidate set. Conversion from protobuf
// lives in proto/convert only.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/problem.h"
#include "core/scenarios/scenarios.h"

namespace gkplan {

/// Depth noise of a structured-light sensor: σ(z) = sigma0 + sigma2 (z − z0)²
/// [m], random dropouts, no reading at grazing angles or out of range.
struct DepthNoiseSpec {
  bool enabled = true;
  double sigma0 = 0.0012;    ///< [m] at z0
  double sigma2 = 0.0019;    ///< [1/m] growth with (z − z0)²
  double z0 = 0.4;           ///< [m]
  double dropout = 0.01;     ///< probability that a pixel has no reading, in [0, 1]
  double min_cos = 0.15;     ///< no reading when |cos| of the incidence angle is below, in [0, 1]
  double min_range = 0.4;    ///< [m]
  double max_range = 5.0;    ///< [m]
  double color_sigma = 2.0;  ///< [grey levels] image noise
};

struct CameraSpec {
  int width = 640;              ///< [px]
  int height = 480;             ///< [px]
  double fx = 525.0;            ///< [px]
  double fy = 525.0;            ///< [px]
  double cx = 319.5;            ///< [px]
  double cy = 239.5;            ///< [px]
  double depth_scale = 0.001;   ///< [m per depth unit]
  /// X_WC of the optical frame (z forward, x right, y down).
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  DepthNoiseSpec noise;
  double frame_rate = 30.0;     ///< [Hz]
  std::uint64_t noise_seed = 0;  ///< frame k draws its noise from (noise_seed, k)
};

/// Viscous damping and Coulomb friction of one joint type.
struct JointPhysics {
  double damping = 0.0;   ///< [N s/m] prismatic, [N m s/rad] revolute
  double friction = 0.0;  ///< [N] prismatic, [N m] revolute
};

/// How the Bullet model integrates: the truth of a world and the BULLET SIM
/// backend use the same settings (the backend the defaults).
struct PhysicsSpec {
  JointPhysics prismatic{5.0, 0.5};
  JointPhysics revolute{0.5, 0.01};
  double time_step = 0.002;        ///< [s] fixed physics step
  double hand_stiffness = 1000.0;  ///< [N/m] Cartesian stiffness of the hand
  double hand_damping = 60.0;      ///< [N s/m]
  double settle_speed = 0.001;     ///< [m/s] settled when every vertex stays slower for 10 steps
  double max_settle_time = 2.0;    ///< [s] integration cap per command
  double body_mass = 1.0;          ///< [kg] of each moving body
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< [m/s²] W frame
  double grasp_break_force = 0.0;  ///< [N] the hand lets go above this; 0 = never
};

/// One simulated scene. `vertices` is the start state; `truth` is written
/// exactly as a candidate is.
struct WorldSpec {
  std::string name;
  std::string description;
  std::vector<Vertex> vertices;
  Mechanism truth;
  std::vector<SceneBox> boxes;
  std::vector<SceneMarker> markers;
  CameraSpec camera;
  std::string grasp_vertex;
  Goal goal;
  PhysicsSpec physics;
};

/// Checks everything docs/worlds.md requires of a world.
/// @throws InvalidArgument naming the field path relative to the world (e.g.
///   `truth.edges[1].modes[0].joint.axis: not a unit vector (|axis| = 0)`,
///   `markers[2].vertex: "tag9" is not a vertex`), the value and what was
///   expected: vertex and mechanism errors as in a problem, an unknown or
///   missing grasp vertex, a box attached to an unknown vertex or with a size
///   <= 0, a marker on an unknown vertex, with a negative id, an unknown
///   family or a size <= 0, camera intrinsics <= 0, a noise probability
///   outside [0, 1], non-positive physics settings, or an invalid goal.
void ValidateWorld(const WorldSpec& world);

/// [px] The margin MakeWorld keeps between the image border and what it
/// must show (the grasp, the corners of a tag's white border).
inline constexpr double kViewMargin = 20.0;
/// [px] The shortest projected side of a tag's black square MakeWorld
/// accepts for a tag in view: 2 px per cell of tag36h11's 8-cell square.
inline constexpr double kMinTagPixels = 16.0;

/// What a camera at X_WC sees of `world` (at its start state, with
/// world.camera's intrinsics, occlusion ignored): a tag counts as in view
/// when its face turns toward the camera (cos > 0.3) and the four corners of
/// its white border (10/8 of the black square) project inside the image
/// with kViewMargin.
struct CameraView {
  bool grasp_in_view = false;  ///< the grasp vertex inside the image with kViewMargin
  int fixed_in_view = 0;       ///< tags on fixed vertices in view
  int moving_in_view = 0;      ///< tags on moving vertices in view
  double min_tag_pixels = 0.0;  ///< [px] shortest black-square side of the tags in view (inf: none)
};
CameraView ViewOf(const WorldSpec& world, const Eigen::Isometry3d& X_WC);

/// The world of a bundled scenario: its vertices, its true candidate as the
/// truth, its boxes and markers, the goal vertex as the grasp, default
/// physics, and a camera in front of the object (+x), a little to the
/// robot's left and above, placed so that the grasp and at least one fixed
/// marker are in view and every tag in view spans at least kMinTagPixels
/// (ViewOf): it aims at the middle of the moving vertices or at the midpoint
/// of the grasp and a fixed marker, from 1.37 m or, where that shows no
/// fixed marker, from the nearest distance (0.1 m steps) that does, with
/// the aim that shows most tags. Views that also show a marker of a moving
/// vertex come first (at any distance): without one perception has nothing
/// on the moving part to hang the grasp on.
WorldSpec MakeWorld(const Scenario& scenario);

/// A planning problem over the world's vertices whose only candidate is the
/// truth (belief [1]), with the world's goal and the grasp as action vertex.
Problem TruthProblem(const WorldSpec& world);

}  // namespace gkplan
