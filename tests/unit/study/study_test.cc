// SPDX-License-Identifier: Apache-2.0
// A short efficiency study (robot_bridge/study/study.h): 3 trials per object,
// every strategy, whole episodes on the simulated world (Bullet truth, the
// synthetic camera, the real perception pipeline and marker detector), the
// in-process planner, every commanded pose checked by the PR2 arm's IK. The
// latched door's episodes are left out (its plans take seconds each today);
// its trials' candidates are checked.
#include "robot_bridge/study/study.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>
#include <vector>

#include "core/gkgraph/gkgraph.h"
#include "core/scenarios/scenarios.h"
#include "core/scenarios/world.h"
#include "robot_bridge/executive/sim_world.h"
#include "robot_bridge/simworld/world.h"
#include "core/util/format.h"
#include "tests/unit/error_of.h"

namespace gkplan::study {
namespace {

using ::gkplan::testing::ErrorOf;
using ::testing::HasSubstr;

constexpr int kTrials = 3;
constexpr std::uint64_t kSeed = 1;

std::string FirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string field;
  while (std::getline(s, field, ',')) out.push_back(field);
  return out;
}

class ShortStudyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    StudyOptions o;
    o.objects = {"cabinet", "drawer", "maybe-locked"};
    o.trials = kTrials;
    o.seed = kSeed;
    o.robot_urdf = GKPLAN_PR2_ARM_URDF;
    o.trial_done = [](const StudyResult& so_far) { trials_done_.push_back(so_far.episodes.size()); };
    o.episode_done = [](const Trial& trial, Strategy s, const executive::EpisodeResult& r) {
      episodes_done_.push_back({trial.object, trial.trial, ToString(s), r.actions});
    };
    result_ = new StudyResult(RunStudy(o));
    dir_ = new std::string((std::filesystem::temp_directory_path() / Format("gkplan-study-{}", ::getpid())).string());
    WriteStudy(*result_, *dir_);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    std::filesystem::remove_all(*dir_, ec);
    delete result_;
    delete dir_;
  }
  static const StudyResult& result() { return *result_; }
  static const std::string& dir() { return *dir_; }

 private:
  static StudyResult* result_;
  static std::string* dir_;

 protected:
  /// The episodes recorded at each trial_done call.
  static std::vector<std::size_t> trials_done_;
  /// object, trial, strategy and actions of every episode_done call.
  static std::vector<std::tuple<std::string, int, std::string, int>> episodes_done_;
};
std::vector<std::size_t> ShortStudyTest::trials_done_;
std::vector<std::tuple<std::string, int, std::string, int>> ShortStudyTest::episodes_done_;
StudyResult* ShortStudyTest::result_ = nullptr;
std::string* ShortStudyTest::dir_ = nullptr;

TEST_F(ShortStudyTest, EveryStrategyRecordsEveryEpisodeAndItsPlans) {
  EXPECT_EQ(result().episodes.size(), 3u * kTrials * AllStrategies().size());
  std::map<std::string, int> episodes, plans;
  for (const EpisodeRow& e : result().episodes) ++episodes[e.strategy];
  for (const PlanRow& p : result().plans) ++plans[p.strategy];
  for (Strategy s : AllStrategies()) {
    EXPECT_EQ(episodes[ToString(s)], 3 * kTrials) << ToString(s);
    EXPECT_GE(plans[ToString(s)], 3 * kTrials) << ToString(s) << ": every episode plans at least once";
  }
  // Replan numbers count up from 0 within each episode, as many as its replans.
  std::map<std::tuple<std::string, int, std::string>, int> per_episode;
  for (const PlanRow& p : result().plans) {
    int& next = per_episode[{p.object, p.trial, p.strategy}];
    EXPECT_EQ(p.replan, next);
    ++next;
  }
  for (const EpisodeRow& e : result().episodes) {
    const int made = per_episode[{e.object, e.trial, e.strategy}];
    EXPECT_EQ(made, e.replans + 1) << e.object << " " << e.trial << " " << e.strategy;
  }
}

TEST_F(ShortStudyTest, TheRecordsSoFarAreHandedOverAfterEveryTrial) {
  ASSERT_EQ(trials_done_.size(), 3u * kTrials);
  for (std::size_t k = 0; k < trials_done_.size(); ++k) {
    EXPECT_EQ(trials_done_[k], (k + 1) * AllStrategies().size()) << "after trial " << k;
  }
}

TEST_F(ShortStudyTest, EveryEpisodesWholeRecordIsHandedOverInTheOrderOfTheRows) {
  ASSERT_EQ(episodes_done_.size(), result().episodes.size());
  for (std::size_t k = 0; k < episodes_done_.size(); ++k) {
    const EpisodeRow& e = result().episodes[k];
    EXPECT_EQ(episodes_done_[k], std::make_tuple(e.object, e.trial, e.strategy, e.actions)) << "episode " << k;
  }
}

TEST_F(ShortStudyTest, TheCsvFilesHaveTheDocumentedColumns) {
  EXPECT_EQ(FirstLine(dir() + "/episodes.csv"),
            "object,trial,strategy,success,reason,actions,replans,final_belief_truth");
  EXPECT_EQ(FirstLine(dir() + "/plans.csv"),
            "object,trial,strategy,replan,planning_ms,expansions,sim_calls,solution_size");
  std::ifstream in(dir() + "/plans.csv");
  std::string line;
  std::getline(in, line);
  int rows = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(Split(line).size(), 8u) << line;
    ++rows;
  }
  EXPECT_EQ(rows, static_cast<int>(result().plans.size()));
  for (const char* png : {"fig6.png", "actions.png", "success.png"}) {
    EXPECT_GT(std::filesystem::file_size(dir() + "/" + png), 1000u) << png;
  }
}

TEST_F(ShortStudyTest, GkplanSucceedsInEveryTrial) {
  for (const EpisodeRow& e : result().episodes) {
    if (e.strategy == "gkplan") {
      EXPECT_TRUE(e.success) << e.object << " trial " << e.trial << ": " << e.reason;
    }
  }
  for (const Summary& s : Summarise(result())) {
    if (s.strategy == "gkplan") {
      EXPECT_EQ(s.success_rate, 1.0) << s.object;
    }
  }
}

TEST_F(ShortStudyTest, TheOracleNeedsNoMoreActionsThanGkplan) {
  double oracle = 0.0, gkplan = 0.0;
  int n_oracle = 0, n_gkplan = 0;
  for (const EpisodeRow& e : result().episodes) {
    if (!e.success) continue;
    if (e.strategy == "oracle") oracle += e.actions, ++n_oracle;
    if (e.strategy == "gkplan") gkplan += e.actions, ++n_gkplan;
  }
  ASSERT_GT(n_oracle, 0);
  ASSERT_GT(n_gkplan, 0);
  EXPECT_LE(oracle / n_oracle, gkplan / n_gkplan);
}

TEST_F(ShortStudyTest, TheSameSeedGivesTheSameTrials) {
  const Trial a = MakeTrial("cabinet", kSeed, 1);
  const Trial b = MakeTrial("cabinet", kSeed, 1);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.world.truth.name, b.world.truth.name);
  EXPECT_EQ(a.true_candidate, b.true_candidate);
  EXPECT_NE(TrialSeed(kSeed, 0), TrialSeed(kSeed, 1));
  EXPECT_NE(TrialSeed(1, 0), TrialSeed(2, 0));
  // The trial the study ran has the truth MakeTrial draws.
  for (const Trial& t : result().trials) {
    if (t.object == "cabinet" && t.trial == 1) {
      EXPECT_EQ(t.world.truth.name, a.world.truth.name);
    }
  }
}

TEST_F(ShortStudyTest, EveryTrialPlansWithPerceptionsCandidatesAndTheLockedOne) {
  for (const Trial& t : result().trials) {
    ASSERT_FALSE(t.problem.candidates.empty()) << t.object << " trial " << t.trial;
    EXPECT_EQ(t.observe.grasp_vertex, "grasp") << t.object << ": perception's vertex names";
    EXPECT_TRUE(std::any_of(t.problem.candidates.begin(), t.problem.candidates.end(),
                            [](const Mechanism& m) { return m.name == "locked"; }))
        << t.object << " trial " << t.trial;
    EXPECT_FALSE(t.true_candidate.empty()) << t.object << " trial " << t.trial << ": truth " << t.world.truth.name;
    EXPECT_EQ(t.true_candidate == "locked", !t.openable) << t.object << " trial " << t.trial;
  }
}

// The latched door's candidates are perception's too: latched variants of the
// door's axes (the grasp is on a lever), and its truth is a latched one.
TEST(StudyTest, TheLatchedDoorsTrueCandidateIsAPerceivedLatchedOne) {
  for (int k = 0; k < 2; ++k) {
    const Trial t = MakeTrial("latched-door", kSeed, k);
    EXPECT_EQ(t.true_candidate.rfind("latched-", 0), 0u) << "trial " << k << ": '" << t.true_candidate << "'";
    EXPECT_TRUE(t.openable);
  }
}

TEST(StudyTest, AMaybeLockedCabinetThatIsLockedHasLockedAsItsTrueCandidate) {
  int locked = 0;
  for (int k = 0; k < 12 && locked == 0; ++k) {
    const Trial t = MakeTrial("maybe-locked", kSeed, k);
    if (t.openable) continue;
    ++locked;
    EXPECT_EQ(t.true_candidate, "locked") << "trial " << k;
    // Success for a locked truth is stopping with CANNOT_OPEN, nothing else.
    executive::EpisodeResult r;
    r.stop = executive::StopReason::kCannotOpen;
    EXPECT_TRUE(StudySuccess(t, r));
    r.stop = executive::StopReason::kUnexplained;
    EXPECT_FALSE(StudySuccess(t, r));
  }
  EXPECT_EQ(locked, 1) << "no locked truth in 12 trials of seed " << kSeed;
}

TEST(StudyTest, AnUnknownObjectIsRejectedWithTheKnownOnes) {
  StudyOptions o;
  o.objects = {"wardrobe"};
  const std::string error = ErrorOf([&] { RunStudy(o); });
  EXPECT_THAT(error, HasSubstr("objects[0]: unknown object 'wardrobe'"));
  EXPECT_THAT(error, HasSubstr("cabinet, drawer, latched-door, fridge, maybe-locked"));
}

TEST(StudyTest, OnlyTheChosenTrialsRunWithTheTrialsTheyWouldHaveHad) {
  StudyOptions o;
  o.objects = {"cabinet"};
  o.trials = 3;
  o.seed = kSeed;
  o.strategies = {Strategy::kOracle};
  o.only_trials = {2};
  const StudyResult r = RunStudy(o);
  ASSERT_EQ(r.trials.size(), 1u);
  EXPECT_EQ(r.trials[0].trial, 2);
  EXPECT_EQ(r.trials[0].seed, TrialSeed(kSeed, 2));
  ASSERT_EQ(r.episodes.size(), 1u);
  EXPECT_EQ(r.episodes[0].trial, 2);
  EXPECT_TRUE(r.episodes[0].success) << r.episodes[0].reason;
}

// Perception's candidates move a door as one body: every movable marker
// (the grasp aside: on the latched door it rides the handle) lies on one
// body of each candidate's tree at the start. Seeds 1 and 3 hold trials
// whose door markers are farther apart than the 0.5 m radius and were each
// joined to the frame alone (seed 3 trial 6 of the fridge and the latched
// door, seed 1 trial 18 of the fridge), so the door was two bodies.
TEST(StudyTest, EveryPerceivedCandidateMovesItsMovableMarkersAsOneBody) {
  for (const char* object : {"fridge", "latched-door", "cabinet", "drawer", "maybe-locked"}) {
    for (const auto& [seed, trial] : std::vector<std::pair<std::uint64_t, int>>{
             {1, 17}, {1, 18}, {1, 19}, {3, 5}, {3, 6}, {3, 7}}) {
      const Trial t = MakeTrial(object, seed, trial);
      const VertexTable table(t.problem.vertices);
      const State x = table.start_state();
      for (std::size_t c = 0; c < t.problem.candidates.size(); ++c) {
        const GkGraph graph(table, t.problem.candidates[c], "candidate");
        const BodyTreeResult tree = graph.BuildBodyTree(x, graph.ActiveModes(x));
        ASSERT_EQ(tree.error, TreeError::kNone) << object << " seed " << seed << " trial " << trial;
        std::set<int> bodies;
        for (std::size_t k = 0; k < t.problem.vertices.size(); ++k) {
          const Vertex& v = t.problem.vertices[k];
          if (!v.fixed && v.id != "grasp") bodies.insert(tree.tree.body_of_vertex[k]);
        }
        EXPECT_EQ(bodies.size(), 1u) << object << " seed " << seed << " trial " << trial << " candidate "
                                     << t.problem.candidates[c].name;
      }
    }
  }
}

// The episodes those split doors failed (UNEXPLAINED: the push moved only
// the grasped part) now reach the goal, the oracle's and gkplan's.
TEST(StudyTest, TheFridgesWithDoorMarkersFartherApartThanTheRadiusOpen) {
  for (const auto& [seed, trial] : std::vector<std::pair<std::uint64_t, int>>{{3, 6}, {1, 18}}) {
    StudyOptions o;
    o.objects = {"fridge"};
    o.trials = 25;
    o.seed = seed;
    o.strategies = {Strategy::kGkplan, Strategy::kOracle};
    o.only_trials = {trial};
    o.robot_urdf = GKPLAN_PR2_ARM_URDF;
    const StudyResult r = RunStudy(o);
    ASSERT_EQ(r.episodes.size(), 2u);
    for (const EpisodeRow& e : r.episodes) {
      EXPECT_TRUE(e.success) << "seed " << seed << " trial " << trial << " " << e.strategy << ": " << e.reason;
    }
  }
}

// MakeWorld's camera shows a marker of the moving part wherever it can:
// without one perception has nothing on the door to hang the grasp on. The
// latched door's seed 10 trial 5 put all four door tags below the view (they
// lie 0.3-0.9 m under the lever, the frame tags 0.9-1.1 m above it), and every
// strategy stopped before acting ("no candidates perceived").
TEST(StudyTest, EveryStudyWorldsCameraShowsAMarkerOfTheMovingPart) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      for (int trial = 0; trial < 10; ++trial) {
        const WorldSpec w = MakeWorld(MakeScenario(name, TrialSeed(seed, trial)));
        const CameraView view = ViewOf(w, w.camera.X_WC);
        EXPECT_TRUE(view.grasp_in_view) << name << " seed " << seed << " trial " << trial;
        EXPECT_GE(view.fixed_in_view, 1) << name << " seed " << seed << " trial " << trial;
        EXPECT_GE(view.moving_in_view, 1) << name << " seed " << seed << " trial " << trial;
      }
    }
  }
}

TEST(StudyTest, TheLatchedDoorWhoseDoorTagsLieBelowTheLeverIsPerceivedAndOpens) {
  const Trial t = MakeTrial("latched-door", 10, 5);
  EXPECT_FALSE(t.problem.candidates.empty()) << ::testing::PrintToString(t.warnings);
  EXPECT_FALSE(t.true_candidate.empty());
  StudyOptions o;
  o.objects = {"latched-door"};
  o.trials = 10;
  o.seed = 10;
  o.strategies = {Strategy::kGkplan, Strategy::kOracle};
  o.only_trials = {5};
  o.robot_urdf = GKPLAN_PR2_ARM_URDF;
  const StudyResult r = RunStudy(o);
  ASSERT_EQ(r.episodes.size(), 2u);
  for (const EpisodeRow& e : r.episodes) EXPECT_TRUE(e.success) << e.strategy << ": " << e.reason;
}

// A door whose markers are all out of sight gives no candidates, and the
// warning names what is missing.
TEST(StudyTest, ADoorWithNoMarkerInSightIsReportedAsSuch) {
  WorldSpec w = MakeWorld(MakeScenario("latched-door", TrialSeed(1, 0)));
  std::vector<SceneMarker> frame_only;
  for (const SceneMarker& m : w.markers) {
    for (const Vertex& v : w.vertices) {
      if (v.id == m.vertex && v.fixed) frame_only.push_back(m);
    }
  }
  ASSERT_LT(frame_only.size(), w.markers.size());
  w.markers = frame_only;
  const simworld::SimWorld world(w);
  const executive::PerceivedProblem p = executive::PerceiveProblem(world);
  EXPECT_TRUE(p.problem.candidates.empty());
  EXPECT_THAT(p.warnings, ::testing::Contains(HasSubstr("no marker seen on the grasped panel (rectangle ")));
  EXPECT_THAT(p.warnings, ::testing::Contains(HasSubstr("expected at least one marker on the part that moves")));
}

TEST(StudyTest, AChosenTrialOutsideTheTrialsIsRejectedNamingIt) {
  StudyOptions o;
  o.objects = {"cabinet"};
  o.trials = 3;
  o.only_trials = {1, 3};
  EXPECT_THAT(ErrorOf([&] { RunStudy(o); }), HasSubstr("only_trials[1]: 3 (expected in [0, 3))"));
}

TEST(StudyTest, AReasonWithACommaIsQuotedInTheCsv) {
  EpisodeRow r;
  r.object = "cabinet";
  r.strategy = "gkplan";
  r.reason = "cannot open: stuck (candidates left: a, b)";
  r.final_belief_truth = 0.5;
  const std::string csv = EpisodesCsv({r});
  EXPECT_THAT(csv, HasSubstr(",\"cannot open: stuck (candidates left: a, b)\",0,0,0.500000\n"));
}

TEST(StudyTest, TheCsvFilesReadBackToTheSameRows) {
  EpisodeRow e;
  e.object = "drawer";
  e.trial = 4;
  e.strategy = "identify-first";
  e.success = true;
  e.reason = "goal reached: 'v7' moved 0.301 m, \"quoted\"";
  e.actions = 8;
  e.replans = 2;
  e.final_belief_truth = 0.25;
  EpisodeRow none = e;
  none.final_belief_truth.reset();
  const std::vector<EpisodeRow> back = ParseEpisodesCsv(EpisodesCsv({e, none}), "episodes.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].reason, e.reason);
  EXPECT_EQ(back[0].trial, 4);
  EXPECT_TRUE(back[0].success);
  EXPECT_EQ(back[0].final_belief_truth, 0.25);
  EXPECT_FALSE(back[1].final_belief_truth.has_value());
  PlanRow p{"cabinet", 2, "gkplan", 1, 3.25, 107, 2380, 31};
  const std::vector<PlanRow> plans = ParsePlansCsv(PlansCsv({p}), "plans.csv");
  ASSERT_EQ(plans.size(), 1u);
  EXPECT_EQ(plans[0].expansions, 107u);
  EXPECT_EQ(plans[0].planning_ms, 3.25);
}

TEST(StudyTest, ACsvWithAnotherHeaderIsRejectedNamingTheFile) {
  EXPECT_THAT(ErrorOf([&] { ParsePlansCsv("object,trial\ncabinet,1\n", "runs/plans.csv"); }),
              HasSubstr("runs/plans.csv: line 1: header 'object,trial' (expected 'object,trial,strategy"));
}

TEST(StudyTest, SummaryCountsSuccessesAndTheNinetiethPercentileOfActions) {
  StudyResult r;
  for (int k = 0; k < 10; ++k) {
    EpisodeRow e;
    e.object = "drawer";
    e.strategy = "gkplan";
    e.success = k < 9;
    e.actions = k + 1;
    r.episodes.push_back(e);
  }
  const std::vector<Summary> s = Summarise(r);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_DOUBLE_EQ(s[0].success_rate, 0.9);
  EXPECT_DOUBLE_EQ(s[0].mean_actions, 5.0);        // 1..9
  EXPECT_NEAR(s[0].p90_actions, 8.2, 1e-12);       // 1..9 at q = 0.9
}

}  // namespace
}  // namespace gkplan::study
