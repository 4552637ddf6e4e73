// SPDX-License-Identifier: Apache-2.0
// Robot-side faults (docs/reliability.md): gkplan-bridge against the real
// gkplan-server while the stand-in robot drops, duplicates, reorders and
// delays what it publishes on DDS, and with the bridge killed mid-episode.
// The episode succeeds or stops with a reason (exit 3, the reason in the
// report); it never hangs. (The real robot nodes' faults: node_fault_test.cc.)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/scenarios/world.h"
#include "tests/e2e/fault_stack.h"
#include "tests/e2e/process.h"
#include "tests/e2e/standin.h"

namespace gkplan::e2e {
namespace {

using ::testing::AnyOf;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

struct Stack {
  WorldSpec world;
  Problem candidates;
};

Stack CabinetStack() {
  Scenario s = MakeScenario("cabinet", 3);
  return {MakeWorld(s), s.problem};
}

// Observations are a stream: losing, repeating, reordering and delaying
// some of them changes nothing the bridge decides on (it waits for an
// observation stamped after its command's state); repeated and delayed
// ee_states are matched by command seq.
TEST(DdsFaultTest, ObservationsDroppedDuplicatedReorderedAndDelayedTheCabinetStillOpens) {
  ScratchDir dir;
  Server server(dir.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = CabinetStack();
  DdsFaults faults;
  faults.observation = {0.3, 0.3, 0.3, 20ms};
  faults.ee_state = {0.0, 0.5, 0.0, 20ms};
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates, faults);
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address, dir.path() + "/r"), dir.path(), 300s);
  std::printf("dds faults: %llu dropped, %llu duplicated, %llu reordered over %llu commands\n",
              static_cast<unsigned long long>(robot.dropped()), static_cast<unsigned long long>(robot.duplicated()),
              static_cast<unsigned long long>(robot.reordered()), static_cast<unsigned long long>(robot.commands()));
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_TRUE(ReadEpisode(dir.path() + "/r").success());
  EXPECT_GT(robot.dropped(), 0u);
  EXPECT_GT(robot.duplicated(), 0u);
  EXPECT_GT(robot.reordered(), 0u);
}

// An ee_state that never comes (dropped, or held back behind one that is
// never sent) ends the episode after --state-timeout with WORLD_ERROR naming
// the command, not a hang.
TEST(DdsFaultTest, EeStatesLostTheEpisodeStopsWithTheReasonInsteadOfHanging) {
  ScratchDir dir;
  Server server(dir.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = CabinetStack();
  DdsFaults faults;
  faults.ee_state = {0.5, 0.0, 0.3, 0ms};
  faults.seed = 11;
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates, faults);
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address, dir.path() + "/r", "2"), dir.path(), 300s);
  ASSERT_THAT(run.code, AnyOf(0, 3)) << run.err;
  const v1::Episode episode = ReadEpisode(dir.path() + "/r");
  if (run.code == 3) {
    EXPECT_EQ(episode.stop(), "WORLD_ERROR") << run.err;
    EXPECT_THAT(run.err, HasSubstr("ee_state answering ee_command seq"));
  }
  std::printf("ee_state faults: exit %d, stop %s after %llu commands (%llu dropped)\n", run.code,
              episode.stop().c_str(), static_cast<unsigned long long>(robot.commands()),
              static_cast<unsigned long long>(robot.dropped()));
}

// The bridge killed (SIGKILL) mid-episode and started again: the new one
// reads the candidate set (transient-local) and the last observation and
// finishes the episode from where the door is, or stops with a reason.
TEST(DdsFaultTest, BridgeKilledMidEpisodeTheNextOneFinishesOrStopsWithAReason) {
  ScratchDir dir;
  Server server(dir.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = CabinetStack();
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  {
    Process first(BridgeArgv(domain, server.address, dir.path() + "/r1"), dir.path() + "/b1.out",
                  dir.path() + "/b1.err");
    const auto deadline = std::chrono::steady_clock::now() + 120s;
    while (robot.commands() < 2 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
    ASSERT_GE(robot.commands(), 2u) << first.err();
    first.Kill();
  }
  const std::uint64_t before = robot.commands();
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address, dir.path() + "/r2"), dir.path(), 300s);
  ASSERT_THAT(run.code, AnyOf(0, 3)) << run.err;
  const v1::Episode episode = ReadEpisode(dir.path() + "/r2");
  EXPECT_FALSE(episode.stop().empty());
  std::printf("bridge restart: killed after %llu commands; the second bridge sent %llu more, exit %d, stop %s\n",
              static_cast<unsigned long long>(before), static_cast<unsigned long long>(robot.commands() - before),
              run.code, episode.stop().c_str());
}

}  // namespace
}  // namespace gkplan::e2e
