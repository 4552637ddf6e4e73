// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/bridge/dds_world.h"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

namespace gkplan::bridge {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(std::chrono::nanoseconds d) { return std::chrono::duration<double>(d).count(); }

std::chrono::nanoseconds Left(Clock::time_point deadline) {
  const auto left = deadline - Clock::now();
  return left > std::chrono::nanoseconds(0) ? std::chrono::duration_cast<std::chrono::nanoseconds>(left)
                                            : std::chrono::nanoseconds(0);
}

/// After an unsettled ee_state for the command, how long a settled one is
/// still awaited before the unsettled one is accepted.
constexpr std::chrono::milliseconds kSettleGrace{3000};

}  // namespace

executive::WorldObservation ToWorldObservation(const dds::Observation& observation) {
  executive::WorldObservation out;
  out.vertices.reserve(observation.markers.size());
  for (const dds::MarkerObservation& marker : observation.markers) {
    out.vertices.push_back({marker.vertex_id, marker.pose.isometry(), marker.visible});
  }
  return out;
}

DdsWorld::DdsWorld(const dds::Participant& participant, DdsWorldOptions options)
    : options_(std::move(options)), commands_(participant), states_(participant), observations_(participant) {}

std::chrono::nanoseconds DdsWorld::Slice(std::chrono::nanoseconds wait) const {
  if (options_.stop != nullptr && options_.stop->load()) throw executive::WorldError("stopped (SIGTERM)");
  return std::min<std::chrono::nanoseconds>(wait, std::chrono::milliseconds(100));
}

void DdsWorld::DrainStates() {
  while (auto state = states_.Take()) state_ = std::move(*state);
}

void DdsWorld::DrainObservations(std::chrono::nanoseconds first_wait) {
  if (auto first = observations_.Take(first_wait)) observation_ = std::move(*first);
  while (auto next = observations_.Take()) observation_ = std::move(*next);
}

executive::WorldObservation DdsWorld::Compose(std::uint64_t seq) const {
  executive::WorldObservation out = ToWorldObservation(*observation_);
  out.seq = seq;
  if (state_) {
    out.X_WE = state_->hand_pose.isometry();
    out.grasped = state_->grasped;
  } else {
    // No ee_state yet: the hand is where the grasp vertex is seen, or was.
    out.X_WE = options_.X_W_hand_start;
    for (const executive::VertexObservation& v : out.vertices) {
      if (v.id == options_.hand_vertex && v.visible) out.X_WE = v.X_WV;
    }
    out.grasped = true;
  }
  return out;
}

executive::WorldObservation DdsWorld::Observe() {
  DrainStates();
  const Clock::time_point first_deadline = Clock::now() + options_.first_observation_timeout;
  while (!observation_ && Left(first_deadline) > std::chrono::nanoseconds(0)) {
    DrainObservations(Slice(Left(first_deadline)));
  }
  DrainObservations(std::chrono::nanoseconds(0));
  if (!observation_) {
    throw executive::WorldError(fmt::format("no observation on {} within {:.1f} s (is gkplan-perception running in this "
                                       "DDS domain?)",
                                       dds::ObservationTopic::kName, Seconds(options_.first_observation_timeout)));
  }
  DrainStates();
  const Clock::time_point state_deadline = Clock::now() + options_.first_state_timeout;
  while (!state_ && Left(state_deadline) > std::chrono::nanoseconds(0)) {
    if (auto state = states_.Take(Slice(Left(state_deadline)))) state_ = std::move(*state);
  }
  DrainStates();
  return Compose(state_ ? state_->command_seq : 0);
}

executive::WorldObservation DdsWorld::Execute(const executive::EeCommand& command) {
  DrainStates();
  dds::EeCommand msg;
  msg.header = {dds::Time::Now(), options_.frame_id};
  msg.seq = command.seq;
  msg.force = command.force;
  msg.step = command.step;
  if (auto bad = dds::Validate(msg)) {
    throw executive::WorldError(fmt::format("{} seq {}: {}", dds::EeCommandTopic::kName, command.seq, *bad));
  }
  try {
    commands_.Write(msg);
  } catch (const dds::DdsError& e) {
    throw executive::WorldError(fmt::format("{} seq {}: {}", dds::EeCommandTopic::kName, command.seq, e.what()));
  }

  // The ee_state answering this seq (settled, or unsettled after a grace).
  const Clock::time_point deadline = Clock::now() + options_.state_timeout;
  std::optional<dds::EeState> answer;
  std::optional<Clock::time_point> unsettled_since;
  while (true) {
    std::chrono::nanoseconds wait = Left(deadline);
    if (unsettled_since) wait = std::min(wait, Left(*unsettled_since + kSettleGrace));
    if (wait == std::chrono::nanoseconds(0)) break;
    std::optional<dds::EeState> state = states_.Take(Slice(wait));
    if (!state) continue;
    if (state->command_seq != command.seq) continue;
    answer = std::move(*state);
    if (answer->settled) break;
    if (!unsettled_since) unsettled_since = Clock::now();
  }
  if (!answer) {
    throw executive::WorldError(fmt::format("no {} answering ee_command seq {} within {:.1f} s (is gkplan-simworld "
                                       "running in this DDS domain? {} command reader(s) matched)",
                                       dds::EeStateTopic::kName, command.seq, Seconds(options_.state_timeout),
                                       commands_.matched_readers()));
  }
  state_ = std::move(answer);

  // The first observation of a camera frame taken after that state.
  const std::int64_t after = state_->header.stamp.nanoseconds();
  const Clock::time_point obs_deadline = Clock::now() + options_.observation_timeout;
  std::optional<dds::Observation> fresh;
  while (!fresh) {
    const std::chrono::nanoseconds wait = Left(obs_deadline);
    if (wait == std::chrono::nanoseconds(0)) break;
    std::optional<dds::Observation> obs = observations_.Take(Slice(wait));
    if (obs && obs->header.stamp.nanoseconds() > after) fresh = std::move(*obs);
  }
  if (!fresh) {
    throw executive::WorldError(fmt::format("no {} stamped after the ee_state of seq {} ({:.3f} s) within {:.1f} s",
                                       dds::ObservationTopic::kName, command.seq, state_->header.stamp.seconds(),
                                       Seconds(options_.observation_timeout)));
  }
  observation_ = std::move(*fresh);
  return Compose(command.seq);
}

}  // namespace gkplan::bridge
