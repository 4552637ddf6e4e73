// SPDX-License-Identifier: Apache-2.0
// Runs the real gkplan binary (GKPLAN_CLI_PATH) as a child process and checks
// how it exits, what it prints on stdout and what one line it prints on stderr.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "proto/convert/convert.h"
#include "proto/convert/policy_check.h"
#include "tests/unit/client/run_process.h"

namespace gkplan::client {
namespace {

using ::gkplan::testing::ProcessResult;
using ::gkplan::testing::ReadFile;
using ::gkplan::testing::RunOptions;
using ::gkplan::testing::RunProcess;
using ::gkplan::testing::WriteFile;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;
using ::testing::StartsWith;

/// The number of lines of `text` (a last line without '\n' counts).
std::size_t Lines(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n' ? 1 : 0;
  return n + (!text.empty() && text.back() != '\n' ? 1 : 0);
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = ::testing::TempDir() + "gkplan_cli_XXXXXX";
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    dir_ = templ;
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  /// Runs `gkplan args...` with stdin from `stdin_file` (default /dev/null).
  ProcessResult Gkplan(const std::vector<std::string>& args,
                       const std::string& stdin_file = "/dev/null") {
    RunOptions options;
    options.stdin_file = stdin_file;
    return RunProcess(GKPLAN_CLI_PATH, args, dir_, options);
  }

  /// Runs `gkplan study --object maybe-locked --trials 1 flags... --out <out>`
  /// with `out` a folder in the test's directory.
  ProcessResult StudyOfOneMaybeLockedTrial(const std::vector<std::string>& flags, const std::string& out = "s") {
    std::vector<std::string> args{"study", "--object", "maybe-locked", "--trials", "1"};
    args.insert(args.end(), flags.begin(), flags.end());
    args.insert(args.end(), {"--out", Path(out)});
    return Gkplan(args);
  }

  std::string dir_;
};

/// Checks a bad-input failure: a normal exit 2 with one line on stderr.
void ExpectBadInput(const ProcessResult& run) {
  EXPECT_TRUE(run.exited) << "killed by signal " << run.signal;
  EXPECT_EQ(run.code, 2) << run.err;
  EXPECT_EQ(Lines(run.err), 1u) << run.err;
  EXPECT_TRUE(run.out.empty()) << run.out;
}

/// A fixed frame and a handle that slides along x or along y; forces +x, -x, +y.
constexpr char kTwoDrawersRequest[] = R"json({"problem": {
  "vertices": [
    {"id": "frame", "fixed": true},
    {"id": "handle", "pose": {"position": {"x": 0.3, "z": 0.5}}}
  ],
  "candidates": [
    {"name": "slide-x", "edges": [{"id": "e0", "from": "frame", "to": "handle",
      "modes": [{"joint": {"type": "PRISMATIC", "axis": {"x": 1}, "upper": 0.3}}]}]},
    {"name": "slide-y", "edges": [{"id": "e0", "from": "frame", "to": "handle",
      "modes": [{"joint": {"type": "PRISMATIC", "axis": {"y": 1}, "upper": 0.3}}]}]}
  ],
  "goal": {"vertex": "handle", "displacement": 0.1},
  "actions": {"forces": [{"x": 1}, {"x": -1}, {"y": 1}]}
}})json";

TEST_F(CliTest, MissingRequestFileExitsTwoNamingTheFile) {
  const ProcessResult run = Gkplan({"plan", "--request", Path("nope.json")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("nope.json") + ": cannot read (No such file or directory)"));
}

TEST_F(CliTest, GarbageBytesExitTwoWithOnePrintableLine) {
  std::string garbage;
  for (int k = 0; k < 256; ++k) garbage.push_back(static_cast<char>((k * 37 + 11) % 256));
  WriteFile(Path("garbage.bin"), garbage);
  const ProcessResult run = Gkplan({"plan", "--request", Path("garbage.bin")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("garbage.bin") + ": invalid gkplan.v1.PlanRequest JSON"));
  for (char c : run.err.substr(0, run.err.size() - 1)) {
    EXPECT_TRUE(c >= 0x20 && c <= 0x7e) << "unprintable byte " << static_cast<int>(c);
  }
}

TEST_F(CliTest, InvalidJsonExitsTwoNamingTheFile) {
  WriteFile(Path("bad.json"), "{\"problem\": {\"vertices\": [");
  const ProcessResult run = Gkplan({"plan", "--request", Path("bad.json")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("bad.json") + ": invalid gkplan.v1.PlanRequest JSON ("));
}

TEST_F(CliTest, UnknownJsonFieldExitsTwo) {
  WriteFile(Path("typo.json"), R"({"problme": {}})");
  const ProcessResult run = Gkplan({"plan", "--request", Path("typo.json")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("typo.json") + ": invalid"));
}

TEST_F(CliTest, ProtoLevelInvalidProblemExitsTwoWithTheFieldPath) {
  std::string json = kTwoDrawersRequest;
  json.replace(json.find(R"({"id": "frame", "fixed": true})"),
               std::string(R"({"id": "frame", "fixed": true})").size(),
               R"({"id": "frame", "fixed": true, "pose": {"orientation": {"w": 0}}})");
  WriteFile(Path("zero_q.json"), json);
  const ProcessResult run = Gkplan({"plan", "--request", Path("zero_q.json")});
  ExpectBadInput(run);
  EXPECT_EQ(run.err, Path("zero_q.json") +
                         ": problem.vertices[0].pose.orientation: all-zero quaternion "
                         "(expected a unit quaternion)\n");
}

TEST_F(CliTest, CoreInvalidProblemExitsTwoWithTheFieldPath) {
  std::string json = kTwoDrawersRequest;
  json.replace(json.find(R"("axis": {"x": 1})"), std::string(R"("axis": {"x": 1})").size(),
               R"("axis": {"x": 0})");
  WriteFile(Path("zero_axis.json"), json);
  const ProcessResult run = Gkplan({"plan", "--request", Path("zero_axis.json")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("zero_axis.json") +
                                  ": problem.candidates[0].edges[0].modes[0].joint.axis: "));
  EXPECT_THAT(run.err, HasSubstr("unit"));
}

TEST_F(CliTest, SimulateWithoutActionOrForceExitsTwo) {
  WriteFile(Path("sim.json"), kTwoDrawersRequest);
  const ProcessResult run = Gkplan({"simulate", "--request", Path("sim.json")});
  ExpectBadInput(run);
  EXPECT_EQ(run.err, Path("sim.json") + ": act: set action or force\n");
}

TEST_F(CliTest, SimulatePrintsTheMovedVertices) {
  std::string json = kTwoDrawersRequest;
  json.insert(json.size() - 1, R"(, "candidate": 0, "action": 0)");
  WriteFile(Path("sim.json"), json);
  const ProcessResult run = Gkplan({"simulate", "--request", Path("sim.json")});
  ASSERT_TRUE(run.exited);
  ASSERT_EQ(run.code, 0) << run.err;
  v1::SimulateResponse response;
  convert::ParseJson(run.out, &response, "stdout");
  ASSERT_EQ(response.vertices_size(), 2);
  EXPECT_EQ(response.vertices(1).id(), "handle");
  EXPECT_GT(response.vertices(1).pose().position().x(), 0.3);
}

TEST_F(CliTest, UpdateBeliefReadsStdinAndFavoursTheCandidateThatExplainsTheMotion) {
  std::string json = kTwoDrawersRequest;
  json.insert(json.size() - 1,
              R"(, "action": 0, "observed": [{"id": "handle",
                 "pose": {"position": {"x": 0.35, "z": 0.5}}}])");
  WriteFile(Path("update.json"), json);
  const ProcessResult run = Gkplan({"update-belief", "--request", "-"}, Path("update.json"));
  ASSERT_TRUE(run.exited);
  ASSERT_EQ(run.code, 0) << run.err;
  v1::UpdateBeliefResponse response;
  convert::ParseJson(run.out, &response, "stdout");
  ASSERT_EQ(response.belief_size(), 2);
  EXPECT_GT(response.belief(0), 0.99);
}

TEST_F(CliTest, UnreachableServerExitsOneWithTheStatusCode) {
  WriteFile(Path("req.json"), kTwoDrawersRequest);
  // Port 1 on loopback: nothing listens there.
  const ProcessResult run =
      Gkplan({"plan", "--request", Path("req.json"), "--server", "127.0.0.1:1", "--timeout", "3"});
  EXPECT_TRUE(run.exited) << "killed by signal " << run.signal;
  EXPECT_EQ(run.code, 1) << run.err;
  EXPECT_EQ(Lines(run.err), 1u) << run.err;
  EXPECT_THAT(run.err, MatchesRegex("(UNAVAILABLE|DEADLINE_EXCEEDED): .*\n"));
}

TEST_F(CliTest, NoSubcommandIsAUsageErrorWithExitTwo) {
  const ProcessResult run = Gkplan({});
  EXPECT_TRUE(run.exited);
  EXPECT_EQ(run.code, 2);
  EXPECT_FALSE(run.err.empty());
}

TEST_F(CliTest, HelpExitsZero) {
  const ProcessResult run = Gkplan({"--help"});
  EXPECT_TRUE(run.exited);
  EXPECT_EQ(run.code, 0);
  EXPECT_THAT(run.out, HasSubstr("plan"));
  EXPECT_THAT(run.out, HasSubstr("scenario"));
}

TEST_F(CliTest, ScenarioListNamesEveryScenario) {
  const ProcessResult run = Gkplan({"scenario", "--list"});
  ASSERT_TRUE(run.exited);
  ASSERT_EQ(run.code, 0) << run.err;
  for (const std::string& name : ScenarioNames()) {
    EXPECT_THAT(run.out, HasSubstr(name + "  ")) << name;
  }
  EXPECT_EQ(Lines(run.out), ScenarioNames().size());
}

TEST_F(CliTest, UnknownScenarioExitsTwoListingTheKnownOnes) {
  const ProcessResult run = Gkplan({"scenario", "no-such-object"});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, HasSubstr("no-such-object"));
  EXPECT_THAT(run.err, HasSubstr("cabinet"));
}

TEST_F(CliTest, ScenarioTruthKeepsOnlyTheTrueMechanism) {
  const ProcessResult run = Gkplan({"scenario", "cabinet", "--seed", "3", "--truth"});
  ASSERT_TRUE(run.exited);
  ASSERT_EQ(run.code, 0) << run.err;
  const Scenario scenario = MakeScenario("cabinet", 3);
  const std::string truth = scenario.problem.candidates[scenario.truth].name;
  EXPECT_EQ(Lines(run.err), 1u);
  EXPECT_THAT(run.err, HasSubstr("true candidate"));
  EXPECT_THAT(run.err, HasSubstr(truth));
  v1::PlanRequest request;
  convert::ParseJson(run.out, &request, "stdout");
  ASSERT_EQ(request.problem().candidates_size(), 1);
  EXPECT_EQ(request.problem().candidates(0).name(), truth);
  ASSERT_EQ(request.problem().belief_size(), 1);
  EXPECT_EQ(request.problem().belief(0), 1.0);
}

TEST_F(CliTest, ScenarioPlanShowProducesAnOptimalPolicySummary) {
  const std::string request = Path("cabinet.json");
  const std::string response = Path("cabinet.policy.json");
  const ProcessResult scenario = Gkplan({"scenario", "cabinet", "--out", request});
  ASSERT_TRUE(scenario.exited);
  ASSERT_EQ(scenario.code, 0) << scenario.err;
  EXPECT_TRUE(scenario.out.empty());

  const ProcessResult plan = Gkplan({"plan", "--request", request, "--out", response});
  ASSERT_TRUE(plan.exited) << "killed by signal " << plan.signal;
  ASSERT_EQ(plan.code, 0) << plan.err;
  v1::PlanResponse parsed;
  convert::ParseJson(ReadFile(response), &parsed, response);
  EXPECT_EQ(parsed.status(), v1::OPTIMAL);
  EXPECT_EQ(parsed.request_id(), "cabinet-seed0");
  const ProcessResult check = Gkplan({"check-policy", response, "--request", request});
  EXPECT_EQ(check.code, 0) << check.err;

  const ProcessResult show = Gkplan({"show", response, "--request", request, "--depth", "3"});
  ASSERT_TRUE(show.exited);
  ASSERT_EQ(show.code, 0) << show.err;
  EXPECT_THAT(show.out, StartsWith("status: OPTIMAL\n"));
  EXPECT_THAT(show.out, HasSubstr("expected cost: "));
  EXPECT_THAT(show.out, HasSubstr(" expansions, "));
  EXPECT_THAT(show.out, HasSubstr(" SIM calls, solution size "));
  EXPECT_THAT(show.out, HasSubstr("\nnode 0: action "));
  const Scenario cabinet = MakeScenario("cabinet", 0);
  EXPECT_THAT(show.out, HasSubstr(cabinet.problem.candidates[0].name + ": 0."));
}

TEST_F(CliTest, PlanReadsTheRequestFromStdin) {
  WriteFile(Path("req.json"), kTwoDrawersRequest);
  const ProcessResult run = Gkplan({"plan", "--request", "-"}, Path("req.json"));
  ASSERT_TRUE(run.exited);
  ASSERT_EQ(run.code, 0) << run.err;
  v1::PlanResponse response;
  convert::ParseJson(run.out, &response, "stdout");
  EXPECT_EQ(response.status(), v1::OPTIMAL);
  v1::PlanRequest request;
  convert::ParseJson(kTwoDrawersRequest, &request, "request");
  EXPECT_EQ(convert::CheckPolicy(request.problem(), response), "");
}

TEST_F(CliTest, ShowReadsTheResponseFromStdin) {
  WriteFile(Path("req.json"), kTwoDrawersRequest);
  const ProcessResult plan = Gkplan({"plan", "--request", Path("req.json"), "--out", Path("resp.json")});
  ASSERT_EQ(plan.code, 0) << plan.err;
  const ProcessResult show = Gkplan({"show", "-", "--request", Path("req.json")}, Path("resp.json"));
  ASSERT_TRUE(show.exited);
  ASSERT_EQ(show.code, 0) << show.err;
  EXPECT_THAT(show.out, StartsWith("status: OPTIMAL\n"));
  EXPECT_THAT(show.out, HasSubstr("slide-x: 0.500, slide-y: 0.500"));
  EXPECT_THAT(show.out, HasSubstr("GOAL"));
}

TEST_F(CliTest, ShowOfARequestInsteadOfAResponseExitsTwo) {
  WriteFile(Path("req.json"), kTwoDrawersRequest);
  const ProcessResult run = Gkplan({"show", Path("req.json")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("req.json") + ": invalid gkplan.v1.PlanResponse JSON"));
}

TEST_F(CliTest, CheckPolicyExitsZeroOnARealPolicyAndOneWithTheViolationOnACorruptedCopy) {
  WriteFile(Path("req.json"), kTwoDrawersRequest);
  const ProcessResult plan = Gkplan({"plan", "--request", Path("req.json"), "--out", Path("resp.json")});
  ASSERT_EQ(plan.code, 0) << plan.err;
  const ProcessResult good = Gkplan({"check-policy", Path("resp.json"), "--request", Path("req.json")});
  ASSERT_TRUE(good.exited);
  EXPECT_EQ(good.code, 0) << good.err;
  EXPECT_THAT(good.out, MatchesRegex(".*resp.json: well formed \\(OPTIMAL, [0-9]+ nodes\\)\n"));
  EXPECT_TRUE(good.err.empty()) << good.err;

  // Force +x moves the handle only if it slides along x: two outcomes, 0.5 each.
  v1::PlanResponse response;
  convert::ParseJson(ReadFile(Path("resp.json")), &response, "resp.json");
  ASSERT_EQ(response.policy().nodes(0).outcomes_size(), 2);
  response.mutable_policy()->mutable_nodes(0)->mutable_outcomes(0)->set_probability(0.25);
  WriteFile(Path("bad.json"), convert::ToJson(response));
  const ProcessResult bad = Gkplan({"check-policy", Path("bad.json"), "--request", Path("req.json")});
  ASSERT_TRUE(bad.exited);
  EXPECT_EQ(bad.code, 1);
  EXPECT_EQ(bad.err, Path("bad.json") + ": node 0: outcome probabilities sum to 0.75, expected 1 within 1e-09\n");
  EXPECT_TRUE(bad.out.empty()) << bad.out;
}

TEST_F(CliTest, CheckPolicyOfBadFilesExitsTwo) {
  WriteFile(Path("req.json"), kTwoDrawersRequest);
  const ProcessResult plan = Gkplan({"plan", "--request", Path("req.json"), "--out", Path("resp.json")});
  ASSERT_EQ(plan.code, 0) << plan.err;
  ProcessResult run = Gkplan({"check-policy", Path("nope.json"), "--request", Path("req.json")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("nope.json") + ": cannot read"));
  run = Gkplan({"check-policy", Path("req.json"), "--request", Path("req.json")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("req.json") + ": invalid gkplan.v1.PlanResponse JSON"));
  v1::PlanRequest request;
  convert::ParseJson(kTwoDrawersRequest, &request, "request");
  request.mutable_problem()->mutable_cost()->set_per_action(0.0);
  WriteFile(Path("bad-req.json"), convert::ToJson(request));
  run = Gkplan({"check-policy", Path("resp.json"), "--request", Path("bad-req.json")});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, StartsWith(Path("bad-req.json") + ": problem.cost.per_action: must be a finite number > 0"));
}

TEST_F(CliTest, StudyWithALockedPriorOutsideZeroToOneExitsTwoNamingTheFlag) {
  const ProcessResult run = StudyOfOneMaybeLockedTrial({"--locked-prior", "1.5"});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, HasSubstr("--locked-prior: 1.5: expected 0 <= p < 1"));
}

TEST_F(CliTest, StudyWithANegativeInitialGoalMarginExitsTwoNamingTheFlag) {
  const ProcessResult run = StudyOfOneMaybeLockedTrial({"--initial-goal-margin", "-0.002"});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, HasSubstr("--initial-goal-margin: -0.002: expected a finite distance >= 0 m"));
}

TEST_F(CliTest, StudyModelEpisodesDoNotRunWithTheStack) {
  const ProcessResult run = StudyOfOneMaybeLockedTrial({"--model", "--stack"});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, HasSubstr("--model, --model-only: run in this process; not with --stack"));
}

TEST_F(CliTest, StudyModelOnlyWritesTheModelEpisodesAndTheirSummary) {
  const ProcessResult run =
      StudyOfOneMaybeLockedTrial({"--strategies", "oracle", "--model-only", "--no-arm", "--quiet"});
  ASSERT_EQ(run.code, 0) << run.err;
  const std::string csv = ReadFile(Path("s/model.csv"));
  EXPECT_THAT(csv, StartsWith("object,trial,strategy,candidate,prior,truth,success,reason,actions,replans,"
                              "plan_expected_cost\n"));
  EXPECT_THAT(csv, HasSubstr("maybe-locked,0,oracle,locked,0.100000,"));
  EXPECT_THAT(ReadFile(Path("s/model.md")), HasSubstr("| maybe-locked | oracle | 1 |"));
  EXPECT_THAT(run.out, HasSubstr("0 episodes and 6 model episodes"));
}

TEST_F(CliTest, StudyWithAnUnknownSimExitsTwoNamingTheFlagTheValueAndTheBackends) {
  const ProcessResult run = StudyOfOneMaybeLockedTrial({"--sim", "foo"});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, HasSubstr("--sim: foo: expected kinematic or bullet"));
}

TEST_F(CliTest, StudyWithTheBulletSimDoesNotRunWithTheStack) {
  const ProcessResult run = StudyOfOneMaybeLockedTrial({"--sim", "bullet", "--stack"});
  ExpectBadInput(run);
  EXPECT_THAT(run.err, HasSubstr("--sim: not with --stack"));
}

/// The SIM backend of every Plan request a 1-trial maybe-locked study wrote
/// with `sim_flag`, and how many requests there were.
struct WrittenSims {
  int requests = 0;
  int bullet = 0;
};
WrittenSims ReadWrittenSims(const std::string& plans_dir) {
  WrittenSims w;
  for (const auto& entry : std::filesystem::directory_iterator(plans_dir)) {
    v1::PlanRequest request;
    convert::ParseJson(ReadFile(entry.path().string()), &request, entry.path().string());
    ++w.requests;
    if (request.problem().options().sim() == v1::BULLET) ++w.bullet;
  }
  return w;
}

TEST_F(CliTest, StudyWithTheBulletSimPlansEveryStrategyWithTheBulletBackend) {
  const ProcessResult bullet = StudyOfOneMaybeLockedTrial({"--strategies", "gkplan,most-likely", "--sim", "bullet",
                                                           "--no-arm", "--quiet", "--plan-requests", "--episodes-json"},
                                                          "b");
  ASSERT_EQ(bullet.code, 0) << bullet.err;
  const ProcessResult kinematic = StudyOfOneMaybeLockedTrial(
      {"--strategies", "gkplan,most-likely", "--no-arm", "--quiet", "--plan-requests", "--episodes-json"}, "k");
  ASSERT_EQ(kinematic.code, 0) << kinematic.err;
  // Every plan of both strategies asks for the Bullet SIM, and the in-process
  // planner made them (both episodes reached the goal).
  const WrittenSims b = ReadWrittenSims(Path("b/plans"));
  EXPECT_GE(b.requests, 2);
  EXPECT_EQ(b.bullet, b.requests);
  const WrittenSims k = ReadWrittenSims(Path("k/plans"));
  EXPECT_GE(k.requests, 2);
  EXPECT_EQ(k.bullet, 0);
  for (const std::string dir : {"b", "k"}) {
    const std::string csv = ReadFile(Path(dir + "/episodes.csv"));
    EXPECT_THAT(csv, HasSubstr("maybe-locked,0,gkplan,")) << dir;
    EXPECT_THAT(csv, HasSubstr("maybe-locked,0,most-likely,")) << dir;
  }
  // The Bullet SIM settles each candidate under the compliant hand, so the
  // plans (the same trial, the same requests but their SIM) predict other
  // outcomes: the episode records differ beyond their planning times, which
  // are the only thing that differs between two runs with the same SIM.
  const std::regex timing(R"re("planningMs": (\[[^\]]*\]|[-0-9.e+]+))re");
  for (const std::string s : {"gkplan", "most-likely"}) {
    const std::string file = "/episodes/maybe-locked-0-" + s + ".json";
    const std::string with_bullet = std::regex_replace(ReadFile(Path("b" + file)), timing, "");
    const std::string with_kinematic = std::regex_replace(ReadFile(Path("k" + file)), timing, "");
    EXPECT_NE(with_bullet, with_kinematic) << s;
  }
}

}  // namespace
}  // namespace gkplan::client
