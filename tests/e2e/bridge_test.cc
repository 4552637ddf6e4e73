// SPDX-License-Identifier: Apache-2.0
// gkplan-bridge as a process against the real gkplan-server process, over
// real Cyclone DDS on loopback, with the robot side (Bullet SimWorld, the
// scenario's candidate set) played in this process by StandInRobot.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "core/scenarios/world.h"
#include "gkplan/v1/episode.pb.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/topics.h"
#include "tests/e2e/process.h"
#include "tests/e2e/standin.h"

namespace gkplan::e2e {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using namespace std::chrono_literals;

const std::string kConfig = std::string(GKPLAN_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml";
const std::string kUrdf = std::string(GKPLAN_SOURCE_DIR) + "/deploy/robots/pr2_arm.urdf";

/// gkplan-server on `port` (0 = a free one).
class Server {
 public:
  Server(const std::string& dir, int port = 0) {
    static int n = 0;
    const std::string stem = dir + "/server" + std::to_string(n++);
    process_ = std::make_unique<Process>(
        std::vector<std::string>{GKPLAN_SERVER_BIN, "--listen", "127.0.0.1:" + std::to_string(port)}, stem + ".out",
        stem + ".err");
    const auto line = process_->StdoutLine("listening on 127.0.0.1:", 60s);
    if (!line) throw std::runtime_error("gkplan-server did not start: " + process_->err());
    port_ = std::stoi(*line);
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  void Kill() { process_->Kill(); }
  std::string log() const { return process_->err(); }

 private:
  std::unique_ptr<Process> process_;
  int port_ = 0;
};

std::vector<std::string> BridgeArgv(std::uint32_t domain, const std::string& servers, const std::string& report,
                                    std::vector<std::string> extra = {}) {
  std::vector<std::string> argv = {GKPLAN_BRIDGE_BIN, "--server", servers, "--domain", std::to_string(domain),
                                   "--dds-config", kConfig, "--report", report, "--robot-urdf", kUrdf,
                                   "--candidates-timeout", "60"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

struct Stack {
  WorldSpec world;
  Problem candidates;
};

Stack ScenarioStack(const std::string& name, std::uint64_t seed) {
  Scenario s = MakeScenario(name, seed);
  return {MakeWorld(s), s.problem};
}

v1::Episode ReadEpisode(const std::string& dir) {
  v1::Episode episode;
  convert::ParseJson(ReadText(dir + "/episode.json"), &episode, dir + "/episode.json");
  return episode;
}

class BridgeTest : public ::testing::Test {
 protected:
  ScratchDir dir_;
};

TEST_F(BridgeTest, CabinetOpensAndEveryStepIsPublished) {
  Server server(dir_.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = ScenarioStack("cabinet", 3);
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  dds::Participant participant({domain, kConfig});
  dds::Reader<dds::EpisodeStatusTopic> statuses(participant);
  const std::string report = dir_.path() + "/report";
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address(), report), dir_.path(), 240s);
  ASSERT_EQ(run.code, 0) << run.err;
  const v1::Episode episode = ReadEpisode(report);
  EXPECT_TRUE(episode.success());
  EXPECT_EQ(episode.stop(), "GOAL_REACHED");
  EXPECT_EQ(static_cast<std::uint64_t>(episode.actions()), robot.commands());
  EXPECT_GE(episode.planning_ms_size(), 1);
  EXPECT_TRUE(episode.true_candidate().empty()) << "the bridge never knows the truth";
  EXPECT_TRUE(std::filesystem::exists(report + "/belief.png"));
  EXPECT_TRUE(std::filesystem::exists(report + "/path.png"));
  // The bridge draws the believed axes only: it does not know the true one.
  const std::string path_svg = ReadText(report + "/path.svg");
  EXPECT_THAT(path_svg, HasSubstr("data-kind=\"believed\""));
  EXPECT_THAT(path_svg, Not(HasSubstr("data-kind=\"true\"")));
  // One status per plan and per step, the last one done and succeeded.
  std::vector<dds::EpisodeStatus> seen;
  while (auto s = statuses.Take(500ms)) seen.push_back(*s);
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(seen.back().done);
  EXPECT_EQ(seen.back().state, dds::EpisodeState::kSucceeded);
  EXPECT_EQ(seen.back().step, episode.actions());
  int steps = 0;
  for (const dds::EpisodeStatus& s : seen) steps += s.message.rfind("step ", 0) == 0 ? 1 : 0;
  EXPECT_EQ(steps, static_cast<int>(episode.actions()));
}

struct Case {
  std::string scenario;
  int seed;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.scenario << " seed " << c.seed; }

class BridgeOpensTest : public ::testing::TestWithParam<Case> {};

TEST_P(BridgeOpensTest, Opens) {
  ScratchDir dir;
  Server server(dir.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = ScenarioStack(GetParam().scenario, GetParam().seed);
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address(), dir.path() + "/r"), dir.path(), 240s);
  EXPECT_EQ(run.code, 0) << run.err;
  EXPECT_TRUE(ReadEpisode(dir.path() + "/r").success());
}

std::vector<Case> OpenCases() {
  std::vector<Case> cases;
  for (const char* name : {"drawer", "cabinet", "latched-door", "fridge"}) {
    for (int seed : {5, 6}) cases.push_back({name, seed});
  }
  // The maybe-locked cabinet when it is not locked.
  for (int seed = 0; seed < 50; ++seed) {
    const Scenario s = MakeScenario("maybe-locked-cabinet", seed);
    if (s.problem.candidates[s.truth].name != "locked") {
      cases.push_back({"maybe-locked-cabinet", seed});
      break;
    }
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Bundled, BridgeOpensTest, ::testing::ValuesIn(OpenCases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string name = info.param.scenario + "_" + std::to_string(info.param.seed);
                           for (char& c : name) c = c == '-' ? '_' : c;
                           return name;
                         });

TEST_F(BridgeTest, MaybeLockedCabinetWhenLockedStopsWithCannotOpen) {
  int seed = -1;
  for (int s = 0; s < 50 && seed < 0; ++s) {
    const Scenario scenario = MakeScenario("maybe-locked-cabinet", s);
    if (scenario.problem.candidates[scenario.truth].name == "locked") seed = s;
  }
  ASSERT_GE(seed, 0);
  Server server(dir_.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = ScenarioStack("maybe-locked-cabinet", seed);
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address(), dir_.path() + "/r"), dir_.path(), 120s);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr("CANNOT_OPEN"));
}

/// The cabinet's world with its door locked (every joint of the truth rigid)
/// and the cabinet's five axes as candidates, none locked (as perception
/// proposes them).
Stack LockedWithoutLockedCandidate() {
  Stack stack = ScenarioStack("cabinet", 1);
  for (Edge& e : stack.world.truth.edges) e.modes = {EdgeMode{{}, Joint{}}};
  stack.world.truth.name = "locked";
  for (const Mechanism& m : stack.candidates.candidates) EXPECT_NE(m.name, "locked");
  return stack;
}

TEST_F(BridgeTest, AxesOnlyOnALockedDoorTheAddedLockedCandidateEndsItAsCannotOpen) {
  Server server(dir_.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = LockedWithoutLockedCandidate();
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address(), dir_.path() + "/r"), dir_.path(), 120s);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr("'locked' added by the bridge"));
  EXPECT_THAT(run.err, HasSubstr("CANNOT_OPEN"));
}

TEST_F(BridgeTest, AxesOnlyOnALockedDoorWithoutTheLockedCandidateIsUnexplained) {
  Server server(dir_.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = LockedWithoutLockedCandidate();
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address(), dir_.path() + "/r", {"--locked-prior", "0"}),
                                 dir_.path(), 120s);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr("UNEXPLAINED"));
}

TEST_F(BridgeTest, LockedCabinetStopsWithCannotOpen) {
  Server server(dir_.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = ScenarioStack("locked-cabinet", 1);
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address(), dir_.path() + "/r"), dir_.path(), 120s);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr("CANNOT_OPEN"));
  // The set carries its own all-rigid candidate (as perception's does): no second one.
  EXPECT_THAT(run.err, HasSubstr("'locked' (all rigid) in the set"));
  EXPECT_THAT(run.err, Not(HasSubstr("added by the bridge")));
  EXPECT_FALSE(ReadEpisode(dir_.path() + "/r").success());
}

TEST_F(BridgeTest, StanceFarBackStopsAsUnreachableNamingThePose) {
  Server server(dir_.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = ScenarioStack("cabinet", 1);
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  const RunResult run = RunToEnd(BridgeArgv(domain, server.address(), dir_.path() + "/r", {"--stance", "2.75,0,3.14159,0.2"}),
                           dir_.path(), 120s);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr("UNREACHABLE"));
  EXPECT_THAT(run.err, HasSubstr("commands the hand to ("));
  EXPECT_THAT(run.err, HasSubstr("from r_shoulder_pan_joint"));
  EXPECT_EQ(robot.commands(), 0u) << "nothing is commanded before the reach check";
  EXPECT_EQ(ReadEpisode(dir_.path() + "/r").stop(), "UNREACHABLE");
}

TEST_F(BridgeTest, FailsOverToTheSecondServerAtOnce) {
  int dead_port = 0;
  {
    Server doomed(dir_.path());
    dead_port = doomed.port();
    doomed.Kill();
  }
  Server live(dir_.path());
  const std::uint32_t domain = FreshDomain();
  const Stack stack = ScenarioStack("drawer", 1);
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  const std::string servers = "127.0.0.1:" + std::to_string(dead_port) + "," + live.address();
  const RunResult run = RunToEnd(BridgeArgv(domain, servers, dir_.path() + "/r", {"--retries", "0"}), dir_.path(), 240s);
  EXPECT_EQ(run.code, 0) << run.err;
}

TEST_F(BridgeTest, ServerKilledAndRestartedMidEpisodeTheBridgeRetries) {
  auto server = std::make_unique<Server>(dir_.path());
  const int port = server->port();
  const std::uint32_t domain = FreshDomain();
  const Stack stack = ScenarioStack("cabinet", 2);
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  dds::Participant participant({domain, kConfig});
  dds::Reader<dds::EpisodeStatusTopic> statuses(participant);
  Process bridge(BridgeArgv(domain, server->address(), dir_.path() + "/r", {"--retries", "10"}),
                 dir_.path() + "/bridge.out", dir_.path() + "/bridge.err");
  // Kill the server once the first command went out, restart it on its port.
  const auto until = std::chrono::steady_clock::now() + 120s;
  while (robot.commands() == 0 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(5ms);
  ASSERT_GE(robot.commands(), 1u) << bridge.err();
  server->Kill();
  std::this_thread::sleep_for(1500ms);
  server = std::make_unique<Server>(dir_.path(), port);
  const auto code = bridge.Wait(240s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << bridge.err();
  EXPECT_TRUE(ReadEpisode(dir_.path() + "/r").success());
  EXPECT_THAT(server->log(), HasSubstr("rpc=UpdateBelief")) << "the restarted server answered the rest";
}

TEST_F(BridgeTest, NoPlannerAfterTheRetriesStopsWithTheReason) {
  int dead_port = 0;
  {
    Server doomed(dir_.path());
    dead_port = doomed.port();
    doomed.Kill();
  }
  const std::uint32_t domain = FreshDomain();
  const Stack stack = ScenarioStack("cabinet", 1);
  StandInRobot robot(domain, kConfig, stack.world, stack.candidates);
  const RunResult run = RunToEnd(
      BridgeArgv(domain, "127.0.0.1:" + std::to_string(dead_port), dir_.path() + "/r", {"--retries", "1"}),
      dir_.path(), 120s);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr("PLANNER_UNAVAILABLE"));
}

TEST_F(BridgeTest, FourRobotsShareOneServer) {
  Server server(dir_.path());
  std::vector<std::unique_ptr<StandInRobot>> robots;
  std::vector<std::unique_ptr<Process>> bridges;
  for (int k = 0; k < 4; ++k) {
    const std::uint32_t domain = FreshDomain();
    const Stack stack = ScenarioStack(k % 2 == 0 ? "cabinet" : "drawer", 10 + k);
    robots.push_back(std::make_unique<StandInRobot>(domain, kConfig, stack.world, stack.candidates));
    const std::string stem = dir_.path() + "/robot" + std::to_string(k);
    bridges.push_back(std::make_unique<Process>(
        BridgeArgv(domain, server.address(), stem, {"--robot", "robot" + std::to_string(k)}), stem + ".out",
        stem + ".err"));
  }
  for (int k = 0; k < 4; ++k) {
    const auto code = bridges[k]->Wait(300s);
    ASSERT_TRUE(code.has_value()) << "robot " << k;
    EXPECT_EQ(*code, 0) << "robot " << k << ": " << bridges[k]->err();
  }
}

TEST_F(BridgeTest, SigtermWhileWaitingForCandidatesStopsCleanly) {
  Server server(dir_.path());
  Process bridge(BridgeArgv(FreshDomain(), server.address(), dir_.path() + "/r"), dir_.path() + "/b.out",
                 dir_.path() + "/b.err");
  while (bridge.err().find("waiting for the candidate set") == std::string::npos) {
    ASSERT_FALSE(bridge.Wait(20ms).has_value()) << bridge.err();
  }
  bridge.Signal(SIGTERM);
  const auto code = bridge.Wait(10s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 3);
  EXPECT_THAT(bridge.err(), HasSubstr("stopped (SIGTERM)"));
}

TEST_F(BridgeTest, BadFlagsExitTwoNamingTheFlag) {
  const RunResult zero = RunToEnd({GKPLAN_BRIDGE_BIN, "--server", "127.0.0.1:1", "--max-actions", "0"}, dir_.path(), 30s);
  EXPECT_EQ(zero.code, 2);
  EXPECT_THAT(zero.err, HasSubstr("--max-actions"));
  const RunResult lift = RunToEnd({GKPLAN_BRIDGE_BIN, "--server", "127.0.0.1:1", "--robot-urdf", kUrdf, "--stance",
                             "0.75,0,3.14,0.9"},
                            dir_.path(), 30s);
  EXPECT_EQ(lift.code, 2);
  EXPECT_THAT(lift.err, HasSubstr("stance.torso_lift"));
  const RunResult urdf = RunToEnd({GKPLAN_BRIDGE_BIN, "--server", "127.0.0.1:1", "--robot-urdf", "/nonexistent.urdf"},
                            dir_.path(), 30s);
  EXPECT_EQ(urdf.code, 2);
  EXPECT_THAT(urdf.err, HasSubstr("--robot-urdf"));
  const RunResult prior = RunToEnd({GKPLAN_BRIDGE_BIN, "--server", "127.0.0.1:1", "--locked-prior", "1"}, dir_.path(), 30s);
  EXPECT_EQ(prior.code, 2);
  EXPECT_THAT(prior.err, HasSubstr("--locked-prior: 1: expected 0 <= p < 1"));
  const RunResult no_server = RunToEnd({GKPLAN_BRIDGE_BIN}, dir_.path(), 30s);
  EXPECT_EQ(no_server.code, 2);
  EXPECT_THAT(no_server.out + no_server.err, HasSubstr("--server"));
}

}  // namespace
}  // namespace gkplan::e2e
