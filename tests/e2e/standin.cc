// SPDX-License-Identifier: Apache-2.0
#include "tests/e2e/standin.h"

#include <chrono>
#include <cstdio>
#include <optional>
#include <random>

#include "proto/convert/convert.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/topics.h"
#include "robot_bridge/simworld/world.h"

namespace gkplan::e2e {

StandInRobot::StandInRobot(std::uint32_t domain, const std::string& config, const WorldSpec& world,
                           const Problem& candidates, const DdsFaults& faults) {
  thread_ = std::thread(
      [this, domain, config, world, candidates, faults] { Loop(domain, config, world, candidates, faults); });
  while (!ready_.load()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

StandInRobot::~StandInRobot() {
  stop_.store(true);
  thread_.join();
}

namespace {

/// Sends samples of one topic through TopicFaults.
template <typename Message>
class FaultyChannel {
 public:
  FaultyChannel(const TopicFaults& faults, std::uint64_t seed, std::atomic<std::uint64_t>& dropped,
                std::atomic<std::uint64_t>& duplicated, std::atomic<std::uint64_t>& reordered)
      : faults_(faults), rng_(seed), dropped_(dropped), duplicated_(duplicated), reordered_(reordered) {}

  template <typename Write>
  void Send(const Message& msg, Write&& write) {
    if (faults_.max_delay.count() > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(rng_() % (faults_.max_delay.count() + 1)));
    }
    if (Chance(faults_.drop)) {
      ++dropped_;
      return;
    }
    if (!held_ && Chance(faults_.reorder)) {
      held_ = msg;
      ++reordered_;
      return;
    }
    write(msg);
    if (Chance(faults_.duplicate)) {
      write(msg);
      ++duplicated_;
    }
    if (held_) {
      write(*held_);
      held_.reset();
    }
  }

 private:
  bool Chance(double p) { return p > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < p; }

  TopicFaults faults_;
  std::mt19937_64 rng_;
  std::optional<Message> held_;
  std::atomic<std::uint64_t>& dropped_;
  std::atomic<std::uint64_t>& duplicated_;
  std::atomic<std::uint64_t>& reordered_;
};

}  // namespace

void StandInRobot::Loop(std::uint32_t domain, std::string config, WorldSpec world, Problem candidates,
                        DdsFaults faults) {
  dds::Participant participant({domain, config});
  dds::Writer<dds::CandidatesTopic> sets(participant);
  dds::Writer<dds::ObservationTopic> observations(participant);
  dds::Writer<dds::EeStateTopic> states(participant);
  dds::Reader<dds::EeCommandTopic> commands(participant);
  simworld::SimWorld sim(world);
  const std::vector<std::string> ids = sim.vertex_ids();
  FaultyChannel<dds::Observation> observation_channel(faults.observation, faults.seed, dropped_, duplicated_,
                                                      reordered_);
  FaultyChannel<dds::EeState> state_channel(faults.ee_state, faults.seed + 1, dropped_, duplicated_, reordered_);
  sets.Write(dds::PackCandidateSet(convert::ToProto(candidates), {dds::Time::Now(), "base"}, 1));
  ready_.store(true);

  auto observe = [&] {
    dds::Observation obs;
    obs.header = {dds::Time::Now(), "base"};
    const State& x = sim.true_state();
    for (std::size_t i = 0; i < ids.size(); ++i) {
      dds::MarkerObservation m;
      m.vertex_id = ids[i];
      m.pose = dds::Pose::FromIsometry(x[i]);
      for (int k = 0; k < 6; ++k) m.covariance(k, k) = k < 3 ? 1e-6 : 1e-4;
      obs.markers.push_back(m);
    }
    observation_channel.Send(obs, [&](const dds::Observation& m) { observations.Write(m); });
  };
  auto state = [&](const simworld::EeState& ee) {
    dds::EeState msg;
    msg.header = {dds::Time::Now(), "base"};
    msg.command_seq = ee.sequence;
    msg.hand_pose = dds::Pose::FromIsometry(ee.X_WE);
    msg.grasped = ee.grasped;
    msg.settled = ee.settled;
    state_channel.Send(msg, [&](const dds::EeState& m) { states.Write(m); });
  };
  state(sim.ee_state());
  auto last_start = std::chrono::steady_clock::now();
  while (!stop_.load()) {
    // The start state again until the first command, for readers that join late.
    if (commands_.load() == 0 && std::chrono::steady_clock::now() - last_start > std::chrono::milliseconds(200)) {
      state(sim.ee_state());
      last_start = std::chrono::steady_clock::now();
    }
    if (auto cmd = commands.Take(std::chrono::milliseconds(30))) {
      simworld::EeState ee = sim.Execute({cmd->seq, cmd->force, cmd->step});
      ++commands_;
      state(ee);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    observe();
  }
}

}  // namespace gkplan::e2e
