// SPDX-License-Identifier: Apache-2.0
// The study's model episodes (RunModelEpisodes: each perceived candidate as
// the truth, simulated with core's kinematic SIM), their summary, the paired
// comparison against gkplan, the table by truth, and perception's prior on
// the locked candidate as a study option. The trials are real: the Bullet
// world rendered and perceived by the real pipeline; the planner is the real
// in-process one.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "core/sim/simulator.h"
#include "robot_bridge/study/study.h"
#include "tests/unit/error_of.h"

namespace gkplan::study {
namespace {

using ::gkplan::testing::ErrorOf;
using ::testing::HasSubstr;

constexpr std::uint64_t kSeed = 1;

double PriorOf(const Trial& t, const std::string& candidate) {
  for (std::size_t k = 0; k < t.problem.candidates.size(); ++k) {
    if (t.problem.candidates[k].name == candidate) return t.problem.belief.at(k);
  }
  return -1.0;
}

// In the model the world is what the planner predicts, so the executive
// follows gkplan's policy to its goal on every candidate and the episodes,
// weighted by the prior, cost what the planner said the first plan would:
// its expected cost, which with per_action = 1, per_meter = 0 and no dead
// end (no locked candidate, every hinge can open the knob's door) is the
// expected number of actions.
TEST(StudyModelTest, GkplansModelEpisodesAddUpToItsFirstPlansExpectedCost) {
  // Exactly without a goal margin. With one the first plan asks for the goal
  // plus the margin and may count an action that the model's episode, which
  // stops at the goal itself, never takes: then the episodes add up to at
  // most the plan's expected cost.
  executive::PerceiveOptions perceive;
  perceive.pipeline.locked_prior = 0.0;
  for (const double margin : {0.0, 0.004}) {
    StudyOptions options;
    options.executive.initial_goal_margin = margin;
    for (int k = 0; k < 3; ++k) {
      const Trial t = MakeTrial("maybe-locked", kSeed, k, perceive);
      const std::vector<ModelRow> rows = RunModelEpisodes(t, Strategy::kGkplan, options, nullptr);
      ASSERT_EQ(rows.size(), t.problem.candidates.size()) << "trial " << k;
      double expected = 0.0, prior = 0.0;
      for (const ModelRow& r : rows) {
        EXPECT_TRUE(r.success) << "trial " << k << " " << r.candidate << ": " << r.reason;
        EXPECT_GE(r.actions, 1) << r.candidate;
        expected += r.prior * r.actions;
        prior += r.prior;
      }
      EXPECT_NEAR(prior, 1.0, 1e-9);
      if (margin == 0.0) {
        EXPECT_NEAR(expected, rows[0].plan_expected_cost, 1e-6) << "trial " << k;
      } else {
        EXPECT_LE(expected, rows[0].plan_expected_cost + 1e-6) << "trial " << k << ", margin " << margin;
      }
    }
  }
}

// The oracle's plan for one candidate is LAO*'s optimum for that candidate
// alone; gkplan's branch for it is one policy among those, so in the model
// no candidate takes the oracle more actions than gkplan.
TEST(StudyModelTest, OnNoCandidateDoesTheOracleNeedMoreModelActionsThanGkplan) {
  const Trial t = MakeTrial("maybe-locked", kSeed, 1);
  StudyOptions options;
  const std::vector<ModelRow> gkplan = RunModelEpisodes(t, Strategy::kGkplan, options, nullptr);
  const std::vector<ModelRow> oracle = RunModelEpisodes(t, Strategy::kOracle, options, nullptr);
  ASSERT_EQ(gkplan.size(), oracle.size());
  for (std::size_t c = 0; c < gkplan.size(); ++c) {
    ASSERT_EQ(gkplan[c].candidate, oracle[c].candidate);
    EXPECT_TRUE(oracle[c].success) << oracle[c].candidate << ": " << oracle[c].reason;
    EXPECT_LE(oracle[c].actions, gkplan[c].actions) << oracle[c].candidate;
  }
}

// With perception's locked candidate the model episode whose truth is locked
// ends as the study counts success for a locked truth: CANNOT_OPEN.
TEST(StudyModelTest, TheModelEpisodeOfTheLockedCandidateStopsWithCannotOpen) {
  const Trial t = MakeTrial("maybe-locked", kSeed, 0);
  const StudyOptions options;
  const std::vector<ModelRow> rows = RunModelEpisodes(t, Strategy::kGkplan, options, nullptr);
  const auto locked = std::find_if(rows.begin(), rows.end(), [](const ModelRow& r) { return r.candidate == "locked"; });
  ASSERT_NE(locked, rows.end());
  EXPECT_TRUE(locked->success) << locked->reason;
  EXPECT_EQ(locked->reason.rfind("cannot open", 0), 0u) << locked->reason;
  EXPECT_DOUBLE_EQ(locked->prior, PriorOf(t, "locked"));
  // The planner's expected cost carries the dead end at dead_end_cost per
  // unit of belief on it: more than 1000 × 0.1.
  EXPECT_GT(locked->plan_expected_cost, 1000.0 * PriorOf(t, "locked"));
}

// The cabinet's hinge on the handle's side cannot open the door 0.3 m at
// the handle: under it, stopping with CANNOT_OPEN is the right end.
TEST(StudyModelTest, UnderACandidateThatCannotReachTheGoalStoppingWithCannotOpenIsASuccess) {
  const Trial t = MakeTrial("cabinet", kSeed, 0);
  const StudyOptions options;
  const std::vector<ModelRow> rows = RunModelEpisodes(t, Strategy::kGkplan, options, nullptr);
  int cannot_open = 0;
  for (const ModelRow& r : rows) {
    EXPECT_TRUE(r.success) << r.candidate << ": " << r.reason;
    if (r.reason.rfind("cannot open", 0) == 0) ++cannot_open;
  }
  // The lock and at least the hinge through the handle.
  EXPECT_GE(cannot_open, 2);
}

TEST(StudyModelTest, TheLockedPriorOfTheStudyIsTheOneEveryTrialPlansWith) {
  StudyOptions o;
  o.objects = {"maybe-locked"};
  o.trials = 1;
  o.seed = kSeed;
  o.strategies = {Strategy::kOracle};
  o.locked_prior = 1.0 / 6.0;
  const StudyResult r = RunStudy(o);
  ASSERT_EQ(r.trials.size(), 1u);
  const Trial& t = r.trials[0];
  EXPECT_NEAR(PriorOf(t, "locked"), 1.0 / 6.0, 1e-12);
  for (std::size_t k = 0; k < t.problem.candidates.size(); ++k) {
    if (t.problem.candidates[k].name != "locked") {
      EXPECT_NEAR(t.problem.belief[k], (5.0 / 6.0) / static_cast<double>(t.problem.candidates.size() - 1), 1e-12);
    }
  }
}

TEST(StudyModelTest, ALockedPriorOutsideZeroToOneIsRejectedNamingIt) {
  StudyOptions o;
  o.objects = {"maybe-locked"};
  o.trials = 1;
  o.locked_prior = 1.0;
  EXPECT_THAT(ErrorOf([&] { RunStudy(o); }), HasSubstr("locked_prior: 1 (expected 0 <= p < 1)"));
}

TEST(StudyModelTest, ASimBackendThisProcessLacksIsRejectedNamingIt) {
  // This test binary never registers the Bullet backend.
  ASSERT_FALSE(HasSimulatorBackend(SimBackend::kBullet));
  StudyOptions o;
  o.objects = {"maybe-locked"};
  o.trials = 1;
  o.sim = SimBackend::kBullet;
  EXPECT_THAT(ErrorOf([&] { RunStudy(o); }), HasSubstr("sim: BULLET (this backend is not registered in this process"));
}

TEST(StudyModelTest, WithOnlyModelEpisodesNoEpisodeRunsOnTheSimulatedWorld) {
  StudyOptions o;
  o.objects = {"maybe-locked"};
  o.trials = 1;
  o.seed = kSeed;
  o.strategies = {Strategy::kOracle};
  o.model = true;
  o.world_episodes = false;
  const StudyResult r = RunStudy(o);
  EXPECT_TRUE(r.episodes.empty());
  EXPECT_TRUE(r.plans.empty());
  ASSERT_EQ(r.trials.size(), 1u);
  ASSERT_EQ(r.model.size(), r.trials[0].problem.candidates.size());
  for (const ModelRow& m : r.model) EXPECT_TRUE(m.success) << m.candidate << ": " << m.reason;
  o.model = false;
  EXPECT_THAT(ErrorOf([&] { RunStudy(o); }), HasSubstr("world_episodes: false and model: false"));
}

TEST(StudyModelTest, TheTrialsCsvReadsBackTheTruthsOfItsTrials) {
  StudyResult r;
  Trial t;
  t.object = "maybe-locked";
  t.trial = 7;
  t.seed = 499582500;
  t.world.truth.name = "hinge-left";
  t.true_candidate = "rect1-hinge-0";
  r.trials.push_back(t);
  t.trial = 8;
  t.world.truth.name = "locked";
  t.true_candidate = "locked";
  r.trials.push_back(t);
  const std::string dir = ::testing::TempDir() + "/study-model-test-trials";
  WriteStudyRecords(r, dir);
  std::ifstream in(dir + "/trials.csv");
  const std::string csv((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::vector<Trial> back = ParseTrialsCsv(csv, "trials.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].trial, 7);
  EXPECT_EQ(back[0].seed, 499582500u);
  EXPECT_EQ(back[0].world.truth.name, "hinge-left");
  EXPECT_EQ(back[0].true_candidate, "rect1-hinge-0");
  EXPECT_TRUE(back[0].openable);
  EXPECT_FALSE(back[1].openable);
  std::filesystem::remove_all(dir);
}

ModelRow Row(int trial, const std::string& strategy, const std::string& candidate, double prior, int actions,
             bool truth = false, bool success = true) {
  ModelRow r;
  r.object = "maybe-locked";
  r.trial = trial;
  r.strategy = strategy;
  r.candidate = candidate;
  r.prior = prior;
  r.actions = actions;
  r.truth = truth;
  r.success = success;
  r.plan_expected_cost = 100.0 + trial;
  return r;
}

TEST(StudyModelTest, TheModelSummaryWeighsEveryCandidateByItsPrior) {
  // Trial 0: 0.75 × 8 + 0.25 × 4 = 7; trial 1: 0.5 × 6 + 0.5 × 10 = 8.
  const std::vector<ModelRow> rows = {Row(0, "gkplan", "a", 0.75, 8, true), Row(0, "gkplan", "b", 0.25, 4),
                                      Row(1, "gkplan", "a", 0.5, 6), Row(1, "gkplan", "b", 0.5, 10, true, false)};
  const std::vector<ModelSummary> s = SummariseModel(rows);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].trials, 2);
  EXPECT_DOUBLE_EQ(s[0].expected_actions, 7.5);
  EXPECT_DOUBLE_EQ(s[0].se_expected_actions, 0.5);  // s.d. √0.5 over √2 trials
  EXPECT_DOUBLE_EQ(s[0].expected_success, 0.75);     // (1 + 0.5) / 2
  EXPECT_DOUBLE_EQ(s[0].truth_actions, 9.0);         // 8 and 10
  EXPECT_DOUBLE_EQ(s[0].plan_expected_cost, 100.5);  // 100 on trial 0, 101 on trial 1
  EXPECT_THAT(ModelMarkdown(s), HasSubstr("| maybe-locked | gkplan | 2 | 7.500 ± 0.500 | 75.0% | 9.00 | 100.500 |"));
  EXPECT_THAT(ModelCsv(rows), HasSubstr("maybe-locked,1,gkplan,b,0.500000,true,false,,10,0,101.000000\n"));
}

EpisodeRow Episode(int trial, const std::string& strategy, int actions, bool success = true) {
  EpisodeRow e;
  e.object = "maybe-locked";
  e.trial = trial;
  e.strategy = strategy;
  e.actions = actions;
  e.success = success;
  return e;
}

TEST(StudyModelTest, ThePairedComparisonTakesTheDifferenceTrialByTrialOverTheTrialsBothSucceededIn) {
  // Differences most-likely − gkplan: −1, −1, +1, 0; trial 4 failed for most-likely.
  const std::vector<EpisodeRow> episodes = {
      Episode(0, "gkplan", 8), Episode(0, "most-likely", 7), Episode(1, "gkplan", 8), Episode(1, "most-likely", 7),
      Episode(2, "gkplan", 7), Episode(2, "most-likely", 8), Episode(3, "gkplan", 7), Episode(3, "most-likely", 7),
      Episode(4, "gkplan", 7), Episode(4, "most-likely", 30, false)};
  const std::vector<Paired> p = SummarisePaired(episodes, "gkplan");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].strategy, "most-likely");
  EXPECT_EQ(p[0].trials, 4);
  EXPECT_DOUBLE_EQ(p[0].mean_actions, 7.25);
  EXPECT_DOUBLE_EQ(p[0].baseline_mean_actions, 7.5);
  EXPECT_DOUBLE_EQ(p[0].mean_difference, -0.25);
  // s.d. of (−1, −1, 1, 0) is √(2.75 / 3); over √4.
  EXPECT_NEAR(p[0].se_difference, std::sqrt(2.75 / 3.0) / 2.0, 1e-12);
  EXPECT_EQ(p[0].fewer, 2);
  EXPECT_EQ(p[0].same, 1);
  EXPECT_EQ(p[0].more, 1);
  EXPECT_THAT(PairedMarkdown(p), HasSubstr("| maybe-locked | most-likely | gkplan | 4 | 7.250 ± 0.250 | 7.500 ± 0.289 | "
                                           "-0.250 ± 0.479 | 2 | 1 | 1 |"));
}

TEST(StudyModelTest, TheTableByTruthGroupsEachStrategysEpisodesByTheTrialsTrueCandidate) {
  StudyResult r;
  for (int k = 0; k < 3; ++k) {
    Trial t;
    t.object = "maybe-locked";
    t.trial = k;
    t.true_candidate = k < 2 ? "rect1-hinge-0" : "locked";
    t.world.truth.name = k < 2 ? "hinge-left" : "locked";
    r.trials.push_back(t);
  }
  r.episodes = {Episode(0, "gkplan", 8), Episode(0, "most-likely", 7), Episode(1, "gkplan", 9),
                Episode(1, "most-likely", 7, false), Episode(2, "gkplan", 7), Episode(2, "most-likely", 7)};
  const std::string md = ByTruthMarkdown(r);
  EXPECT_THAT(md, HasSubstr("| object | true candidate (truth) | trials | gkplan | most-likely |"));
  EXPECT_THAT(md, HasSubstr("| maybe-locked | rect1-hinge-0 (hinge-left) | 2 | 8.50 (2 of 2) | 7.00 (1 of 2) |"));
  EXPECT_THAT(md, HasSubstr("| maybe-locked | locked | 1 | 7.00 (1 of 1) | 7.00 (1 of 1) |"));
}

}  // namespace
}  // namespace gkplan::study
