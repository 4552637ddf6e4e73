// SPDX-License-Identifier: Apache-2.0
// An in-process simulated world: the TRUE mechanism simulated with core's
// kinematic SIM, observed through a noisy camera that can lose markers. It
// stands in for the robot in tests and in `gkplan episode --world kinematic`.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/gkgraph/gkgraph.h"
#include "core/scenarios/scenarios.h"
#include "core/sim/simulator.h"
#include "robot_bridge/executive/world.h"

namespace gkplan::executive {

/// Vertices hidden from the camera in the observations that answer commands
/// `first` .. `last` (1-based command count; 0 is the observation before any
/// command).
struct Occlusion {
  std::vector<std::string> vertices;
  std::uint64_t first = 0;
  std::uint64_t last = 0;
};

struct KinematicWorldOptions {
  double position_noise = 0.002;     ///< [m] std. dev. per coordinate of each seen vertex
  double orientation_noise = 0.0;    ///< [rad] std. dev. per rotation-vector component
  double hand_position_noise = 0.0;  ///< [m] of the reported end-effector position
  std::uint64_t seed = 1;            ///< the same seed gives the same noise
  std::vector<Occlusion> occlusions;
};

class KinematicWorld final : public World {
 public:
  /// `vertices` hold the true start poses, `truth` the true mechanism over
  /// them, `hand_vertex` the vertex the hand holds (the grasp point).
  /// @throws InvalidArgument for an invalid mechanism (path `truth`), an
  ///   unknown hand or occluded vertex, a negative noise or first > last.
  KinematicWorld(std::vector<Vertex> vertices, Mechanism truth, std::string hand_vertex,
                 KinematicWorldOptions options = {});

  /// The current observation, with the seq of the last command (0 before any).
  WorldObservation Observe() override;
  /// @throws InvalidArgument for a non-finite force or a step that is not > 0.
  WorldObservation Execute(const EeCommand& command) override;

  /// The true state (for tests and reports; the executive never sees it).
  const State& state() const { return x_; }
  std::uint64_t commands() const { return commands_; }

 private:
  WorldObservation Observation(std::uint64_t seq);
  double Gaussian(double sigma);

  VertexTable table_;
  GkGraph graph_;
  int hand_ = -1;
  KinematicWorldOptions options_;
  State x_;
  std::uint64_t commands_ = 0;
  std::uint64_t last_seq_ = 0;  ///< seq of the last command executed
  std::mt19937_64 rng_;
};

/// The world of scenario `s`: its vertices, its true candidate, its action
/// vertex (or goal vertex) in the hand.
KinematicWorld MakeScenarioWorld(const Scenario& s, KinematicWorldOptions options = {});

}  // namespace gkplan::executive
