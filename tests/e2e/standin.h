// SPDX-License-Identifier: Apache-2.0
// The robot side of an episode played inside a test process with real DDS
// writers: SimWorld (the Bullet truth of a world) answers rt/gkplan/ee_command
// with rt/gkplan/ee_state, every frame publishes rt/gkplan/observation (the
// vertices' true poses: a perfect camera), and the candidate set of the
// scenario goes out once on rt/gkplan/candidates. It plays gkplan-simworld and
// gkplan-perception for the bridge tests.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "core/problem.h"
#include "core/scenarios/world.h"

namespace gkplan::e2e {

/// Faults the stand-in injects into what it publishes on one topic
/// (docs/reliability.md): each sample is dropped, or else held back and sent
/// after the next one (reordered), and sent twice (duplicated), with the
/// given probabilities; every sample waits up to `max_delay` first.
struct TopicFaults {
  double drop = 0.0;       ///< probability in [0, 1]
  double duplicate = 0.0;  ///< probability in [0, 1]
  double reorder = 0.0;    ///< probability in [0, 1]
  std::chrono::milliseconds max_delay{0};
};
struct DdsFaults {
  TopicFaults observation;  ///< rt/gkplan/observation
  TopicFaults ee_state;     ///< rt/gkplan/ee_state
  std::uint64_t seed = 1;   ///< of the fault sequence
};

class StandInRobot {
 public:
  /// Starts publishing in `domain` with the DDS configuration `config`,
  /// injecting `faults` (none by default).
  StandInRobot(std::uint32_t domain, const std::string& config, const WorldSpec& world, const Problem& candidates,
               const DdsFaults& faults = {});
  ~StandInRobot();
  StandInRobot(const StandInRobot&) = delete;
  StandInRobot& operator=(const StandInRobot&) = delete;

  std::uint64_t commands() const { return commands_.load(); }
  /// Samples dropped, duplicated and reordered so far, over both topics.
  std::uint64_t dropped() const { return dropped_.load(); }
  std::uint64_t duplicated() const { return duplicated_.load(); }
  std::uint64_t reordered() const { return reordered_.load(); }

 private:
  void Loop(std::uint32_t domain, std::string config, WorldSpec world, Problem candidates, DdsFaults faults);

  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> commands_{0};
  std::atomic<std::uint64_t> dropped_{0}, duplicated_{0}, reordered_{0};
  std::atomic<bool> ready_{false};
  std::thread thread_;
};

}  // namespace gkplan::e2e
