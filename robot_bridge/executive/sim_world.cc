// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/sim_world.h"

#include <set>
#include <utility>

#include "core/gkgraph/types.h"
#include "core/util/format.h"
#include "robot_bridge/reach/arm_reachability.h"

namespace gkplan::executive {

SimWorldAdapterOptions WorldVertexNames(const WorldSpec& world) {
  SimWorldAdapterOptions o;
  for (const SceneMarker& m : world.markers) o.marker_vertices.emplace(m.tag_id, m.vertex);
  o.grasp_vertex = world.grasp_vertex;
  return o;
}

SimWorldAdapterOptions PerceptionVertexNames(const WorldSpec& world) {
  SimWorldAdapterOptions o;
  for (const SceneMarker& m : world.markers) o.marker_vertices.emplace(m.tag_id, Format("tag{}", m.tag_id));
  o.grasp_vertex = "grasp";
  return o;
}

SimWorldAdapter::SimWorldAdapter(simworld::SimWorld& world, SimWorldAdapterOptions options)
    : world_(world), options_(std::move(options)) {
  if (options_.grasp_vertex.empty()) throw InvalidArgument("grasp_vertex: empty (expected the problem's vertex id)");
  for (const auto& [tag, id] : options_.marker_vertices) {
    if (id.empty()) throw InvalidArgument(Format("marker_vertices[{}]: empty vertex id", tag));
  }
  if (!options_.X_EG.matrix().allFinite()) throw InvalidArgument("X_EG: not finite");
}

WorldObservation SimWorldAdapter::Observe() { return Sense(world_.ee_state().sequence); }

WorldObservation SimWorldAdapter::Execute(const EeCommand& command) {
  simworld::EeCommand c;
  c.sequence = command.seq;
  c.force = command.force;
  c.step = command.step;
  try {
    world_.Execute(c);
  } catch (const InvalidArgument& e) {
    throw WorldError(Format("the simulated world refused command {}: {}", command.seq, e.what()));
  }
  return Sense(command.seq);
}

WorldObservation SimWorldAdapter::Sense(std::uint64_t seq) {
  const simworld::RgbdFrame frame = world_.Render(options_.first_frame + frames_);
  ++frames_;
  detections_ = perception::DetectMarkers(frame.color, options_.markers, &frame.K, &frame.depth);

  const simworld::EeState& ee = world_.ee_state();
  WorldObservation z;
  z.seq = seq;
  z.grasped = ee.grasped;
  z.X_WE = ee.X_WE * options_.X_EG;
  std::set<std::string> seen;
  if (z.grasped) {
    // The arm's encoders, not the camera, say where the grasp vertex is.
    z.vertices.push_back({options_.grasp_vertex, z.X_WE, true});
    seen.insert(options_.grasp_vertex);
  }
  for (const perception::MarkerDetection& d : detections_) {
    const auto it = options_.marker_vertices.find(d.id);
    if (it == options_.marker_vertices.end() || !d.X_CM) continue;
    if (options_.require_depth && !d.depth_refined) continue;
    if (!seen.insert(it->second).second) continue;  // a repeated id, or the held grasp vertex
    z.vertices.push_back({it->second, frame.X_WC * *d.X_CM, true});
  }
  for (const auto& [tag, id] : options_.marker_vertices) {
    if (seen.insert(id).second) z.vertices.push_back({id, Eigen::Isometry3d::Identity(), false});
  }
  if (seen.insert(options_.grasp_vertex).second) {
    z.vertices.push_back({options_.grasp_vertex, Eigen::Isometry3d::Identity(), false});
  }
  return z;
}

PerceivedProblem PerceiveProblem(const simworld::SimWorld& world, const PerceiveOptions& options) {
  const simworld::RgbdFrame frame = world.Render(options.frame);
  const WorldSpec& spec = world.world_for_tests();
  perception::PipelineOptions pipeline = options.pipeline;
  pipeline.X_WC = frame.X_WC;
  if (spec.goal.kind == Goal::Kind::kDisplacement) pipeline.displacement = spec.goal.displacement;
  // The hand holds the grasp vertex: its position is where the operator
  // asked to grasp, in the camera frame.
  const Eigen::Isometry3d X_WE = world.ee_state().X_WE;
  perception::GraspInput grasp;
  grasp.p_C = frame.X_WC.inverse() * X_WE.translation();
  const perception::PerceptionResult r = perception::RunPipeline(frame.color, frame.depth, frame.K, grasp, pipeline);

  PerceivedProblem out;
  out.problem = r.problem;
  out.warnings = r.warnings;
  out.markers = static_cast<int>(r.markers.size());
  out.rectangles = static_cast<int>(r.rectangles.size());
  out.observe = PerceptionVertexNames(spec);
  out.observe.markers = pipeline.markers;
  out.observe.first_frame = options.frame + 1;
  for (const Vertex& v : out.problem.vertices) {
    if (v.id == out.problem.actions.vertex) out.observe.X_EG = X_WE.inverse() * v.pose;
  }
  return out;
}

Eigen::Isometry3d HandInGraspFrame(const SimWorldAdapterOptions& options) {
  return options.X_EG.inverse() * reach::HandPoseAtGrasp(Eigen::Isometry3d::Identity());
}

}  // namespace gkplan::executive
