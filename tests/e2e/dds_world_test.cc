// SPDX-License-Identifier: Apache-2.0
// DdsWorld against real Cyclone DDS writers and readers in this process: the
// ee_state that answers a command, the observation stamped after it, and the
// timeouts' messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "robot_bridge/bridge/dds_world.h"
#include "robot_bridge/dds/topics.h"
#include "tests/e2e/process.h"

namespace gkplan::bridge {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

const std::string kConfig = std::string(GKPLAN_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml";

dds::Observation ObservationAt(dds::Time stamp, double x) {
  dds::Observation obs;
  obs.header = {stamp, "base"};
  dds::MarkerObservation m;
  m.vertex_id = "tag1";
  m.pose.position = {x, 0.0, 0.0};
  obs.markers.push_back(m);
  return obs;
}

DdsWorldOptions Quick() {
  DdsWorldOptions options;
  options.state_timeout = 500ms;
  options.observation_timeout = 500ms;
  options.first_observation_timeout = 500ms;
  options.first_state_timeout = 100ms;
  return options;
}

TEST(DdsWorldTest, NoObservationNamesTheTopic) {
  dds::Participant participant({e2e::FreshDomain(), kConfig});
  DdsWorld world(participant, Quick());
  try {
    world.Observe();
    FAIL() << "expected a WorldError";
  } catch (const executive::WorldError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no observation on rt/gkplan/observation within 0.5 s"));
  }
}

TEST(DdsWorldTest, NoStateAnsweringTheCommandNamesTheSeq) {
  dds::Participant participant({e2e::FreshDomain(), kConfig});
  DdsWorld world(participant, Quick());
  try {
    world.Execute({7, {1.0, 0.0, 0.0}, 0.05});
    FAIL() << "expected a WorldError";
  } catch (const executive::WorldError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no rt/gkplan/ee_state answering ee_command seq 7 within 0.5 s"));
  }
}

TEST(DdsWorldTest, ExecuteTakesTheStateOfItsSeqThenAnObservationAfterIt) {
  dds::Participant participant({e2e::FreshDomain(), kConfig});
  dds::Participant robot_side({participant.domain_id(), kConfig});
  DdsWorld world(participant, Quick());
  dds::Reader<dds::EeCommandTopic> commands(robot_side);
  dds::Writer<dds::EeStateTopic> states(robot_side);
  dds::Writer<dds::ObservationTopic> observations(robot_side);
  ASSERT_TRUE(states.WaitForReaders(1, 10s));
  ASSERT_TRUE(observations.WaitForReaders(1, 10s));
  ASSERT_TRUE(commands.WaitForWriters(1, 10s));

  // A jthread: if Execute throws, the robot thread is joined and the test
  // fails with the exception, instead of std::terminate on a joinable thread.
  std::jthread robot([&] {
    const auto cmd = commands.Take(10s);
    ASSERT_TRUE(cmd.has_value());
    EXPECT_EQ(cmd->seq, 3u);
    EXPECT_EQ(cmd->force, Eigen::Vector3d(0.0, 1.0, 0.0));
    EXPECT_DOUBLE_EQ(cmd->step, 0.02);
    const dds::Time before = dds::Time::Now();
    std::this_thread::sleep_for(2ms);
    // An old answer (another seq), then the answer, stamped after `before`.
    states.Write({{before, "base"}, 2, {}, true, true});
    dds::EeState answer{{dds::Time::Now(), "base"}, 3, {}, true, true};
    answer.hand_pose.position = {0.5, 0.0, 0.0};
    states.Write(answer);
    // A frame taken before the answer is not the answer's observation.
    observations.Write(ObservationAt(before, 1.0));
    std::this_thread::sleep_for(20ms);
    observations.Write(ObservationAt(dds::Time::Now(), 2.0));
  });
  const executive::WorldObservation obs = world.Execute({3, {0.0, 1.0, 0.0}, 0.02});
  robot.join();
  EXPECT_EQ(obs.seq, 3u);
  ASSERT_EQ(obs.vertices.size(), 1u);
  EXPECT_EQ(obs.vertices[0].id, "tag1");
  EXPECT_DOUBLE_EQ(obs.vertices[0].X_WV.translation().x(), 2.0);
  EXPECT_DOUBLE_EQ(obs.X_WE.translation().x(), 0.5);
}

TEST(DdsWorldTest, ObserveWithoutAnyStatePutsTheHandAtTheGraspStart) {
  dds::Participant participant({e2e::FreshDomain(), kConfig});
  dds::Participant robot_side({participant.domain_id(), kConfig});
  DdsWorldOptions options = Quick();
  options.hand_vertex = "grasp";
  options.X_W_hand_start.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  DdsWorld world(participant, options);
  dds::Writer<dds::ObservationTopic> observations(robot_side);
  ASSERT_TRUE(observations.WaitForReaders(1, 10s));
  observations.Write(ObservationAt(dds::Time::Now(), 1.0));
  const executive::WorldObservation obs = world.Observe();
  EXPECT_EQ(obs.seq, 0u);
  EXPECT_TRUE(obs.X_WE.translation().isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
}

}  // namespace
}  // namespace gkplan::bridge
