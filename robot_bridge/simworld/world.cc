// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/simworld/world.h"

#include <cmath>

#include "core/util/format.h"

namespace gkplan::simworld {
namespace {

perception::Intrinsics IntrinsicsOf(const CameraSpec& c) {
  perception::Intrinsics K;
  K.width = c.width;
  K.height = c.height;
  K.fx = c.fx;
  K.fy = c.fy;
  K.cx = c.cx;
  K.cy = c.cy;
  K.depth_scale = c.depth_scale;
  return K;
}

CameraNoise NoiseOf(const DepthNoiseSpec& n) {
  CameraNoise noise;
  noise.enabled = n.enabled;
  noise.sigma0 = n.sigma0;
  noise.sigma2 = n.sigma2;
  noise.z0 = n.z0;
  noise.dropout = n.dropout;
  noise.min_cos = n.min_cos;
  noise.min_range = n.min_range;
  noise.max_range = n.max_range;
  noise.color_sigma = n.color_sigma;
  return noise;
}

/// splitmix64 of (seed, index): neighbouring frames get unrelated noise.
std::uint64_t FrameSeed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace

SimWorld::SimWorld(const WorldSpec& world)
    : world_(world), camera_(IntrinsicsOf(world.camera), NoiseOf(world.camera.noise)) {
  ValidateWorld(world_);
  const VertexTable table(world_.vertices);
  truth_ = std::make_unique<GkGraph>(table, world_.truth, "truth");
  bullet::CheckMechanism(*truth_, "truth");
  physics_ = std::make_unique<bullet::MechanismWorld>(*truth_, table.start_state(), world_.physics);
  grasp_ = table.Find(world_.grasp_vertex);
  ee_.X_WE = physics_->state()[static_cast<std::size_t>(grasp_)];
}

SimWorld::~SimWorld() = default;
SimWorld::SimWorld(SimWorld&&) noexcept = default;
SimWorld& SimWorld::operator=(SimWorld&&) noexcept = default;

EeState SimWorld::Execute(const EeCommand& command) {
  if (!command.force.allFinite()) {
    throw InvalidArgument(Format("force: not finite ({}, {}, {})", command.force.x(), command.force.y(),
                                 command.force.z()));
  }
  if (!std::isfinite(command.step) || command.step <= 0.0) {
    throw InvalidArgument(Format("step: {} (expected a finite number of metres > 0)", command.step));
  }
  if (ee_.grasped) {
    const bullet::PushResult r = physics_->Push(grasp_, command.force, command.step);
    ee_.X_WE = r.X_WG;
    ee_.settled = r.settled;
    if (r.released) {
      // The hand slipped off: it ends where its set point went.
      ee_.grasped = false;
      ee_.X_WE.translation() = r.set_point;
    }
  } else {
    ee_.X_WE.translation() += command.step * command.force;
    ee_.settled = true;
  }
  ee_.sequence = command.sequence;
  ee_.time = physics_->time();
  return ee_;
}

void SimWorld::Regrasp() {
  ee_.grasped = true;
  ee_.X_WE = physics_->state()[static_cast<std::size_t>(grasp_)];
}

RgbdFrame SimWorld::Render(std::uint64_t frame_index) const {
  return camera_.Render(world_.vertices, world_.boxes, world_.markers, physics_->state(), world_.camera.X_WC,
                        FrameSeed(world_.camera.noise_seed, frame_index));
}

double SimWorld::frame_period() const { return 1.0 / world_.camera.frame_rate; }

std::vector<std::string> SimWorld::vertex_ids() const {
  std::vector<std::string> ids;
  for (const Vertex& v : world_.vertices) ids.push_back(v.id);
  return ids;
}

const State& SimWorld::true_state() const { return physics_->state(); }

}  // namespace gkplan::simworld
