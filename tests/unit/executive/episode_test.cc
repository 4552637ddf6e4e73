// SPDX-License-Identifier: Apache-2.0
// Episodes of Algorithm 3 in the in-process kinematic world (the true
// mechanism of a bundled scenario, noisy camera) with the in-process planner.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <set>
#include <string>
#include <utility>

#include "core/scenarios/scenarios.h"
#include "core/util/format.h"
#include "robot_bridge/executive/episode_json.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/kinematic_world.h"

namespace gkplan::executive {
namespace {

using ::testing::HasSubstr;

constexpr double kCameraNoise = 0.002;  // [m] per coordinate
constexpr std::uint64_t kMaxExpansions = 20000;  // per plan: deterministic, no clock

EpisodeResult RunScenario(const Scenario& s, std::uint64_t seed, KinematicWorldOptions world_options = {},
                          ExecutiveOptions options = {}) {
  world_options.seed = seed;
  world_options.position_noise = kCameraNoise;
  KinematicWorld world = MakeScenarioWorld(s, world_options);
  InProcessPlannerOptions planner_options;
  planner_options.max_expansions = kMaxExpansions;
  InProcessPlanner planner(planner_options);
  EpisodeResult r = RunEpisode(s.problem, world, planner, options);
  r.true_candidate = TrueCandidate(s.problem.candidates[s.truth], s.problem.vertices, s.problem.candidates);
  return r;
}

std::string Describe(const EpisodeResult& r) {
  std::string out = Format("{} ({}), {} actions, {} replans\n", r.reason, ToString(r.stop), r.actions, r.replans);
  for (const StepRecord& s : r.steps) {
    out += Format("  step {} node {} action {}: {}{}\n", s.index, s.node, s.action, s.match,
                  s.replanned ? " [replanned]" : "");
  }
  return out;
}

// Regression: replans once asked the planner for the rest of the displacement
// measured from the current state, which the latched door's lever satisfied by
// swinging back; it see-sawed until the step budget ran out. Replans now send
// the episode's start as Goal.origin.
TEST(EpisodeTest, EveryOpenableScenarioOpensForSeedsOneToTen) {
  for (const std::string name : {"drawer", "cabinet", "latched-door", "fridge", "maybe-locked-cabinet"}) {
    std::set<std::string> truths;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      truths.insert(s.problem.candidates[s.truth].name);
      if (name == "maybe-locked-cabinet" && s.problem.candidates[s.truth].name == "locked") continue;
      const EpisodeResult r = RunScenario(s, seed);
      EXPECT_TRUE(r.success) << name << " seed " << seed << " truth " << s.problem.candidates[s.truth].name << ": "
                             << Describe(r);
      EXPECT_EQ(r.true_candidate, s.problem.candidates[s.truth].name);
    }
    // The seeds draw both hinge sides of the doors (and several truths of
    // the maybe-locked cabinet), so both are exercised.
    if (name != "drawer") {
      EXPECT_GE(truths.size(), 2u) << name;
    }
  }
}

TEST(EpisodeTest, LockedCabinetIsProbedAlongEveryAxisThenStopsWithCannotOpenNamingTheCandidates) {
  // Every candidate says nothing moves (the plan is infeasible at once);
  // before that verdict the executive pushes along the six axes of the grasp
  // vertex's frame (docs/executive.md, "Probing before cannot open").
  const Scenario s = MakeScenario("locked-cabinet", 1);
  const EpisodeResult r = RunScenario(s, 1);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.stop, StopReason::kCannotOpen) << Describe(r);
  EXPECT_THAT(r.reason, HasSubstr("cannot open: no policy reaches the goal"));
  EXPECT_THAT(r.reason, HasSubstr("6 probes along the untried axes of 'grasp''s start frame moved nothing"));
  EXPECT_THAT(r.reason, HasSubstr("(candidates left: locked"));
  EXPECT_EQ(r.actions, 6) << Describe(r);
  for (const StepRecord& step : r.steps) EXPECT_EQ(step.action, -1) << Describe(r);
  EXPECT_TRUE(r.fits.empty());
  ASSERT_EQ(r.plans.size(), 1u);
  EXPECT_EQ(r.plans[0].status, "INFEASIBLE");
}

TEST(EpisodeTest, LockedCabinetWithoutModelRepairStopsWithCannotOpenBeforeAnyAction) {
  const Scenario s = MakeScenario("locked-cabinet", 1);
  ExecutiveOptions options;
  options.fit_models = false;
  const EpisodeResult r = RunScenario(s, 1, {}, options);
  EXPECT_EQ(r.stop, StopReason::kCannotOpen);
  EXPECT_THAT(r.reason, HasSubstr("locked, hinges-left-right, slide-and-hinge-top"));
  EXPECT_EQ(r.actions, 0);  // infeasible at once: nothing to try
}

TEST(EpisodeTest, ProbesOfALockedDoorNeverRepeatAPushAlreadyMade) {
  // A probe skips an axis some force already pushed along (cosine above
  // 0.9), so a locked door costs at most six probes after the plan's pushes.
  std::uint64_t seed = 1;
  while (MakeScenario("maybe-locked-cabinet", seed).problem.candidates[MakeScenario("maybe-locked-cabinet", seed).truth]
             .name != "locked") {
    ++seed;
  }
  const Scenario s = MakeScenario("maybe-locked-cabinet", seed);
  const EpisodeResult r = RunScenario(s, seed);
  EXPECT_EQ(r.stop, StopReason::kCannotOpen) << Describe(r);
  EXPECT_THAT(r.reason, HasSubstr("along the untried axes")) << Describe(r);
  int probes = 0;
  for (const StepRecord& step : r.steps) {
    if (step.action >= 0) continue;
    ++probes;
    for (const StepRecord& earlier : r.steps) {
      if (&earlier == &step) break;
      EXPECT_LE(step.force.normalized().dot(earlier.force.normalized()), 0.9 + 1e-9)
          << "probe " << step.index << " repeats the push of step " << earlier.index << "\n" << Describe(r);
    }
  }
  EXPECT_GE(probes, 1) << Describe(r);
  EXPECT_LE(probes, 6) << Describe(r);
}

TEST(EpisodeTest, MaybeLockedCabinetThatIsLockedStopsWithCannotOpenAfterTrying) {
  std::uint64_t seed = 1;
  while (MakeScenario("maybe-locked-cabinet", seed).truth != 5) ++seed;
  const Scenario s = MakeScenario("maybe-locked-cabinet", seed);
  const EpisodeResult r = RunScenario(s, seed);
  EXPECT_EQ(r.stop, StopReason::kCannotOpen) << Describe(r);
  EXPECT_THAT(r.reason, HasSubstr("(candidates left: locked)"));
  EXPECT_GT(r.actions, 0);
  ASSERT_FALSE(r.final_belief.empty());
  EXPECT_EQ(r.final_belief.back().first, "locked");
  EXPECT_DOUBLE_EQ(r.final_belief.back().second, 1.0);
}

TEST(EpisodeTest, TrueMechanismMissingFromTheCandidatesStopsWithNoCandidateExplains) {
  // The cabinet hinged on its left, planned with every candidate but the
  // left hinge: what the camera sees after the first moves fits none.
  Scenario s = MakeScenario("cabinet", 2);
  ASSERT_EQ(s.problem.candidates[s.truth].name, "hinge-left");
  const Mechanism truth = s.problem.candidates[s.truth];
  KinematicWorldOptions world_options;
  world_options.seed = 2;
  world_options.position_noise = kCameraNoise;
  KinematicWorld world(s.problem.vertices, truth, "grasp", world_options);
  s.problem.candidates.erase(s.problem.candidates.begin() + s.truth);
  s.problem.belief.assign(s.problem.candidates.size(), 1.0 / s.problem.candidates.size());
  InProcessPlannerOptions planner_options;
  planner_options.max_expansions = kMaxExpansions;
  InProcessPlanner planner(planner_options);
  // Without model repair (docs/fit.md): the missing hinge is then fitted.
  ExecutiveOptions options;
  options.fit_models = false;
  const EpisodeResult r = RunEpisode(s.problem, world, planner, options);
  EXPECT_EQ(r.stop, StopReason::kUnexplained) << Describe(r);
  EXPECT_THAT(r.reason, HasSubstr("no candidate explains the observation"));
  EXPECT_THAT(r.reason, ::testing::ContainsRegex("vertex '(tag[0-9]+|grasp)' disagrees most"));
  EXPECT_EQ(TrueCandidate(truth, s.problem.vertices, s.problem.candidates), "");
}

TEST(EpisodeTest, AMarkerHiddenForSeveralStepsIsEstimatedAndLeftOutOfTheBeliefUpdates) {
  // The drawer's second marker v8, hidden in the observations of commands 1
  // to 4: it is estimated through its rigid body (v8 rides with the handle
  // v7), and the belief updates of those steps use only what was seen.
  constexpr std::uint64_t kHiddenUntil = 4;
  int updates_while_hidden = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Scenario s = MakeScenario("drawer", seed);
    KinematicWorldOptions world_options;
    world_options.occlusions.push_back({{"v8"}, 1, kHiddenUntil});
    const EpisodeResult r = RunScenario(s, seed, world_options);
    EXPECT_TRUE(r.success) << "seed " << seed << ": " << Describe(r);
    for (const StepRecord& step : r.steps) {
      const bool hidden = step.index < static_cast<int>(kHiddenUntil);
      std::vector<std::string> seen;
      for (const VertexObservation& v : step.observed) seen.push_back(v.id);
      if (hidden) {
        EXPECT_THAT(seen, ::testing::Not(::testing::Contains("v8"))) << step.index;
        ASSERT_EQ(step.estimated.size(), 1u) << step.index;
        EXPECT_EQ(step.estimated[0].id, "v8");
        EXPECT_THAT(step.update_vertices, ::testing::Not(::testing::Contains("v8"))) << step.index;
        if (!step.update_vertices.empty()) ++updates_while_hidden;
      } else {
        EXPECT_THAT(seen, ::testing::Contains("v8")) << step.index;
        EXPECT_TRUE(step.estimated.empty()) << step.index;
        if (!step.update_vertices.empty()) {
          EXPECT_THAT(step.update_vertices, ::testing::Contains("v8"));
        }
      }
    }
  }
  // Some surprise fell while v8 was out of view, so the rule was exercised.
  EXPECT_GT(updates_while_hidden, 0);
}

TEST(EpisodeTest, AHiddenMarkerIsEstimatedThroughItsRigidBody) {
  // v8 hidden from the first command on: its estimate keeps its pose relative
  // to v7 (seen) from the last time both were known, so it tracks the truth
  // within the camera noise.
  const Scenario s = MakeScenario("drawer", 2);
  KinematicWorldOptions world_options;
  world_options.seed = 2;
  world_options.position_noise = kCameraNoise;
  world_options.occlusions.push_back({{"v8"}, 1, 100});
  KinematicWorld world = MakeScenarioWorld(s, world_options);
  InProcessPlanner planner;
  ExecutiveOptions options;
  options.max_actions = 3;
  const EpisodeResult r = RunEpisode(s.problem, world, planner, options);
  ASSERT_EQ(r.actions, 3) << r.reason;
  // Seen v7 and the v7-v8 offset carry noise: 2 draws of 3 coordinates at
  // 2 mm, well inside 5 sigma of each.
  for (const StepRecord& step : r.steps) {
    ASSERT_EQ(step.estimated.size(), 1u);
    EXPECT_EQ(step.estimated[0].id, "v8");
    EXPECT_FALSE(step.estimated[0].visible);
  }
  const Eigen::Vector3d estimate = r.steps.back().estimated[0].X_WV.translation();
  EXPECT_LT((estimate - world.state()[7].translation()).norm(), 10 * kCameraNoise);
  // Not merely left where it was: the drawer moved it by more than that.
  EXPECT_GT((world.state()[7].translation() - s.problem.vertices[7].pose.translation()).norm(), 0.1);
}

/// A slide pulled at `grasp`, two candidates: `together` (prior 0.7) slides
/// the tag `d` with the grasp and the tag `h` rigid on d; `apart` (0.3) slides
/// the grasp alone and keeps d, with h on it, on the base. Under both, h is
/// one body with d; only under `together` is it one body with the grasp, 5 cm
/// from h against d's 15 cm.
Problem HiddenTagOnAnUncertainBody() {
  auto vertex = [](const char* id, double x, double y, bool fixed) {
    Vertex v;
    v.id = id;
    v.pose = Eigen::Translation3d(x, y, 0.0) * Eigen::Isometry3d::Identity();
    v.fixed = fixed;
    return v;
  };
  auto edge = [](const char* from, const char* to, JointType type) {
    Joint j;
    j.type = type;
    if (type == JointType::kPrismatic) {
      j.axis = Eigen::Vector3d::UnitX();
      j.lower = -0.02;  // [m] room for the noise of the first sighting
      j.upper = 0.5;    // [m]
    }
    Edge e;
    e.id = Format("{}-{}", from, to);
    e.from = from;
    e.to = to;
    e.modes.push_back({{}, j});
    return e;
  };
  Problem p;
  p.vertices = {vertex("base", 0.0, 0.0, true), vertex("grasp", 0.3, 0.0, false), vertex("h", 0.3, 0.05, false),
                vertex("d", 0.3, 0.2, false)};
  p.candidates = {
      {"together",
       {edge("base", "d", JointType::kPrismatic), edge("d", "grasp", JointType::kRigid),
        edge("d", "h", JointType::kRigid)}},
      {"apart",
       {edge("base", "grasp", JointType::kPrismatic), edge("base", "d", JointType::kRigid),
        edge("d", "h", JointType::kRigid)}},
  };
  p.belief = {0.7, 0.3};
  p.goal.vertex = "grasp";
  p.goal.displacement = 0.1;
  p.actions.forces = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
  p.actions.step = 0.05;
  return p;
}

// Regression (docs/perception.md, "Latched door seed 8 trial 5"): a hidden
// vertex was estimated through the bodies of the most likely candidate alone,
// so it rode along with the grasp that only that candidate put on its body;
// the true candidate left it behind, and the wrong offset stayed for the rest
// of the episode. It now follows a seen vertex that every candidate still
// possible puts on its body (d here).
TEST(EpisodeTest, AHiddenMarkerFollowsOnlyAVertexEveryPossibleCandidateKeepsOnItsBody) {
  const Problem p = HiddenTagOnAnUncertainBody();
  KinematicWorldOptions world_options;
  world_options.seed = 1;
  world_options.position_noise = kCameraNoise;
  world_options.occlusions.push_back({{"h"}, 1, 100});
  KinematicWorld world(p.vertices, p.candidates[1], "grasp", world_options);
  InProcessPlannerOptions planner_options;
  planner_options.max_expansions = kMaxExpansions;
  InProcessPlanner planner(planner_options);
  const EpisodeResult r = RunEpisode(p, world, planner);
  ASSERT_TRUE(r.success) << Describe(r);
  ASSERT_FALSE(r.steps.empty());
  EXPECT_EQ(r.plans.front().believed, "together");  // the most likely at step 0 puts h with the grasp
  const Eigen::Vector3d h = p.vertices[2].pose.translation();
  for (const StepRecord& step : r.steps) {
    ASSERT_EQ(step.estimated.size(), 1u) << step.index;
    EXPECT_EQ(step.estimated[0].id, "h");
    // The truth leaves h where it was; d's sightings and the d-h offset carry
    // the noise, far less than the 5 cm the grasp moves in a step.
    EXPECT_LT((step.estimated[0].X_WV.translation() - h).norm(), 10 * kCameraNoise) << Describe(r);
  }
  EXPECT_LT((world.state()[2].translation() - h).norm(), 1e-9);  // [m]
}

TEST(EpisodeTest, AStepBeyondTheArmsReachStopsNamingThePose) {
  const Scenario s = MakeScenario("drawer", 1);
  const Eigen::Vector3d handle = s.problem.vertices[6].pose.translation();  // v7
  // A shoulder 0.5 m to the side of the handle with 0.55 m of reach: the hand
  // runs out of arm once the drawer is 0.23 m out, before the 0.3 m goal.
  reach::SphereReachability arm(handle + Eigen::Vector3d(0.0, 0.5, 0.0), 0.55);
  ExecutiveOptions options;
  options.reachability = &arm;
  const EpisodeResult r = RunScenario(s, 1, {}, options);
  EXPECT_EQ(r.stop, StopReason::kUnreachable) << Describe(r);
  EXPECT_THAT(r.reason, ::testing::ContainsRegex(
                            R"(unreachable: step [0-9]+ commands the hand to \([-0-9.]+, [-0-9.]+, [-0-9.]+\) in W)"));
  EXPECT_THAT(r.reason, HasSubstr("beyond the 0.55 m reach"));
  EXPECT_GE(r.actions, 4);
  EXPECT_LT(r.actions, 7);
}

TEST(EpisodeTest, ALockProbeTheArmCannotReachIsSkippedAndNamedInTheVerdict) {
  // The locked cabinet (infeasible at once) with a shoulder 0.2 m behind the
  // grasp along its frame's x and 0.22 m of reach: the probe along +x (0.25 m
  // from the shoulder) is refused, the other five (0.15 m, 0.206 m) are sent.
  const Scenario s = MakeScenario("locked-cabinet", 1);
  const auto grasp = std::find_if(s.problem.vertices.begin(), s.problem.vertices.end(),
                                  [&](const Vertex& v) { return v.id == s.problem.goal.vertex; });
  ASSERT_NE(grasp, s.problem.vertices.end());
  const Eigen::Vector3d x_axis = grasp->pose.linear().col(0);
  reach::SphereReachability arm(grasp->pose.translation() - 0.2 * x_axis, 0.22);
  ExecutiveOptions options;
  options.reachability = &arm;
  const EpisodeResult r = RunScenario(s, 1, {}, options);
  EXPECT_EQ(r.stop, StopReason::kCannotOpen) << Describe(r);
  EXPECT_THAT(r.reason, HasSubstr("5 probes along the untried axes")) << Describe(r);
  EXPECT_THAT(r.reason, HasSubstr("out of the arm's reach: +x")) << Describe(r);
  EXPECT_EQ(r.actions, 5) << Describe(r);
  for (const StepRecord& step : r.steps) EXPECT_LT(step.force.dot(x_axis), 0.9) << Describe(r);
}

/// The episode record without the planning times, which are the only
/// clock-dependent values in it.
std::string Timeless(EpisodeResult r) {
  for (PlanRecord& p : r.plans) p.planning_ms = 0.0;
  return EpisodeToJson(r);
}

TEST(EpisodeTest, TheSameSeedGivesTheSameEpisode) {
  const Scenario s = MakeScenario("fridge", 4);
  const EpisodeResult a = RunScenario(s, 4);
  const EpisodeResult b = RunScenario(s, 4);
  EXPECT_EQ(Timeless(a), Timeless(b));
  EXPECT_GT(a.steps.size(), 0u);
  const EpisodeResult c = RunScenario(s, 5);  // other noise, another record
  EXPECT_NE(Timeless(a), Timeless(c));
}

/// The kinematic world with a faulty camera or link: `glitch` edits the
/// answer to command `at` (1-based) before the executive sees it.
class FaultyWorld final : public World {
 public:
  FaultyWorld(KinematicWorld inner, std::uint64_t at, std::function<void(WorldObservation&)> glitch)
      : inner_(std::move(inner)), at_(at), glitch_(std::move(glitch)) {}
  WorldObservation Observe() override { return inner_.Observe(); }
  WorldObservation Execute(const EeCommand& command) override {
    WorldObservation z = inner_.Execute(command);
    if (inner_.commands() == at_) glitch_(z);
    return z;
  }

 private:
  KinematicWorld inner_;
  std::uint64_t at_;
  std::function<void(WorldObservation&)> glitch_;
};

EpisodeResult RunFaulty(std::uint64_t at, std::function<void(WorldObservation&)> glitch) {
  const Scenario s = MakeScenario("drawer", 1);
  FaultyWorld world(MakeScenarioWorld(s), at, std::move(glitch));
  InProcessPlanner planner;
  ExecutiveOptions options;
  options.fit_models = false;  // the glitch itself is under test, not its repair
  return RunEpisode(s.problem, world, planner, options);
}

TEST(EpisodeTest, AScenarioWhoseTruthIsACandidateNeverFits) {
  // Regression: the track check measured a hinge's path from the joint's
  // point (at the door's foot) instead of the circle's centre at the grasp's
  // height, so the true hinge "missed" the track by 25 cm and every cabinet
  // episode fitted a model it did not need.
  for (const char* name : {"cabinet", "drawer", "fridge", "latched-door"}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      KinematicWorldOptions world_options;
      world_options.seed = seed;
      KinematicWorld world = MakeScenarioWorld(s, world_options);
      InProcessPlanner planner;
      const EpisodeResult r = RunEpisode(s.problem, world, planner);
      EXPECT_TRUE(r.success) << name << " seed " << seed << ": " << Describe(r);
      EXPECT_TRUE(r.fits.empty()) << name << " seed " << seed << ": " << r.fits.front().why;
    }
  }
}

TEST(EpisodeTest, AMarkerSeenFarFromEveryPredictionIsUnexplainedAndNamed) {
  // v8 reported 1 m off: every candidate's likelihood underflows.
  const EpisodeResult r = RunFaulty(2, [](WorldObservation& z) { z.vertices[7].X_WV.translation().z() += 1.0; });
  EXPECT_EQ(r.stop, StopReason::kUnexplained);
  EXPECT_EQ(r.reason,
            "no candidate explains the observation after step 1: every likelihood underflows; vertex 'v8' disagrees "
            "most");
  EXPECT_EQ(r.actions, 2);
}

TEST(EpisodeTest, AWorldThatFailsStopsTheEpisodeWithItsMessage) {
  const EpisodeResult r = RunFaulty(1, [](WorldObservation&) { throw WorldError("controller fault"); });
  EXPECT_EQ(r.stop, StopReason::kWorldError);
  EXPECT_EQ(r.reason, "world error: step 0 could not be executed: controller fault");
}

TEST(EpisodeTest, AnAnswerToAnotherCommandStopsTheEpisode) {
  const EpisodeResult r = RunFaulty(1, [](WorldObservation& z) { z.seq = 99; });
  EXPECT_EQ(r.stop, StopReason::kWorldError);
  EXPECT_EQ(r.reason, "world error: command 1 answered with the observation of command 99");
}

TEST(EpisodeTest, TheStepBudgetStopsTheEpisodeSayingHowFarItGot) {
  const Scenario s = MakeScenario("fridge", 1);
  KinematicWorld world = MakeScenarioWorld(s);
  InProcessPlanner planner;
  ExecutiveOptions options;
  options.max_actions = 2;
  const EpisodeResult r = RunEpisode(s.problem, world, planner, options);
  EXPECT_EQ(r.stop, StopReason::kStepBudget);
  EXPECT_THAT(r.reason, ::testing::MatchesRegex(
                            R"(step budget: 2 actions without reaching the goal \('grasp' moved 0\.[0-9]{3} m of 0\.400 m\))"));
  EXPECT_EQ(r.actions, 2);
}

/// The kinematic world behind a hand that lags its set point: every command
/// moves the object `fraction` of the commanded step.
class LaggingWorld final : public World {
 public:
  LaggingWorld(KinematicWorld inner, double fraction) : inner_(std::move(inner)), fraction_(fraction) {}
  WorldObservation Observe() override { return inner_.Observe(); }
  WorldObservation Execute(const EeCommand& command) override {
    EeCommand lagging = command;
    lagging.step *= fraction_;
    return inner_.Execute(lagging);
  }

 private:
  KinematicWorld inner_;
  double fraction_;
};

/// The in-process planner, keeping every request's displacement goal [m].
class GoalRecordingPlanner final : public Planner {
 public:
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    displacements.push_back(request.problem().goal().displacement());
    return inner_.Plan(request, response);
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    return inner_.UpdateBelief(request, response);
  }
  std::vector<double> displacements;

 private:
  InProcessPlanner inner_;
};

TEST(EpisodeTest, AfterFallingShortOfAPredictedGoalPlansAskForTheShortfallMore) {
  // A hand that lags (the simulated world's compliant grip) ends the
  // policy a few millimetres short of the goal its last node predicted; a
  // replan for the bare goal could pick an action that again reaches it only
  // in prediction (the latched door then replanned twice). Which seeds
  // fall short depends on the tied actions the planner picks, so the test
  // takes six and asks that some fall short, each at most once.
  int episodes_short = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Scenario s = MakeScenario("drawer", seed);
    KinematicWorldOptions world_options;
    world_options.seed = seed;
    LaggingWorld world(MakeScenarioWorld(s, world_options), 0.95);
    GoalRecordingPlanner planner;
    ExecutiveOptions options;
    options.initial_goal_margin = 0.0;  // no margin until the first shortfall
    const EpisodeResult r = RunEpisode(s.problem, world, planner, options);
    ASSERT_TRUE(r.success) << "seed " << seed << ": " << Describe(r);
    ASSERT_EQ(planner.displacements.size(), r.plans.size());
    const double goal = s.problem.goal.displacement;
    EXPECT_DOUBLE_EQ(planner.displacements.front(), goal) << "the first plan asks for the goal itself";
    int short_of_goal = 0;
    for (std::size_t k = 1; k < r.plans.size(); ++k) {
      if (r.plans[k].why.find("goal predicted") != std::string::npos) {
        ++short_of_goal;
        EXPECT_THAT(r.plans[k].why, HasSubstr("plans now ask for"));
      }
      if (short_of_goal > 0) {
        // The shortfall plus the planner's 1 mm cells, at most one step.
        EXPECT_GT(planner.displacements[k], goal + s.problem.options.state_tolerance) << "plan " << k;
        EXPECT_LE(planner.displacements[k], goal + s.problem.actions.step + 1e-12) << "plan " << k;
      } else {
        EXPECT_DOUBLE_EQ(planner.displacements[k], goal) << "plan " << k;
      }
    }
    EXPECT_LE(short_of_goal, 1) << "seed " << seed << ": fell short again after asking for the shortfall: "
                                << Describe(r);
    if (short_of_goal > 0) ++episodes_short;
  }
  EXPECT_GE(episodes_short, 2) << "the lagging hand should end some policies short of the goal";
}

TEST(EpisodeTest, AGoalMarginTheMechanismCannotReachFallsBackToTheGoalItself) {
  // The drawer's travel ends 8 mm beyond the goal: after falling short, a
  // margin of the shortfall would make every candidate a dead end; the
  // executive plans for the goal itself instead of stopping with cannot open.
  Scenario s = MakeScenario("drawer", 1);
  for (Mechanism& m : s.problem.candidates) {
    for (Edge& e : m.edges) {
      for (EdgeMode& mode : e.modes) {
        Joint& j = mode.joint;
        if (j.type == JointType::kPrismatic) j.upper = std::min(j.upper, s.problem.goal.displacement + 0.008);
      }
    }
  }
  KinematicWorldOptions world_options;
  world_options.seed = 1;
  LaggingWorld world(MakeScenarioWorld(s, world_options), 0.95);
  GoalRecordingPlanner planner;
  ExecutiveOptions options;
  options.initial_goal_margin = 0.0;  // the margin of the first shortfall
  const EpisodeResult r = RunEpisode(s.problem, world, planner, options);
  std::string plans;
  for (std::size_t k = 0; k < r.plans.size(); ++k) {
    plans += Format("  plan {}: {} {}\n", k, r.plans[k].why, r.plans[k].status);
  }
  EXPECT_TRUE(r.success) << Describe(r) << plans;
  // It did fall short of a predicted goal, and the margin was dropped for the goal itself.
  EXPECT_TRUE(std::any_of(r.plans.begin(), r.plans.end(),
                          [](const PlanRecord& p) { return p.why.find("goal predicted") != std::string::npos; }))
      << Describe(r);
  EXPECT_DOUBLE_EQ(planner.displacements.back(), s.problem.goal.displacement) << Describe(r);
}

/// Whether the episode replanned at a goal node its world did not reach.
bool FellShortOfAPredictedGoal(const EpisodeResult& r) {
  return std::any_of(r.plans.begin(), r.plans.end(),
                     [](const PlanRecord& p) { return p.why.find("goal predicted") != std::string::npos; });
}

TEST(EpisodeTest, AGoalMarginFromTheFirstPlanReachesTheGoalOfALaggingHandWithoutAnExtraAction) {
  // A hand that moves 99 % of each step (a few millimetres short over the
  // whole opening, as the simulated world's compliant grip): without a margin
  // some seeds' policies end short of the goal and pay an action more; with
  // initial_goal_margin every plan, the first one too, asks for the goal plus
  // the margin, no policy ends short, and no episode takes more actions than
  // the same policy's prediction in a world that does not lag.
  constexpr double kFraction = 0.99;
  constexpr double kMargin = 0.004;  // [m]
  int seeds_short = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Scenario s = MakeScenario("drawer", seed);
    const double goal = s.problem.goal.displacement;
    KinematicWorldOptions world_options;
    world_options.seed = seed;
    auto run = [&](double lag_fraction, double margin, GoalRecordingPlanner& planner) {
      LaggingWorld world(MakeScenarioWorld(s, world_options), lag_fraction);
      ExecutiveOptions options;
      options.initial_goal_margin = margin;
      return RunEpisode(s.problem, world, planner, options);
    };
    GoalRecordingPlanner bare_planner, margin_planner, still_planner;
    const EpisodeResult bare = run(kFraction, 0.0, bare_planner);
    const EpisodeResult margin = run(kFraction, kMargin, margin_planner);
    const EpisodeResult still = run(1.0, kMargin, still_planner);  // the hand keeps up
    ASSERT_TRUE(bare.success) << "seed " << seed << ": " << Describe(bare);
    ASSERT_TRUE(margin.success) << "seed " << seed << ": " << Describe(margin);
    ASSERT_TRUE(still.success) << "seed " << seed << ": " << Describe(still);
    EXPECT_DOUBLE_EQ(bare_planner.displacements.front(), goal);
    ASSERT_FALSE(margin_planner.displacements.empty());
    for (std::size_t k = 0; k < margin_planner.displacements.size(); ++k) {
      EXPECT_DOUBLE_EQ(margin_planner.displacements[k], goal + kMargin) << "seed " << seed << ", plan " << k;
    }
    EXPECT_FALSE(FellShortOfAPredictedGoal(margin)) << "seed " << seed << ": " << Describe(margin);
    EXPECT_LE(margin.actions, still.actions) << "seed " << seed << ": " << Describe(margin);
    if (FellShortOfAPredictedGoal(bare)) {
      ++seeds_short;
      EXPECT_LT(margin.actions, bare.actions) << "seed " << seed << ": " << Describe(bare) << Describe(margin);
    } else {
      EXPECT_LE(margin.actions, bare.actions) << "seed " << seed << ": " << Describe(bare) << Describe(margin);
    }
  }
  EXPECT_GE(seeds_short, 1) << "without the margin the lagging hand should end some policies short of the goal";
}

TEST(EpisodeTest, AnInitialGoalMarginTheMechanismCannotReachFallsBackToTheGoalItself) {
  // The drawer's travel ends 1 mm beyond the goal, short of the goal plus the
  // 4 mm margin. Planned with the slide alone, the first plan is INFEASIBLE
  // and the executive plans again for the goal itself; with every candidate,
  // the slide's branch ends in a dead end, and there too the executive drops
  // the margin instead of stopping with cannot open.
  Scenario s = MakeScenario("drawer", 1);
  const double goal = s.problem.goal.displacement;
  for (Mechanism& m : s.problem.candidates) {
    for (Edge& e : m.edges) {
      for (EdgeMode& mode : e.modes) {
        Joint& j = mode.joint;
        if (j.type == JointType::kPrismatic) j.upper = std::min(j.upper, goal + 0.001);
      }
    }
  }
  ExecutiveOptions options;
  options.initial_goal_margin = 0.004;
  for (const bool slide_only : {true, false}) {
    Scenario run = s;
    if (slide_only) {
      run.problem.candidates = {s.problem.candidates[s.truth]};
      run.problem.belief = {1.0};
      run.truth = 0;
    }
    KinematicWorldOptions world_options;
    world_options.seed = 1;
    KinematicWorld world = MakeScenarioWorld(run, world_options);
    GoalRecordingPlanner planner;
    const EpisodeResult r = RunEpisode(run.problem, world, planner, options);
    std::string plans;
    for (std::size_t k = 0; k < r.plans.size(); ++k) {
      plans += Format("  plan {}: {} {}\n", k, r.plans[k].why, r.plans[k].status);
    }
    SCOPED_TRACE(slide_only ? "the slide alone" : "every candidate");
    EXPECT_TRUE(r.success) << Describe(r) << plans;
    ASSERT_FALSE(planner.displacements.empty());
    EXPECT_DOUBLE_EQ(planner.displacements.front(), goal + 0.004) << "the first request carries the margin";
    EXPECT_DOUBLE_EQ(planner.displacements.back(), goal) << Describe(r) << plans;
  }
}

TEST(EpisodeTest, ALockedCabinetUnderAnInitialGoalMarginStillStopsWithCannotOpenAfterTheSameActions) {
  // The locked branch of the maybe-locked cabinet's policy ends in a dead
  // end: the executive first drops the margin (the dead end could be the
  // margin's) and plans for the goal itself, which no candidate left can
  // reach either; the verdict, the probes and the actions are those without
  // a margin.
  std::uint64_t seed = 1;
  while (MakeScenario("maybe-locked-cabinet", seed).truth != 5) ++seed;
  const Scenario s = MakeScenario("maybe-locked-cabinet", seed);
  ExecutiveOptions options;
  options.initial_goal_margin = 0.0;
  const EpisodeResult bare = RunScenario(s, seed, {}, options);
  options.initial_goal_margin = 0.004;
  const EpisodeResult margin = RunScenario(s, seed, {}, options);
  EXPECT_EQ(margin.stop, StopReason::kCannotOpen) << Describe(margin);
  EXPECT_THAT(margin.reason, HasSubstr("(candidates left: locked)"));
  EXPECT_EQ(margin.actions, bare.actions) << Describe(bare) << Describe(margin);
  EXPECT_EQ(margin.reason, bare.reason);
  EXPECT_TRUE(std::any_of(margin.plans.begin(), margin.plans.end(),
                          [](const PlanRecord& p) { return p.why.find("goal plus its margin") != std::string::npos; }))
      << Describe(margin);
}

TEST(EpisodeTest, ANegativeInitialGoalMarginIsRejectedNamingTheField) {
  const Scenario s = MakeScenario("drawer", 0);
  KinematicWorld world = MakeScenarioWorld(s);
  InProcessPlanner planner;
  ExecutiveOptions options;
  options.initial_goal_margin = -0.001;
  try {
    RunEpisode(s.problem, world, planner, options);
    ADD_FAILURE() << "a negative margin was accepted";
  } catch (const std::exception& e) {
    EXPECT_STREQ(e.what(), "initial_goal_margin: -0.001 (expected a finite distance >= 0 m)");
  }
  EXPECT_EQ(world.commands(), 0u);
}

}  // namespace
}  // namespace gkplan::executive
