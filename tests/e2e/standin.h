// SPDX-License-Identifier: Apache-2.0
// The robot side of an episode played inside a test process with real DDS
// writers: SimWorld (the Bullet truth of a world) answers rt/gkplan/ee_command
// with rt/gkplan/ee_state, every frame publishes rt/gkplan/observation (the
// vertices' true poses: a perfect camera), and the candidate set of the
// scenario goes out once on rt/gkplan/candidates. It plays gkplan-simworld and
// gkplan-perception for the bridge tests.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "core/problem.h"
#include "core/scenarios/world.h"

namespace gkplan::e2e {

class StandInRobot {
 public:
  /// Starts publishing in `domain` with the DDS configuration `config`.
  StandInRobot(std::uint32_t domain, const std::string& config, const WorldSpec& world, const Problem& candidates);
  ~StandInRobot();
  StandInRobot(const StandInRobot&) = delete;
  StandInRobot& operator=(const StandInRobot&) = delete;

  std::uint64_t commands() const { return commands_.load(); }

 private:
  void Loop(std::uint32_t domain, std::string config, WorldSpec world, Problem candidates);

  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> commands_{0};
  std::atomic<bool> ready_{false};
  std::thread thread_;
};

}  // namespace gkplan::e2e
