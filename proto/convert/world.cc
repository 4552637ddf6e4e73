// SPDX-License-Identifier: Apache-2.0
#include "proto/convert/world.h"

#include <algorithm>
#include <cstdint>
#include <utility>

#include "core/util/format.h"
#include "proto/convert/convert.h"

namespace gkplan::convert {
namespace {

std::string Field(const std::string& path, const char* field) {
  return path.empty() ? std::string(field) : Format("{}.{}", path, field);
}

std::string Indexed(const std::string& path, int index) { return Format("{}[{}]", path, index); }

/// Re-throws the core's relative field path with `path.` in front.
template <typename F>
void WithPrefix(const std::string& path, F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    if (path.empty()) throw;
    throw InvalidArgument(Format("{}.{}", path, e.what()));
  }
}

SceneBox BoxFromProto(const v1::Box& msg, const std::string& path) {
  SceneBox box;
  box.name = msg.name();
  if (msg.has_pose()) box.X_WB = PoseFromProto(msg.pose(), Field(path, "pose"));
  box.size = msg.has_size() ? VecFromProto(msg.size()) : Eigen::Vector3d::Zero();
  box.attached_to = msg.attached_to();
  return box;
}

SceneMarker MarkerFromProto(const v1::Marker& msg) {
  SceneMarker marker;
  marker.vertex = msg.vertex();
  marker.tag_id = msg.tag_id();
  marker.size = msg.size();
  if (!msg.family().empty()) marker.family = msg.family();
  return marker;
}

CameraSpec CameraFromProto(const v1::Camera& msg, const std::string& path) {
  CameraSpec camera;
  const v1::CameraIntrinsics& k = msg.intrinsics();
  if (k.width() != 0) camera.width = static_cast<int>(std::min<std::uint32_t>(k.width(), 1u << 30));
  if (k.height() != 0) camera.height = static_cast<int>(std::min<std::uint32_t>(k.height(), 1u << 30));
  camera.fx = k.has_fx() ? k.fx() : 525.0;
  camera.fy = k.has_fy() ? k.fy() : 525.0;
  camera.cx = k.has_cx() ? k.cx() : 0.5 * (camera.width - 1);
  camera.cy = k.has_cy() ? k.cy() : 0.5 * (camera.height - 1);
  if (k.has_depth_scale()) camera.depth_scale = k.depth_scale();
  if (!msg.has_pose()) {
    throw InvalidArgument(Format("{}: missing (expected X_WC, the camera's optical frame in the world)",
                                 Field(path, "pose")));
  }
  camera.X_WC = PoseFromProto(msg.pose(), Field(path, "pose"));
  const v1::DepthNoise& n = msg.noise();
  DepthNoiseSpec& noise = camera.noise;
  noise.enabled = !n.disabled();
  if (n.has_sigma0()) noise.sigma0 = n.sigma0();
  if (n.has_sigma2()) noise.sigma2 = n.sigma2();
  if (n.has_z0()) noise.z0 = n.z0();
  if (n.has_dropout()) noise.dropout = n.dropout();
  if (n.has_min_cos()) noise.min_cos = n.min_cos();
  if (n.has_min_range()) noise.min_range = n.min_range();
  if (n.has_max_range()) noise.max_range = n.max_range();
  if (n.has_color_sigma()) noise.color_sigma = n.color_sigma();
  if (msg.has_frame_rate()) camera.frame_rate = msg.frame_rate();
  camera.noise_seed = msg.noise_seed();
  return camera;
}

void JointPhysicsFromProto(const v1::JointPhysics& msg, JointPhysics* out) {
  if (msg.has_damping()) out->damping = msg.damping();
  if (msg.has_friction()) out->friction = msg.friction();
}

PhysicsSpec PhysicsFromProto(const v1::Physics& msg) {
  PhysicsSpec p;
  JointPhysicsFromProto(msg.prismatic(), &p.prismatic);
  JointPhysicsFromProto(msg.revolute(), &p.revolute);
  if (msg.has_time_step()) p.time_step = msg.time_step();
  if (msg.has_hand_stiffness()) p.hand_stiffness = msg.hand_stiffness();
  if (msg.has_hand_damping()) p.hand_damping = msg.hand_damping();
  if (msg.has_settle_speed()) p.settle_speed = msg.settle_speed();
  if (msg.has_max_settle_time()) p.max_settle_time = msg.max_settle_time();
  if (msg.has_body_mass()) p.body_mass = msg.body_mass();
  if (msg.has_gravity()) p.gravity = VecFromProto(msg.gravity());
  if (msg.has_grasp_break_force()) p.grasp_break_force = msg.grasp_break_force();
  return p;
}

v1::JointPhysics JointPhysicsToProto(const JointPhysics& j) {
  v1::JointPhysics msg;
  msg.set_damping(j.damping);
  msg.set_friction(j.friction);
  return msg;
}

}  // namespace

WorldSpec WorldFromProto(const v1::World& msg, const std::string& path) {
  WorldSpec world;
  world.name = msg.name();
  world.description = msg.description();
  for (int k = 0; k < msg.vertices_size(); ++k) {
    world.vertices.push_back(VertexFromProto(msg.vertices(k), Indexed(Field(path, "vertices"), k)));
  }
  world.truth = MechanismFromProto(msg.truth(), Field(path, "truth"));
  for (int b = 0; b < msg.boxes_size(); ++b) {
    world.boxes.push_back(BoxFromProto(msg.boxes(b), Indexed(Field(path, "boxes"), b)));
  }
  for (const v1::Marker& marker : msg.markers()) world.markers.push_back(MarkerFromProto(marker));
  world.camera = CameraFromProto(msg.camera(), Field(path, "camera"));
  world.grasp_vertex = msg.grasp_vertex();
  world.goal = GoalFromProto(msg.goal(), Field(path, "goal"));
  world.physics = PhysicsFromProto(msg.physics());
  WithPrefix(path, [&] { ValidateWorld(world); });
  return world;
}

v1::World WorldToProto(const WorldSpec& world) {
  v1::World msg;
  msg.set_name(world.name);
  msg.set_description(world.description);
  for (const Vertex& v : world.vertices) *msg.add_vertices() = VertexToProto(v.id, v.pose, v.fixed);
  *msg.mutable_truth() = MechanismToProto(world.truth);
  for (const SceneBox& box : world.boxes) {
    v1::Box* b = msg.add_boxes();
    b->set_name(box.name);
    *b->mutable_pose() = PoseToProto(box.X_WB);
    *b->mutable_size() = VecToProto(box.size);
    b->set_attached_to(box.attached_to);
  }
  for (const SceneMarker& marker : world.markers) {
    v1::Marker* m = msg.add_markers();
    m->set_tag_id(marker.tag_id);
    m->set_family(marker.family);
    m->set_size(marker.size);
    m->set_vertex(marker.vertex);
  }
  const CameraSpec& c = world.camera;
  v1::Camera* camera = msg.mutable_camera();
  v1::CameraIntrinsics* k = camera->mutable_intrinsics();
  k->set_width(static_cast<std::uint32_t>(c.width));
  k->set_height(static_cast<std::uint32_t>(c.height));
  k->set_fx(c.fx);
  k->set_fy(c.fy);
  k->set_cx(c.cx);
  k->set_cy(c.cy);
  k->set_depth_scale(c.depth_scale);
  *camera->mutable_pose() = PoseToProto(c.X_WC);
  v1::DepthNoise* n = camera->mutable_noise();
  n->set_disabled(!c.noise.enabled);
  n->set_sigma0(c.noise.sigma0);
  n->set_sigma2(c.noise.sigma2);
  n->set_z0(c.noise.z0);
  n->set_dropout(c.noise.dropout);
  n->set_min_cos(c.noise.min_cos);
  n->set_min_range(c.noise.min_range);
  n->set_max_range(c.noise.max_range);
  n->set_color_sigma(c.noise.color_sigma);
  camera->set_frame_rate(c.frame_rate);
  camera->set_noise_seed(c.noise_seed);
  msg.set_grasp_vertex(world.grasp_vertex);
  *msg.mutable_goal() = GoalToProto(world.goal);
  const PhysicsSpec& p = world.physics;
  v1::Physics* physics = msg.mutable_physics();
  *physics->mutable_prismatic() = JointPhysicsToProto(p.prismatic);
  *physics->mutable_revolute() = JointPhysicsToProto(p.revolute);
  physics->set_time_step(p.time_step);
  physics->set_hand_stiffness(p.hand_stiffness);
  physics->set_hand_damping(p.hand_damping);
  physics->set_settle_speed(p.settle_speed);
  physics->set_max_settle_time(p.max_settle_time);
  physics->set_body_mass(p.body_mass);
  *physics->mutable_gravity() = VecToProto(p.gravity);
  if (p.grasp_break_force > 0.0) physics->set_grasp_break_force(p.grasp_break_force);
  return msg;
}

WorldSpec ParseWorldJson(const std::string& json, const std::string& what) {
  v1::World msg;
  ParseJson(json, &msg, what);
  return WorldFromProto(msg, "world");
}

}  // namespace gkplan::convert
