// SPDX-License-Identifier: Apache-2.0
// DdsWorld: the executive's World (robot_bridge/executive/world.h) over the
// gkplan DDS topics (docs/dds.md), as gkplan-bridge runs it (docs/episode.md).
// Execute writes rt/gkplan/ee_command, waits for the rt/gkplan/ee_state that
// answers its seq, then for the first rt/gkplan/observation stamped after that
// state; Observe takes the newest observation and ee_state.
//
// Frames: the base frame B of the DDS messages is the planning problem's W.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "robot_bridge/dds/topics.h"
#include "robot_bridge/executive/world.h"

namespace gkplan::bridge {

struct DdsWorldOptions {
  /// How long Execute waits for the ee_state answering its command, and then
  /// for an observation after it.
  std::chrono::milliseconds state_timeout{20000};
  std::chrono::milliseconds observation_timeout{10000};
  /// How long Observe waits for the first observation.
  std::chrono::milliseconds first_observation_timeout{30000};
  /// frame_id written on commands (the base frame).
  std::string frame_id = "base";
  /// How long Observe waits for a first ee_state before it does without.
  std::chrono::milliseconds first_state_timeout{2000};
  /// When no ee_state has arrived yet (a world that publishes none before its
  /// first command), Observe reports the hand at this vertex's observed pose,
  /// else at `X_W_hand_start` (the grasp vertex of the candidate set).
  std::string hand_vertex;
  Eigen::Isometry3d X_W_hand_start = Eigen::Isometry3d::Identity();
  /// Set from any thread to abandon a wait: Execute and Observe then throw
  /// WorldError "stopped". nullptr = never. Must outlive the world.
  const std::atomic<bool>* stop = nullptr;
};

/// One bridge to one robot: not thread-safe (the executive calls it from one
/// thread).
class DdsWorld final : public executive::World {
 public:
  /// Creates the writer and readers in `participant`.
  /// @throws dds::DdsError from Cyclone.
  DdsWorld(const dds::Participant& participant, DdsWorldOptions options);

  /// The newest observation (waiting up to first_observation_timeout for the
  /// first), with the newest ee_state's hand pose and seq.
  /// @throws executive::WorldError naming the topic and the wait.
  executive::WorldObservation Observe() override;
  /// @throws executive::WorldError when no ee_state answers `command.seq`, or
  ///   no observation follows it, within the timeouts (naming both), or the
  ///   command cannot be written.
  executive::WorldObservation Execute(const executive::EeCommand& command) override;

  /// ee_command readers matched now (the world's node).
  int matched_command_readers() const { return commands_.matched_readers(); }
  const std::optional<dds::EeState>& last_state() const { return state_; }

 private:
  /// Takes every pending observation; the newest becomes observation_.
  void DrainObservations(std::chrono::nanoseconds first_wait);
  void DrainStates();
  /// Throws WorldError when `stop` is set; else `wait`, capped so that a stop
  /// is noticed within 100 ms.
  std::chrono::nanoseconds Slice(std::chrono::nanoseconds wait) const;
  executive::WorldObservation Compose(std::uint64_t seq) const;

  DdsWorldOptions options_;
  dds::Writer<dds::EeCommandTopic> commands_;
  dds::Reader<dds::EeStateTopic> states_;
  dds::Reader<dds::ObservationTopic> observations_;
  std::optional<dds::EeState> state_;
  std::optional<dds::Observation> observation_;
};

/// WorldObservation from a DDS observation: one vertex per marker (X_WV its
/// pose, visible as sent).
executive::WorldObservation ToWorldObservation(const dds::Observation& observation);

}  // namespace gkplan::bridge
