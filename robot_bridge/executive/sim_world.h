// SPDX-License-Identifier: Apache-2.0
// The executive's World (world.h) over the simulated world of
// robot_bridge/simworld (the Bullet truth and the synthetic RGB-D camera),
// observed through the real perception: every observation renders a frame
// and detects the markers in it with perception/markers.h, as a robot's
// camera node does, so sightings carry the detector's noise and the scene's
// occlusions. And the planning problem perceived from a frame of it
// (perception/pipeline.h). docs/executive.md, "On the simulated world".
//
// Frames: W the world; C the camera's optical frame (X_WC from the world's
// camera); E the hand as SimWorld reports it (the world's grasp vertex frame);
// G the grasp vertex's frame in the executive's problem.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/problem.h"
#include "core/scenarios/world.h"
#include "perception/markers.h"
#include "perception/pipeline.h"
#include "robot_bridge/executive/world.h"
#include "robot_bridge/simworld/world.h"

namespace gkplan::executive {

struct SimWorldAdapterOptions {
  /// The problem's vertex id for each tag id; detections of other tags are
  /// left out (markers of other objects).
  std::map<int, std::string> marker_vertices;
  /// The problem's id of the grasp vertex: while the hand holds it, its pose
  /// is the hand's (X_WE · X_EG), never a camera sighting.
  std::string grasp_vertex;
  /// The problem's grasp frame G in the hand frame E. Identity when the
  /// problem uses the world's own vertices; perception gives its grasp vertex
  /// the camera's orientation, so a perceived problem needs the offset
  /// (PerceiveProblem fills it).
  Eigen::Isometry3d X_EG = Eigen::Isometry3d::Identity();
  /// The detector, as the perception node runs it.
  perception::MarkerOptions markers;
  /// Leave out detections whose pose could not be refined with the depth
  /// image: their image-only pose assumes `markers.tag_size` for every tag,
  /// and the bundled tags are 5-8 cm.
  bool require_depth = true;
  /// Index of the first frame rendered (frame k draws the camera noise from
  /// (camera.noise_seed, k)); each observation takes the next.
  std::uint64_t first_frame = 1;
};

/// Options naming the vertices as `world` does (markers[k].vertex,
/// grasp_vertex): for problems over the world's own vertices, e.g. a bundled
/// scenario's candidate set.
SimWorldAdapterOptions WorldVertexNames(const WorldSpec& world);

/// Options naming the vertices as perception does ("tag<N>" for tag N,
/// "grasp"), with X_EG identity.
SimWorldAdapterOptions PerceptionVertexNames(const WorldSpec& world);

/// executive::World over a SimWorld. Observe() and Execute() each render
/// one frame and detect its markers; a marker that is out of view, hidden
/// behind a part or seen too obliquely to be detected is reported with
/// visible = false. The hand's pose (X_WE · X_EG) is the grasp vertex's while
/// grasped, and WorldObservation::X_WE.
class SimWorldAdapter final : public World {
 public:
  /// `world` must outlive the adapter.
  /// @throws InvalidArgument when `options.grasp_vertex` is empty, a marker
  ///   vertex id is empty, or X_EG is not finite.
  SimWorldAdapter(simworld::SimWorld& world, SimWorldAdapterOptions options);

  WorldObservation Observe() override;
  /// @throws WorldError when SimWorld refuses the command (a non-finite force
  ///   or step), naming it.
  WorldObservation Execute(const EeCommand& command) override;

  /// Frames rendered so far.
  std::uint64_t frames() const { return frames_; }
  /// The detections of the last frame (camera frame C), for logs and tests.
  const std::vector<perception::MarkerDetection>& last_detections() const { return detections_; }
  const SimWorldAdapterOptions& options() const { return options_; }

 private:
  WorldObservation Sense(std::uint64_t seq);

  simworld::SimWorld& world_;
  SimWorldAdapterOptions options_;
  std::uint64_t frames_ = 0;
  std::vector<perception::MarkerDetection> detections_;
};

struct PerceiveOptions {
  /// The pipeline's settings; X_WC is taken from the world's camera and the
  /// goal's displacement from the world's goal (when it is a displacement).
  perception::PipelineOptions pipeline;
  std::uint64_t frame = 0;  ///< the frame index rendered for perception
};

struct PerceivedProblem {
  /// Vertices "tag<N>" and "grasp" (X_WV), the candidates, uniform belief,
  /// the world's displacement goal at "grasp".
  Problem problem;
  /// How to observe the world for this problem: perception's names and the
  /// hand-to-grasp offset X_EG.
  SimWorldAdapterOptions observe;
  std::vector<std::string> warnings;  ///< the pipeline's, when there is no candidate
  int markers = 0;                    ///< markers detected in the frame
  int rectangles = 0;                 ///< rectangles fitted
};

/// Runs the whole perception pipeline (RunPipeline) on frame `options.frame`
/// of `world` with the grasp point where the hand holds the world's grasp
/// vertex now: the problem a robot would plan with after one look.
/// A problem without candidates is returned as such, with the warnings.
/// @throws InvalidArgument from the pipeline's options.
PerceivedProblem PerceiveProblem(const simworld::SimWorld& world, const PerceiveOptions& options = {});

/// X_GH: the arm's tool frame (arm_reachability.h, HandPoseAtGrasp) in the
/// problem's grasp frame G, for reach::OffsetReachability: the hand grasps
/// the world's grasp vertex as HandPoseAtGrasp does, and G sits at X_EG.
Eigen::Isometry3d HandInGraspFrame(const SimWorldAdapterOptions& options);

}  // namespace gkplan::executive
