// SPDX-License-Identifier: Apache-2.0
#include "core/scenarios/world.h"

#include <cmath>

#include "core/gkgraph/gkgraph.h"
#include "core/util/format.h"

namespace gkplan {
namespace {

constexpr const char* kTagFamily = "tag36h11";
constexpr int kTag36h11Codes = 587;
constexpr int kMaxImageSide = 8192;           // [px]
constexpr double kMaxStepsPerCommand = 1e5;   // max_settle_time / time_step
constexpr double kMaxHandStepRatio = 0.5;     // time_step × sqrt(stiffness / mass): explicit spring stays stable

void CheckPositive(double value, const std::string& path) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw InvalidArgument(Format("{}: must be a finite number > 0 (got {})", path, value));
  }
}

void CheckNonNegative(double value, const std::string& path) {
  if (!std::isfinite(value) || value < 0.0) {
    throw InvalidArgument(Format("{}: must be a finite number >= 0 (got {})", path, value));
  }
}

void CheckProbability(double value, const std::string& path) {
  if (!(value >= 0.0 && value <= 1.0)) {
    throw InvalidArgument(Format("{}: {} (expected a number in [0, 1])", path, value));
  }
}

void CheckVertex(const VertexTable& table, const std::string& id, const std::string& path) {
  if (table.Find(id) < 0) throw InvalidArgument(Format("{}: \"{}\" is not a vertex", path, id));
}

void ValidateCamera(const CameraSpec& c) {
  if (c.width <= 0 || c.width > kMaxImageSide) {
    throw InvalidArgument(Format("camera.intrinsics.width: {} (expected 1..{} px)", c.width, kMaxImageSide));
  }
  if (c.height <= 0 || c.height > kMaxImageSide) {
    throw InvalidArgument(Format("camera.intrinsics.height: {} (expected 1..{} px)", c.height, kMaxImageSide));
  }
  CheckPositive(c.fx, "camera.intrinsics.fx");
  CheckPositive(c.fy, "camera.intrinsics.fy");
  if (!std::isfinite(c.cx)) throw InvalidArgument(Format("camera.intrinsics.cx: not finite ({})", c.cx));
  if (!std::isfinite(c.cy)) throw InvalidArgument(Format("camera.intrinsics.cy: not finite ({})", c.cy));
  CheckPositive(c.depth_scale, "camera.intrinsics.depth_scale");
  if (!c.X_WC.matrix().allFinite()) throw InvalidArgument("camera.pose: not finite");
  CheckPositive(c.frame_rate, "camera.frame_rate");
  const DepthNoiseSpec& n = c.noise;
  CheckNonNegative(n.sigma0, "camera.noise.sigma0");
  CheckNonNegative(n.sigma2, "camera.noise.sigma2");
  CheckNonNegative(n.z0, "camera.noise.z0");
  CheckProbability(n.dropout, "camera.noise.dropout");
  CheckProbability(n.min_cos, "camera.noise.min_cos");
  CheckNonNegative(n.min_range, "camera.noise.min_range");
  CheckPositive(n.max_range, "camera.noise.max_range");
  if (n.max_range <= n.min_range) {
    throw InvalidArgument(Format("camera.noise.max_range: {} (expected more than min_range = {})", n.max_range,
                                 n.min_range));
  }
  CheckNonNegative(n.color_sigma, "camera.noise.color_sigma");
}

void ValidatePhysics(const PhysicsSpec& p) {
  CheckNonNegative(p.prismatic.damping, "physics.prismatic.damping");
  CheckNonNegative(p.prismatic.friction, "physics.prismatic.friction");
  CheckNonNegative(p.revolute.damping, "physics.revolute.damping");
  CheckNonNegative(p.revolute.friction, "physics.revolute.friction");
  CheckPositive(p.time_step, "physics.time_step");
  CheckPositive(p.hand_stiffness, "physics.hand_stiffness");
  CheckNonNegative(p.hand_damping, "physics.hand_damping");
  CheckPositive(p.settle_speed, "physics.settle_speed");
  CheckPositive(p.max_settle_time, "physics.max_settle_time");
  if (p.max_settle_time < p.time_step) {
    throw InvalidArgument(Format("physics.max_settle_time: {} s (expected at least one time_step, {} s)",
                                 p.max_settle_time, p.time_step));
  }
  CheckPositive(p.body_mass, "physics.body_mass");
  if (p.max_settle_time / p.time_step > kMaxStepsPerCommand) {
    throw InvalidArgument(Format("physics.time_step: {} s (expected max_settle_time / time_step <= {} steps per "
                                 "command; max_settle_time = {} s)",
                                 p.time_step, kMaxStepsPerCommand, p.max_settle_time));
  }
  const double ratio = p.time_step * std::sqrt(p.hand_stiffness / p.body_mass);
  if (ratio > kMaxHandStepRatio) {
    throw InvalidArgument(Format("physics.time_step: {} s is too long for the hand (time_step x sqrt(hand_stiffness / "
                                 "body_mass) = {}; expected <= {})",
                                 p.time_step, ratio, kMaxHandStepRatio));
  }
  if (!p.gravity.allFinite()) throw InvalidArgument("physics.gravity: not finite");
  CheckNonNegative(p.grasp_break_force, "physics.grasp_break_force");
}

void ValidateGoal(const Goal& goal, const VertexTable& table) {
  if (goal.vertex.empty()) throw InvalidArgument("goal.vertex: empty (expected a vertex id)");
  CheckVertex(table, goal.vertex, "goal.vertex");
  if (goal.kind == Goal::Kind::kDisplacement) {
    CheckPositive(goal.displacement, "goal.displacement");
  } else {
    if (!goal.target.matrix().allFinite()) throw InvalidArgument("goal.target: not finite");
    CheckPositive(goal.position_tolerance, "goal.position_tolerance");
    CheckPositive(goal.orientation_tolerance, "goal.orientation_tolerance");
  }
}

/// X_WC of a camera at `eye` looking at `target`, image up along W +z.
Eigen::Isometry3d LookAtTarget(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

}  // namespace

void ValidateWorld(const WorldSpec& world) {
  const VertexTable table(world.vertices);
  const GkGraph graph(table, world.truth, "truth");
  if (world.grasp_vertex.empty()) throw InvalidArgument("grasp_vertex: empty (expected a vertex id)");
  CheckVertex(table, world.grasp_vertex, "grasp_vertex");
  if (table.vertices()[static_cast<std::size_t>(table.Find(world.grasp_vertex))].fixed) {
    throw InvalidArgument(
        Format("grasp_vertex: \"{}\" is a fixed vertex (expected one the hand can move)", world.grasp_vertex));
  }
  for (std::size_t b = 0; b < world.boxes.size(); ++b) {
    const SceneBox& box = world.boxes[b];
    const std::string path = Format("boxes[{}]", b);
    if (!box.X_WB.matrix().allFinite()) throw InvalidArgument(Format("{}.pose: not finite", path));
    for (int k = 0; k < 3; ++k) {
      if (!(box.size[k] > 0.0) || !std::isfinite(box.size[k])) {
        throw InvalidArgument(Format("{}.size: ({}, {}, {}) (expected three extents > 0 m)", path, box.size.x(),
                                     box.size.y(), box.size.z()));
      }
    }
    if (!box.attached_to.empty()) CheckVertex(table, box.attached_to, path + ".attached_to");
  }
  for (std::size_t m = 0; m < world.markers.size(); ++m) {
    const SceneMarker& marker = world.markers[m];
    const std::string path = Format("markers[{}]", m);
    if (marker.family != kTagFamily) {
      throw InvalidArgument(Format("{}.family: \"{}\" (expected \"{}\")", path, marker.family, kTagFamily));
    }
    if (marker.tag_id < 0 || marker.tag_id >= kTag36h11Codes) {
      throw InvalidArgument(
          Format("{}.tag_id: {} (expected 0..{} for {})", path, marker.tag_id, kTag36h11Codes - 1, kTagFamily));
    }
    CheckPositive(marker.size, path + ".size");
    CheckVertex(table, marker.vertex, path + ".vertex");
  }
  ValidateCamera(world.camera);
  ValidateGoal(world.goal, table);
  ValidatePhysics(world.physics);
}

WorldSpec MakeWorld(const Scenario& scenario) {
  WorldSpec world;
  world.name = scenario.name;
  world.description = scenario.description;
  world.vertices = scenario.problem.vertices;
  world.truth = scenario.problem.candidates.at(scenario.truth);
  world.boxes = scenario.boxes;
  world.markers = scenario.markers;
  world.grasp_vertex =
      scenario.problem.actions.vertex.empty() ? scenario.problem.goal.vertex : scenario.problem.actions.vertex;
  world.goal = scenario.problem.goal;
  // Aim at the middle of the moving vertices, from in front (+x), a little to
  // the robot's left and above, as the perception tests look at a panel.
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  int moving = 0;
  for (const Vertex& v : world.vertices) {
    if (v.fixed) continue;
    target += v.pose.translation();
    ++moving;
  }
  if (moving > 0) target /= moving;
  world.camera.X_WC = LookAtTarget(target + Eigen::Vector3d(1.3, -0.3, 0.3), target);
  world.camera.noise_seed = 1;
  return world;
}

Problem TruthProblem(const WorldSpec& world) {
  Problem problem;
  problem.vertices = world.vertices;
  problem.candidates = {world.truth};
  problem.belief = {1.0};
  problem.goal = world.goal;
  problem.actions.vertex = world.grasp_vertex;
  return problem;
}

}  // namespace gkplan
