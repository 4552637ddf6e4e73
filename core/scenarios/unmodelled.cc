// SPDX-License-Identifier: Apache-2.0
// Frames: W the world (the object's front face in the plane x = 0, +x toward
// the robot, z up); i the `from` vertex of an edge, whose frame a joint's
// axis and point are written in.
#include "core/scenarios/unmodelled.h"

#include <cmath>

#include "core/util/format.h"

namespace gkplan {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHingeInset = 0.06;                  // [m]
constexpr double kRunnerTilt = 15.0 * kPi / 180.0;    // [rad]
constexpr double kSlideTravel = 0.5;                  // [m]

const Vertex& VertexOf(const WorldSpec& w, const std::string& id) {
  for (const Vertex& v : w.vertices) {
    if (v.id == id) return v;
  }
  throw InvalidArgument(Format("truth: vertex '{}' not found", id));
}

const Vertex& GraspOf(const WorldSpec& w) { return VertexOf(w, w.grasp_vertex); }

/// Applies `change` to every articulated joint of the truth, with the from
/// vertex's pose X_Wi.
template <typename Change>
void ChangeJoints(WorldSpec* w, Change change) {
  for (Edge& e : w->truth.edges) {
    const Eigen::Isometry3d X_Wi = VertexOf(*w, e.from).pose;
    for (EdgeMode& m : e.modes) {
      if (m.joint.type != JointType::kRigid) change(X_Wi, &m.joint);
    }
  }
}

/// The unit vector in the door's plane (x = const), across the axis, from
/// the hinge toward the grasp.
Eigen::Vector3d Inward(const Eigen::Vector3d& axis_W, const Eigen::Vector3d& point_W, const Eigen::Vector3d& grasp_W) {
  Eigen::Vector3d u = grasp_W - point_W;
  u.x() = 0.0;
  u -= u.dot(axis_W) * axis_W;
  return u.normalized();
}

WorldSpec HingeInset(std::uint64_t seed) {
  WorldSpec w = MakeWorld(MakeScenario("cabinet", seed));
  const Eigen::Vector3d grasp = GraspOf(w).pose.translation();
  ChangeJoints(&w, [&](const Eigen::Isometry3d& X_Wi, Joint* j) {
    const Eigen::Vector3d axis = X_Wi.linear() * j->axis;
    const Eigen::Vector3d point = X_Wi * j->point;
    j->point = X_Wi.inverse() * Eigen::Vector3d(point + kHingeInset * Inward(axis, point, grasp));
  });
  w.name = "cabinet-hinge-inset";
  w.truth.name += "-inset";
  w.description = Format("{} The hinge axis is set {} m in from the door's edge, where no rectangle side lies.",
                         w.description, kHingeInset);
  return w;
}

WorldSpec SlidesSideways(std::uint64_t seed) {
  WorldSpec w = MakeWorld(MakeScenario("cabinet", seed));
  const Eigen::Vector3d grasp = GraspOf(w).pose.translation();
  ChangeJoints(&w, [&](const Eigen::Isometry3d& X_Wi, Joint* j) {
    const Eigen::Vector3d axis = X_Wi.linear() * j->axis;
    const Eigen::Vector3d point = X_Wi * j->point;
    // Away from the handle: toward (and past) the hinge side.
    const Eigen::Vector3d along = -Inward(axis, point, grasp);
    *j = Joint{};
    j->type = JointType::kPrismatic;
    j->axis = X_Wi.linear().transpose() * along;
    j->lower = 0.0;
    j->upper = kSlideTravel;
  });
  w.name = "cabinet-slides-sideways";
  w.truth.name = "slide-sideways";
  w.description = Format("{} The door slides sideways in its own plane, away from its handle, up to {} m, instead.",
                         w.description, kSlideTravel);
  return w;
}

WorldSpec TiltedRunner(std::uint64_t seed) {
  WorldSpec w = MakeWorld(MakeScenario("drawer", seed));
  ChangeJoints(&w, [&](const Eigen::Isometry3d& X_Wi, Joint* j) {
    const Eigen::Vector3d axis = X_Wi.linear() * j->axis;
    // Pitched about the horizontal axis in the front face: out and down.
    const Eigen::Vector3d pitch = axis.cross(Eigen::Vector3d::UnitZ()).normalized();
    const double sign = axis.x() >= 0.0 ? 1.0 : -1.0;
    const Eigen::Vector3d tilted = Eigen::AngleAxisd(-sign * kRunnerTilt, pitch) * axis;
    j->axis = (X_Wi.linear().transpose() * tilted).normalized();
  });
  w.name = "drawer-tilted-runner";
  w.truth.name = "slide-tilted";
  w.description = Format("{} Its runner is tilted {} degrees down as it comes out.", w.description, 15);
  return w;
}

}  // namespace

std::vector<std::string> UnmodelledWorldNames() {
  return {"cabinet-hinge-inset", "cabinet-slides-sideways", "drawer-tilted-runner"};
}

WorldSpec MakeUnmodelledWorld(const std::string& name, std::uint64_t seed) {
  WorldSpec w;
  if (name == "cabinet-hinge-inset") {
    w = HingeInset(seed);
  } else if (name == "cabinet-slides-sideways") {
    w = SlidesSideways(seed);
  } else if (name == "drawer-tilted-runner") {
    w = TiltedRunner(seed);
  } else {
    throw InvalidArgument(Format("world: unknown unmodelled world \"{}\" (expected cabinet-hinge-inset, "
                                 "cabinet-slides-sideways or drawer-tilted-runner)",
                                 name));
  }
  w.camera.noise_seed = seed;
  ValidateWorld(w);
  return w;
}

}  // namespace gkplan
