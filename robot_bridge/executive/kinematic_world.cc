// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/kinematic_world.h"

#include <cmath>
#include <utility>

#include "core/util/format.h"

namespace gkplan::executive {
namespace {

/// Uniform in (0, 1) from the top 53 bits (never 0, so the log below is
/// finite), the same with every standard library.
double Uniform01(std::mt19937_64& rng) { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; }

void CheckNoise(double sigma, const char* path) {
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) {
    throw InvalidArgument(Format("{}: {} (expected a finite standard deviation >= 0)", path, sigma));
  }
}

}  // namespace

KinematicWorld::KinematicWorld(std::vector<Vertex> vertices, Mechanism truth, std::string hand_vertex,
                               KinematicWorldOptions options)
    : table_(vertices), graph_(table_, truth, "truth"), options_(std::move(options)), rng_(options_.seed) {
  hand_ = table_.Find(hand_vertex);
  if (hand_ < 0) throw InvalidArgument(Format("hand_vertex: unknown vertex '{}'", hand_vertex));
  CheckNoise(options_.position_noise, "position_noise");
  CheckNoise(options_.orientation_noise, "orientation_noise");
  CheckNoise(options_.hand_position_noise, "hand_position_noise");
  for (std::size_t k = 0; k < options_.occlusions.size(); ++k) {
    const Occlusion& o = options_.occlusions[k];
    if (o.first > o.last) {
      throw InvalidArgument(Format("occlusions[{}]: first = {} > last = {} (expected first <= last)", k, o.first,
                                   o.last));
    }
    for (std::size_t j = 0; j < o.vertices.size(); ++j) {
      if (table_.Find(o.vertices[j]) < 0) {
        throw InvalidArgument(Format("occlusions[{}].vertices[{}]: unknown vertex '{}'", k, j, o.vertices[j]));
      }
    }
  }
  x_ = table_.start_state();
}

double KinematicWorld::Gaussian(double sigma) {
  if (sigma == 0.0) return 0.0;
  // Box-Muller: portable, unlike std::normal_distribution.
  const double u1 = Uniform01(rng_);
  const double u2 = Uniform01(rng_);
  return sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

WorldObservation KinematicWorld::Observation(std::uint64_t seq) {
  WorldObservation z;
  z.seq = seq;
  for (std::size_t k = 0; k < x_.size(); ++k) {
    VertexObservation v;
    v.id = table_.vertices()[k].id;
    for (const Occlusion& o : options_.occlusions) {
      if (commands_ < o.first || commands_ > o.last) continue;
      for (const std::string& id : o.vertices) v.visible = v.visible && id != v.id;
    }
    // Noise is drawn for hidden vertices too, so that an occlusion does not
    // change the noise of the other vertices.
    const Eigen::Vector3d dp(Gaussian(options_.position_noise), Gaussian(options_.position_noise),
                             Gaussian(options_.position_noise));
    const Eigen::Vector3d dr(Gaussian(options_.orientation_noise), Gaussian(options_.orientation_noise),
                             Gaussian(options_.orientation_noise));
    if (v.visible) {
      v.X_WV = x_[k];
      v.X_WV.translation() += dp;
      if (dr.norm() > 0.0) v.X_WV.linear() = Eigen::AngleAxisd(dr.norm(), dr.normalized()) * x_[k].linear();
    }
    z.vertices.push_back(std::move(v));
  }
  z.X_WE = x_[hand_];
  z.X_WE.translation() += Eigen::Vector3d(Gaussian(options_.hand_position_noise),
                                          Gaussian(options_.hand_position_noise),
                                          Gaussian(options_.hand_position_noise));
  z.grasped = true;
  return z;
}

WorldObservation KinematicWorld::Observe() { return Observation(last_seq_); }

WorldObservation KinematicWorld::Execute(const EeCommand& command) {
  if (!command.force.allFinite()) {
    throw InvalidArgument(Format("force: not finite ({}, {}, {})", command.force.x(), command.force.y(),
                                 command.force.z()));
  }
  if (!(command.step > 0.0) || !std::isfinite(command.step)) {
    throw InvalidArgument(Format("step: {} (expected a finite travel > 0 m)", command.step));
  }
  const std::unique_ptr<Simulator> sim = MakeKinematicSimulator(command.step);
  x_ = sim->Step(graph_, x_, hand_, command.force);
  ++commands_;
  last_seq_ = command.seq;
  return Observation(command.seq);
}

KinematicWorld MakeScenarioWorld(const Scenario& s, KinematicWorldOptions options) {
  const Problem& p = s.problem;
  const std::string& hand = p.actions.vertex.empty() ? p.goal.vertex : p.actions.vertex;
  return KinematicWorld(p.vertices, p.candidates.at(s.truth), hand, std::move(options));
}

}  // namespace gkplan::executive
