// SPDX-License-Identifier: Apache-2.0
// `gkplan episode` end to end: the real gkplan-server, gkplan-simworld,
// gkplan-perception node and gkplan-bridge processes over Cyclone DDS on
// loopback (docs/episode.md, "What the e2e tests check"). The bad-input tests
// need only gkplan; the episodes need every node (GKPLAN_E2E_HAVE_NODES).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "core/scenarios/unmodelled.h"
#include "core/scenarios/world.h"
#include "gkplan/v1/episode.pb.h"
#include "proto/convert/convert.h"
#include "proto/convert/world.h"
#include "tests/e2e/process.h"

namespace gkplan::e2e {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;
using namespace std::chrono_literals;

RunResult Episode(const std::vector<std::string>& args, const std::string& dir,
                  std::chrono::milliseconds timeout = 300s) {
  std::vector<std::string> argv = {GKPLAN_CLI_BIN, "episode"};
  argv.insert(argv.end(), args.begin(), args.end());
  return RunToEnd(argv, dir, timeout);
}

[[maybe_unused]] v1::Episode ReadEpisode(const std::string& dir) {
  v1::Episode episode;
  convert::ParseJson(ReadText(dir + "/episode.json"), &episode, dir + "/episode.json");
  return episode;
}

std::string WriteWorld(const WorldSpec& world, const std::string& path) {
  WriteText(path, convert::ToJson(convert::WorldToProto(world)));
  return path;
}

// ------------------------------------------------------------- bad input

TEST(EpisodeBadInputTest, NeitherScenarioNorWorld) {
  ScratchDir dir;
  const RunResult run = Episode({"--report", dir.path() + "/r"}, dir.path(), 60s);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("exactly one of --scenario NAME and --world FILE"));
}

TEST(EpisodeBadInputTest, UnknownScenarioListsTheKnownOnes) {
  ScratchDir dir;
  const RunResult run = Episode({"--scenario", "wardrobe"}, dir.path(), 60s);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("--scenario"));
  EXPECT_THAT(run.err, HasSubstr("cabinet"));
}

TEST(EpisodeBadInputTest, MissingWorldFile) {
  ScratchDir dir;
  const RunResult run = Episode({"--world", dir.path() + "/none.json"}, dir.path(), 60s);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("--world"));
  EXPECT_THAT(run.err, HasSubstr("none.json"));
}

TEST(EpisodeBadInputTest, InvalidWorldNamesTheField) {
  ScratchDir dir;
  WorldSpec world = MakeWorld(MakeScenario("drawer", 1));
  world.grasp_vertex = "nowhere";
  const RunResult run = Episode({"--world", WriteWorld(world, dir.path() + "/w.json")}, dir.path(), 60s);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("world.grasp_vertex"));
  EXPECT_THAT(run.err, HasSubstr("nowhere"));
}

TEST(EpisodeBadInputTest, BadNumbersNameTheFlag) {
  ScratchDir dir;
  const RunResult timeout = Episode({"--scenario", "drawer", "--time-limit", "0"}, dir.path(), 60s);
  EXPECT_EQ(timeout.code, 2);
  EXPECT_THAT(timeout.err, HasSubstr("--time-limit: 0"));
  const RunResult domain = Episode({"--scenario", "drawer", "--domain", "300"}, dir.path(), 60s);
  EXPECT_EQ(domain.code, 2);
  EXPECT_THAT(domain.err, HasSubstr("--domain: 300"));
  const RunResult actions = Episode({"--scenario", "drawer", "--max-actions", "-1"}, dir.path(), 60s);
  EXPECT_EQ(actions.code, 2);
  EXPECT_THAT(actions.err, HasSubstr("--max-actions"));
}

// ------------------------------------------------------------- no orphans

/// Pids of the processes whose parent is `parent` (from /proc).
std::vector<pid_t> ChildrenOf(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = ReadText(entry.path().string() + "/stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    char state = 0;
    int ppid = 0;
    if (std::sscanf(stat.c_str() + close + 1, " %c %d", &state, &ppid) == 2 && ppid == parent) {
      out.push_back(std::stoi(name));
    }
  }
  return out;
}

/// Gone, or a zombie waiting for its (new) parent.
bool Gone(pid_t pid) {
  const std::string stat = ReadText("/proc/" + std::to_string(pid) + "/stat");
  if (stat.empty()) return true;
  const auto close = stat.rfind(')');
  return close != std::string::npos && stat.size() > close + 2 && stat[close + 2] == 'Z';
}

/// A --bin-dir with the real gkplan-server and gkplan-bridge and, as the
/// world and perception nodes, a script that only sleeps (so the bridge waits
/// for a candidate set that never comes).
std::string SleepyBinDir(const std::string& dir) {
  const std::string bin = dir + "/bin";
  std::filesystem::create_directories(bin);
  std::filesystem::create_symlink(GKPLAN_SERVER_BIN, bin + "/gkplan-server");
  std::filesystem::create_symlink(GKPLAN_BRIDGE_BIN, bin + "/gkplan-bridge");
  for (const char* name : {"gkplan-simworld", "gkplan-perception"}) {
    const std::string script = bin + "/" + name;
    WriteText(script, "#!/bin/sh\nexec sleep 600\n");
    std::filesystem::permissions(script, std::filesystem::perms::owner_all);
  }
  return bin;
}

void ExpectStopsEveryProcess(int sig, int expected_code) {
  ScratchDir dir;
  Process episode({GKPLAN_CLI_BIN, "episode", "--scenario", "cabinet", "--bin-dir", SleepyBinDir(dir.path()),
                   "--report", dir.path() + "/r", "--grace", "2"},
                  dir.path() + "/ep.out", dir.path() + "/ep.err");
  // server, simworld, perception, bridge
  std::vector<pid_t> children;
  for (int i = 0; i < 500 && children.size() < 4; ++i) {
    std::this_thread::sleep_for(20ms);
    children = ChildrenOf(episode.pid());
  }
  ASSERT_EQ(children.size(), 4u) << episode.out() << episode.err();
  episode.Signal(sig);
  const auto code = episode.Wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, expected_code) << episode.err();
  for (pid_t pid : children) {
    for (int i = 0; i < 250 && !Gone(pid); ++i) std::this_thread::sleep_for(20ms);
    EXPECT_TRUE(Gone(pid)) << "pid " << pid << " outlived gkplan episode";
  }
}

TEST(EpisodeProcessTest, SigintStopsEveryProcess) { ExpectStopsEveryProcess(SIGINT, 3); }
TEST(EpisodeProcessTest, SigtermStopsEveryProcess) { ExpectStopsEveryProcess(SIGTERM, 3); }
TEST(EpisodeProcessTest, SigkillLeavesNoOrphans) { ExpectStopsEveryProcess(SIGKILL, 128 + SIGKILL); }

#ifdef GKPLAN_E2E_HAVE_NODES

// ------------------------------------------------------------- episodes

struct Case {
  std::string scenario;
  int seed;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.scenario << " seed " << c.seed; }

class OpensTest : public ::testing::TestWithParam<Case> {};

TEST_P(OpensTest, OpensAndReportsTheTruth) {
  ScratchDir dir;
  const std::string report = dir.path() + "/r";
  const RunResult run =
      Episode({"--scenario", GetParam().scenario, "--seed", std::to_string(GetParam().seed), "--report", report},
              dir.path());
  ASSERT_EQ(run.code, 0) << run.out << run.err << ReadText(report + "/logs/bridge.log");
  const v1::Episode episode = ReadEpisode(report);
  EXPECT_TRUE(episode.success());
  EXPECT_GE(episode.planning_ms_size(), 1);
  EXPECT_THAT(run.out, HasSubstr("candidates: "));
  EXPECT_THAT(run.out, HasSubstr("outcome: success"));
  EXPECT_THAT(run.out, HasSubstr("report: " + report + "/episode.json"));
  EXPECT_TRUE(std::filesystem::exists(report + "/belief.png"));
  EXPECT_TRUE(std::filesystem::exists(report + "/path.png"));
  EXPECT_FALSE(episode.true_candidate().empty()) << "the world's truth matches a candidate";
  // Perception's own "locked" candidate is in the set: the bridge adds none.
  EXPECT_THAT(run.out, HasSubstr("'locked' (all rigid) in the set"));
  EXPECT_THAT(run.out, Not(HasSubstr("added by the bridge")));
  if (GetParam().scenario == "latched-door") {
    EXPECT_THAT(episode.true_candidate(), StartsWith("latched-")) << "the truth is a latched candidate";
    EXPECT_THAT(run.out, HasSubstr("latched-rect"));
  }
}

std::vector<Case> OpenCases() {
  std::vector<Case> cases;
  for (int seed = 1; seed <= 10; ++seed) cases.push_back({"cabinet", seed});
  // The latched door: perception sees the lever at the grasp and proposes the
  // latched variant of every axis (docs/perception.md "Latches").
  for (const char* name : {"drawer", "fridge", "latched-door"}) {
    for (int seed = 1; seed <= 3; ++seed) cases.push_back({name, seed});
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Bundled, OpensTest, ::testing::ValuesIn(OpenCases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string name = info.param.scenario + "_" + std::to_string(info.param.seed);
                           for (char& c : name) c = c == '-' ? '_' : c;
                           return name;
                         });

TEST(EpisodeTest, LockedCabinetCannotOpenWithinAMinute) {
  ScratchDir dir;
  const RunResult run =
      Episode({"--scenario", "locked-cabinet", "--seed", "1", "--time-limit", "60", "--report", dir.path() + "/r"},
              dir.path());
  EXPECT_EQ(run.code, 3) << run.out << run.err;
  EXPECT_THAT(run.err, HasSubstr("CANNOT_OPEN"));
}

TEST(EpisodeTest, MaybeLockedCabinetOpensUnlessLocked) {
  int locked = -1, unlocked = -1;
  for (int seed = 0; seed < 50 && (locked < 0 || unlocked < 0); ++seed) {
    const Scenario s = MakeScenario("maybe-locked-cabinet", seed);
    (s.problem.candidates[s.truth].name == "locked" ? locked : unlocked) = seed;
  }
  ASSERT_GE(locked, 0);
  ASSERT_GE(unlocked, 0);
  ScratchDir dir;
  const RunResult open = Episode({"--scenario", "maybe-locked-cabinet", "--seed", std::to_string(unlocked)},
                                 dir.path());
  EXPECT_EQ(open.code, 0) << open.out << open.err;
  const RunResult shut = Episode({"--scenario", "maybe-locked-cabinet", "--seed", std::to_string(locked)},
                                 dir.path());
  EXPECT_EQ(shut.code, 3) << shut.out << shut.err;
  EXPECT_THAT(shut.err, HasSubstr("CANNOT_OPEN"));
}

TEST(EpisodeTest, WorldBeyondTheArmIsUnreachableWithThePose) {
  ScratchDir dir;
  WorldSpec world = MakeWorld(MakeScenario("cabinet", 1));
  // The whole scene 2 m farther from the robot (along −x): object, camera, goal.
  const Eigen::Isometry3d away(Eigen::Translation3d(-2.0, 0.0, 0.0));
  for (Vertex& v : world.vertices) v.pose = away * v.pose;
  for (SceneBox& b : world.boxes) b.X_WB = away * b.X_WB;
  world.camera.X_WC = away * world.camera.X_WC;
  world.goal.target = away * world.goal.target;
  // The truth's joint frames are read from the vertices, so it moves with them.
  const RunResult run = Episode({"--world", WriteWorld(world, dir.path() + "/far.json")}, dir.path());
  EXPECT_EQ(run.code, 3) << run.out << run.err;
  EXPECT_THAT(run.err, HasSubstr("UNREACHABLE"));
  EXPECT_THAT(run.err, HasSubstr("commands the hand to ("));
}

TEST(EpisodeTest, ADoorThatSlidesSidewaysOpensOverDdsByFittingAndTheProgressNamesTheFit) {
  // The whole stack (server, simulated world, perception node, bridge) on a
  // world perception does not explain: perception's "locked" candidate is
  // left after the pushes along the door's normal, the probes find the
  // sideways motion, and the fitted candidate opens the door.
  ScratchDir dir;
  const RunResult run =
      Episode({"--world", WriteWorld(MakeUnmodelledWorld("cabinet-slides-sideways", 2), dir.path() + "/side.json"),
               "--report", dir.path() + "/r"},
              dir.path());
  EXPECT_EQ(run.code, 0) << run.out << run.err;
  v1::Episode episode;
  convert::ParseJson(ReadText(dir.path() + "/r/episode.json"), &episode, "episode.json");
  ASSERT_GE(episode.fits_size(), 1) << run.err;
  EXPECT_EQ(episode.fits(0).model(), "PRISMATIC");
  // The bridge's progress prints the belief over the fitted candidates too.
  EXPECT_THAT(run.out + run.err, HasSubstr("belief fit1-prismatic 1.00"));
}

/// The ids of `vertices`.
std::vector<std::string> Ids(const google::protobuf::RepeatedPtrField<v1::ObservedVertex>& vertices) {
  std::vector<std::string> ids;
  for (const v1::ObservedVertex& v : vertices) ids.push_back(v.id());
  return ids;
}

/// The steps (indices into episode.steps) after which `vertex` was not seen.
std::vector<int> StepsHiding(const v1::Episode& episode, const std::string& vertex) {
  std::vector<int> hidden;
  for (int k = 0; k < episode.steps_size(); ++k) {
    const std::vector<std::string> seen = Ids(episode.steps(k).observed());
    if (std::find(seen.begin(), seen.end(), vertex) == seen.end()) hidden.push_back(k);
  }
  return hidden;
}

/// Every step's belief update used only vertices seen after it: never an
/// estimated (hidden) one.
void ExpectUpdatesUseOnlySeenVertices(const v1::Episode& episode) {
  for (const v1::EpisodeStep& step : episode.steps()) {
    const std::vector<std::string> seen = Ids(step.observed());
    const std::vector<std::string> estimated = Ids(step.estimated());
    EXPECT_FALSE(step.update_vertices().empty()) << "step " << step.index();
    for (const std::string& id : step.update_vertices()) {
      EXPECT_THAT(seen, ::testing::Contains(id)) << "step " << step.index() << " used " << id;
      EXPECT_THAT(estimated, Not(::testing::Contains(id))) << "step " << step.index() << " used " << id;
    }
  }
}

// The plain cabinet: every door tag stays in view, and gkplan episode redraws
// path.svg with the world's true axis (the bridge's own has none:
// e2e_bridge_test).
TEST(EpisodeTest, CabinetPathShowsTheTrueAxisAndEveryTagStaysInView) {
  ScratchDir dir;
  const std::string report = dir.path() + "/r";
  const RunResult run = Episode({"--scenario", "cabinet", "--seed", "1", "--report", report}, dir.path());
  ASSERT_EQ(run.code, 0) << run.out << run.err << ReadText(report + "/logs/bridge.log");
  const v1::Episode episode = ReadEpisode(report);
  ASSERT_GE(episode.steps_size(), 3);
  EXPECT_THAT(StepsHiding(episode, "tag4"), ::testing::IsEmpty());
  ExpectUpdatesUseOnlySeenVertices(episode);
  const std::string path_svg = ReadText(report + "/path.svg");
  EXPECT_THAT(path_svg, HasSubstr("data-kind=\"true\""));
  EXPECT_THAT(path_svg, HasSubstr("data-kind=\"believed\""));
  EXPECT_TRUE(std::filesystem::exists(report + "/path.png"));
  EXPECT_THAT(run.out, Not(HasSubstr("not redrawn")));
}

// The same cabinet with a fin: a thin plate standing 15 cm out of the door
// just beside tag4, on the handle's side. At the start the camera looks at the
// door from the hinge's side and the fin hides nothing; as the door swings the
// camera comes round to the handle's side and the fin's shadow covers tag4
// (rendered, ray-cast: nothing is hidden by a flag). The door still opens, and
// while tag4 is hidden the belief updates use only the tags seen.
TEST(EpisodeTest, ATagOccludedForSeveralStepsTheDoorStillOpens) {
  ScratchDir dir;
  WorldSpec world = MakeWorld(MakeScenario("cabinet", 1));
  const auto vertex = std::find_if(world.vertices.begin(), world.vertices.end(),
                                   [](const Vertex& v) { return v.id == "tag4"; });
  const auto marker = std::find_if(world.markers.begin(), world.markers.end(),
                                   [](const SceneMarker& m) { return m.vertex == "tag4"; });
  ASSERT_NE(vertex, world.vertices.end());
  ASSERT_NE(marker, world.markers.end());
  // In the tag's frame: x along the door towards the handle, z out of the door.
  const double height = 0.15, thickness = 0.01, gap = 0.012;
  SceneBox fin;
  fin.name = "fin";
  fin.attached_to = "tag4";
  fin.X_WB = vertex->pose * Eigen::Translation3d(marker->size / 2 + gap + thickness / 2, 0.0, height / 2);
  fin.size = Eigen::Vector3d(thickness, 0.10, height);
  world.boxes.push_back(fin);
  const std::string report = dir.path() + "/r";
  const RunResult run =
      Episode({"--world", WriteWorld(world, dir.path() + "/fin.json"), "--report", report}, dir.path());
  ASSERT_EQ(run.code, 0) << run.out << run.err << ReadText(report + "/logs/bridge.log");
  const v1::Episode episode = ReadEpisode(report);
  EXPECT_TRUE(episode.success());
  ASSERT_FALSE(episode.true_candidate().empty());
  const auto believed = std::max_element(
      episode.final_belief().begin(), episode.final_belief().end(),
      [](const v1::CandidateProbability& a, const v1::CandidateProbability& b) { return a.probability() < b.probability(); });
  ASSERT_NE(believed, episode.final_belief().end());
  EXPECT_EQ(believed->candidate(), episode.true_candidate()) << "the belief ends on the truth";
  const std::vector<int> hidden = StepsHiding(episode, "tag4");
  ASSERT_GE(hidden.size(), 3u) << "tag4 hidden for several steps";
  EXPECT_NE(hidden.front(), 0) << "tag4 is in view before the door swings";
  for (int k : hidden) {
    const v1::EpisodeStep& step = episode.steps(k);
    EXPECT_THAT(Ids(step.estimated()), ::testing::Contains("tag4")) << "step " << k;
    EXPECT_THAT(step.update_vertices(), Not(::testing::Contains("tag4"))) << "step " << k;
    EXPECT_THAT(step.update_vertices(), ::testing::Contains("tag3")) << "step " << k;
  }
  ExpectUpdatesUseOnlySeenVertices(episode);
}

/// gkplan-server on `port` (0 = a free one).
std::unique_ptr<Process> StartServer(const std::string& dir, int* port) {
  static int n = 0;
  const std::string stem = dir + "/server" + std::to_string(n++);
  auto p = std::make_unique<Process>(
      std::vector<std::string>{GKPLAN_SERVER_BIN, "--listen", "127.0.0.1:" + std::to_string(*port)}, stem + ".out",
      stem + ".err");
  const auto line = p->StdoutLine("listening on 127.0.0.1:", 60s);
  if (!line) throw std::runtime_error("gkplan-server did not start: " + p->err());
  *port = std::stoi(*line);
  return p;
}

TEST(EpisodeTest, FourStacksShareOneServer) {
  ScratchDir dir;
  int port = 0;
  auto server = StartServer(dir.path(), &port);
  std::vector<std::unique_ptr<Process>> episodes;
  for (int k = 0; k < 4; ++k) {
    const std::string stem = dir.path() + "/ep" + std::to_string(k);
    episodes.push_back(std::make_unique<Process>(
        std::vector<std::string>{GKPLAN_CLI_BIN, "episode", "--scenario", k % 2 ? "drawer" : "cabinet", "--seed",
                                 std::to_string(20 + k), "--server", "127.0.0.1:" + std::to_string(port),
                                 "--report", stem},
        stem + ".out", stem + ".err"));
  }
  for (int k = 0; k < 4; ++k) {
    const auto code = episodes[k]->Wait(400s);
    ASSERT_TRUE(code.has_value()) << k;
    EXPECT_EQ(*code, 0) << k << ": " << episodes[k]->out() << episodes[k]->err();
  }
}

TEST(EpisodeTest, ServerRestartedMidEpisodeStillSucceeds) {
  ScratchDir dir;
  int port = 0;
  auto server = StartServer(dir.path(), &port);
  Process episode({GKPLAN_CLI_BIN, "episode", "--scenario", "cabinet", "--seed", "4", "--server",
                   "127.0.0.1:" + std::to_string(port), "--report", dir.path() + "/r", "--retries", "10"},
                  dir.path() + "/ep.out", dir.path() + "/ep.err");
  ASSERT_TRUE(episode.StdoutLine("[executing step 1", 300s).has_value()) << episode.out() << episode.err();
  server->Kill();
  std::this_thread::sleep_for(1500ms);
  server = StartServer(dir.path(), &port);
  const auto code = episode.Wait(300s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << episode.out() << episode.err();
  EXPECT_THAT(server->err(), HasSubstr("rpc=UpdateBelief"));
}

TEST(EpisodeTest, TwoServersFailOverAtOnce) {
  ScratchDir dir;
  int dead = 0;
  StartServer(dir.path(), &dead)->Kill();
  int live = 0;
  auto server = StartServer(dir.path(), &live);
  const RunResult run = Episode({"--scenario", "drawer", "--seed", "5", "--retries", "0", "--server",
                                 "127.0.0.1:" + std::to_string(dead) + ",127.0.0.1:" + std::to_string(live)},
                                dir.path());
  EXPECT_EQ(run.code, 0) << run.out << run.err;
}

#endif  // GKPLAN_E2E_HAVE_NODES

}  // namespace
}  // namespace gkplan::e2e
