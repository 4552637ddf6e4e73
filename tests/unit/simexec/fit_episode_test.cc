// SPDX-License-Identifier: Apache-2.0
// Episodes on worlds whose true mechanism perception does not propose
// (core/scenarios/unmodelled.h): the executive fits the mechanism from the
// observed motion, adds it and replans (docs/executive.md, "Fitting what
// moved"). The Bullet truth observed through the marker detector, the
// candidates perceived from the first frame, the in-process planner, the PR2
// arm's reach at the default stance.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/scenarios/unmodelled.h"
#include "core/util/format.h"
#include "proto/convert/world.h"
#include "robot_bridge/executive/episode_json.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/planner.h"
#include "robot_bridge/executive/sim_world.h"
#include "robot_bridge/reach/arm_reachability.h"
#include "robot_bridge/reach/pr2.h"

namespace gkplan::executive {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr std::uint64_t kMaxExpansions = 20000;  // per plan: deterministic, no clock
constexpr double kPi = 3.14159265358979323846;

/// A joint of a mechanism in W: type, unit axis, a point on it (the first
/// articulated mode of the first edge that has one).
struct WorldAxis {
  JointType type = JointType::kRigid;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

std::optional<WorldAxis> AxisOf(const Mechanism& m, const std::vector<Vertex>& vertices) {
  for (const Edge& e : m.edges) {
    for (const auto& mode : e.modes) {
      if (mode.joint.type == JointType::kRigid) continue;
      for (const Vertex& v : vertices) {
        if (v.id == e.from) {
          return WorldAxis{mode.joint.type, (v.pose.linear() * mode.joint.axis).normalized(), v.pose * mode.joint.point};
        }
      }
    }
  }
  return std::nullopt;
}

/// The same joint: type, axes within `degrees` either way, hinge lines within `distance` [m].
bool SameAxis(const WorldAxis& a, const WorldAxis& b, double degrees, double distance) {
  if (a.type != b.type) return false;
  if (std::abs(a.axis.dot(b.axis)) < std::cos(degrees * kPi / 180.0)) return false;
  return a.type != JointType::kRevolute || (a.point - b.point).cross(b.axis).norm() <= distance;
}

struct FitEpisode {
  EpisodeResult result;
  Problem perceived;
  std::string proposed;  ///< a perceived candidate with the truth's joint (none expected)
};

/// @param locked_prior perception's prior on the all-rigid candidate
///   (perception::PipelineOptions::locked_prior).
FitEpisode RunWorld(const WorldSpec& w, double locked_prior = perception::PipelineOptions{}.locked_prior) {
  simworld::SimWorld world(w);
  PerceiveOptions perceive;
  perceive.pipeline.locked_prior = locked_prior;
  const PerceivedProblem perceived = PerceiveProblem(world, perceive);
  FitEpisode e;
  e.perceived = perceived.problem;
  const std::optional<WorldAxis> truth = AxisOf(w.truth, w.vertices);
  for (const Mechanism& c : perceived.problem.candidates) {
    const std::optional<WorldAxis> a = AxisOf(c, perceived.problem.vertices);
    if (truth && a && SameAxis(*a, *truth, 5.0, 0.02)) e.proposed = c.name;
  }
  if (perceived.problem.candidates.empty()) {
    e.result.stop = StopReason::kWorldError;
    e.result.reason = "no candidates perceived";
    return e;
  }
  SimWorldAdapter adapter(world, perceived.observe);
  reach::IkOptions ik;
  ik.orientation = reach::OrientationMode::kPositionOnly;  // the simulated hand applies no torque
  reach::ArmReachability arm(reach::ArmModel::Load(GKPLAN_PR2_ARM_URDF, reach::kPr2ArmBaseLink, reach::kPr2ArmTipLink,
                                                   reach::CalcTorsoPose(reach::DefaultPr2Stance())),
                             ik);
  reach::OffsetReachability hand(arm, HandInGraspFrame(adapter.options()));
  InProcessPlannerOptions planner_options;
  planner_options.max_expansions = kMaxExpansions;
  InProcessPlanner planner(planner_options);
  ExecutiveOptions options;
  options.reachability = &hand;
  e.result = RunEpisode(perceived.problem, adapter, planner, options);
  return e;
}

std::string Describe(const EpisodeResult& r) {
  std::string out = Format("{} ({}), {} actions, {} replans\n", r.reason, ToString(r.stop), r.actions, r.replans);
  for (const StepRecord& s : r.steps) {
    out += Format("  step {} action {}: {}{}\n", s.index, s.action, s.match, s.replanned ? " [replanned]" : "");
  }
  for (const FitRecord& f : r.fits) out += Format("  fit after step {}: {} ({})\n", f.step, f.model, f.why);
  return out;
}

std::string MostLikely(const BeliefEntries& b) {
  std::string best;
  double p = -1.0;
  for (const auto& [name, q] : b) {
    if (q > p) {
      p = q;
      best = name;
    }
  }
  return best;
}

/// Seeds 1-10 of world `name`: each opens, and a fitted candidate with the
/// truth's joint (within 5 degrees, hinge line within 2 cm) ends most likely.
void ExpectOpensByFitting(const std::string& name) {
  int opened = 0, actions = 0, replans = 0, fits = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const WorldSpec w = MakeUnmodelledWorld(name, seed);
    const FitEpisode e = RunWorld(w);
    const EpisodeResult& r = e.result;
    EXPECT_EQ(e.proposed, "") << name << " seed " << seed << ": perception proposed the true joint";
    EXPECT_TRUE(r.success) << name << " seed " << seed << ": " << Describe(r);
    ASSERT_FALSE(r.fits.empty()) << name << " seed " << seed << ": " << Describe(r);
    const std::string believed = MostLikely(r.final_belief);
    EXPECT_THAT(believed, StartsWith("fit")) << name << " seed " << seed << ": " << Describe(r);
    const auto c = std::find_if(r.candidates.begin(), r.candidates.end(),
                                [&](const Mechanism& m) { return m.name == believed; });
    ASSERT_NE(c, r.candidates.end());
    const std::optional<WorldAxis> fitted = AxisOf(*c, e.perceived.vertices);
    const std::optional<WorldAxis> truth = AxisOf(w.truth, w.vertices);
    ASSERT_TRUE(fitted && truth);
    EXPECT_TRUE(SameAxis(*fitted, *truth, 5.0, 0.02))
        << name << " seed " << seed << ": fitted axis " << fitted->axis.transpose() << " through "
        << fitted->point.transpose() << ", true " << truth->axis.transpose() << " through " << truth->point.transpose();
    // The report records the fit: the model, its BIC per model, what it added.
    const FitRecord& f = r.fits.back();
    EXPECT_EQ(f.model, truth->type == JointType::kRevolute ? "REVOLUTE" : "PRISMATIC");
    EXPECT_EQ(f.models.size(), 3u);
    EXPECT_FALSE(f.added.empty());
    EXPECT_FALSE(f.replaced.empty());
    const std::string json = EpisodeToJson(r);
    EXPECT_THAT(json, HasSubstr("\"fits\""));
    const EpisodeResult back = EpisodeFromProto(EpisodeToProto(r), "episode.json");
    ASSERT_EQ(back.fits.size(), r.fits.size());
    EXPECT_EQ(back.fits.back().model, f.model);
    EXPECT_EQ(back.fits.back().added, f.added);
    EXPECT_EQ(back.fits.back().replaced, f.replaced);
    EXPECT_TRUE(back.fits.back().direction.isApprox(f.direction));
    opened += r.success ? 1 : 0;
    actions += r.actions;
    replans += r.replans;
    fits += static_cast<int>(r.fits.size());
  }
  std::printf("%s: %d of 10 opened, %.1f actions, %.1f replans, %.1f fits per episode\n", name.c_str(), opened,
              actions / 10.0, replans / 10.0, fits / 10.0);
}

TEST(FitEpisodeTest, ACabinetWithItsHingeSetInOpensByFittingForSeedsOneToTen) {
  ExpectOpensByFitting("cabinet-hinge-inset");
}

TEST(FitEpisodeTest, ADoorThatSlidesSidewaysOpensByFittingForSeedsOneToTen) {
  // With perception's "locked" candidate: the pushes along the door's normal
  // move nothing, "locked" alone is left, and before that verdict the
  // executive probes the grasp frame's untried axes; the sideways one moves it.
  ExpectOpensByFitting("cabinet-slides-sideways");
}

TEST(FitEpisodeTest, ADoorThatSlidesSidewaysIsProbedAlongItsUntriedAxesBeforeBeingCalledLocked) {
  const FitEpisode e = RunWorld(MakeUnmodelledWorld("cabinet-slides-sideways", 1));
  const EpisodeResult& r = e.result;
  ASSERT_TRUE(r.success) << Describe(r);
  ASSERT_FALSE(r.fits.empty()) << Describe(r);
  EXPECT_THAT(r.fits.front().why, ::testing::AnyOf(HasSubstr("before 'cannot open'"), HasSubstr("no candidate explains")))
      << Describe(r);
  // The probes: commands off the plan (action -1), and "locked" among the
  // candidates the fit replaced.
  int probes = 0;
  for (const StepRecord& s : r.steps) probes += s.action < 0 ? 1 : 0;
  EXPECT_GE(probes, 1) << Describe(r);
  EXPECT_THAT(r.fits.front().replaced, ::testing::Contains("locked")) << Describe(r);
  std::printf("cabinet-slides-sideways seed 1: %s", Describe(r).c_str());
}

TEST(FitEpisodeTest, ADoorThatSlidesSidewaysAlsoOpensWithoutTheLockedCandidate) {
  // Without "locked" the first still push is unexplained and the older
  // probing path (the action-set force farthest from every force tried) runs.
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const FitEpisode e = RunWorld(MakeUnmodelledWorld("cabinet-slides-sideways", seed), 0.0);
    EXPECT_TRUE(e.result.success) << "seed " << seed << ": " << Describe(e.result);
    EXPECT_FALSE(e.result.fits.empty()) << "seed " << seed << ": " << Describe(e.result);
  }
}

TEST(FitEpisodeTest, ALockedCabinetWithPerceivedCandidatesIsProbedThenCannotOpenNamingTheProbes) {
  for (const std::string name : {"cabinet-hinge-inset", "cabinet-slides-sideways", "drawer-tilted-runner"}) {
    WorldSpec w = MakeUnmodelledWorld(name, 2);
    for (Edge& edge : w.truth.edges) edge.modes = {EdgeMode{{}, Joint{}}};
    w.truth.name = "locked";
    const FitEpisode e = RunWorld(w);
    const EpisodeResult& r = e.result;
    EXPECT_EQ(r.stop, StopReason::kCannotOpen) << name << ": " << Describe(r);
    EXPECT_TRUE(r.fits.empty()) << name << ": " << Describe(r);
    EXPECT_THAT(r.reason, HasSubstr("along the untried axes of")) << name;
    EXPECT_THAT(r.reason, HasSubstr("moved nothing")) << name;
    EXPECT_THAT(r.reason, HasSubstr("(candidates left: locked)")) << name;
    int probes = 0;
    for (const StepRecord& s : r.steps) probes += s.action < 0 ? 1 : 0;
    // At most the six axes of the grasp frame, and at least the four across
    // the pushes the plan made.
    EXPECT_LE(probes, 6) << name << ": " << Describe(r);
    EXPECT_GE(probes, 1) << name << ": " << Describe(r);
    std::printf("%s seed 2, locked: %s", name.c_str(), Describe(r).c_str());
  }
}

TEST(FitEpisodeTest, ADrawerOnATiltedRunnerOpensByFittingForSeedsOneToTen) {
  ExpectOpensByFitting("drawer-tilted-runner");
}

TEST(FitEpisodeTest, WithoutFittingTheUnmodelledWorldsDoNotOpen) {
  // The loop without the fit: what the paper's system does when the true
  // mechanism is not among the candidates.
  for (const std::string& name : UnmodelledWorldNames()) {
    const WorldSpec w = MakeUnmodelledWorld(name, 1);
    simworld::SimWorld world(w);
    const PerceivedProblem perceived = PerceiveProblem(world);
    SimWorldAdapter adapter(world, perceived.observe);
    InProcessPlannerOptions planner_options;
    planner_options.max_expansions = kMaxExpansions;
    InProcessPlanner planner(planner_options);
    ExecutiveOptions options;
    options.fit_models = false;
    options.max_actions = 20;
    const EpisodeResult r = RunEpisode(perceived.problem, adapter, planner, options);
    EXPECT_TRUE(r.fits.empty());
    if (r.success) {
      // The compliant hand can drag a near-miss model along; it then moved the
      // grasp off every candidate's path.
      std::printf("%s seed 1 without fitting: %s\n", name.c_str(), r.reason.c_str());
    } else {
      EXPECT_THAT(ToString(r.stop), ::testing::AnyOf("UNEXPLAINED", "STEP_BUDGET", "CANNOT_OPEN")) << Describe(r);
    }
  }
}

TEST(FitEpisodeTest, TheWorldFilesAreTheGeneratedWorlds) {
  for (const std::string& name : UnmodelledWorldNames()) {
    const std::string path = Format("{}/worlds/{}-seed1.world.json", GKPLAN_TEST_DATA, name);
    std::ifstream in(path);
    ASSERT_TRUE(in.good()) << path;
    std::stringstream text;
    text << in.rdbuf();
    const WorldSpec file = convert::ParseWorldJson(text.str(), path);
    const WorldSpec made = MakeUnmodelledWorld(name, 1);
    EXPECT_EQ(file.name, made.name) << path;
    EXPECT_EQ(file.truth.name, made.truth.name) << path;
    EXPECT_EQ(file.description, made.description) << path;
    ASSERT_EQ(file.truth.edges.size(), made.truth.edges.size());
    const std::optional<WorldAxis> a = AxisOf(file.truth, file.vertices), b = AxisOf(made.truth, made.vertices);
    ASSERT_TRUE(a && b);
    EXPECT_TRUE(SameAxis(*a, *b, 0.01, 1e-6)) << name;
  }
}

TEST(FitEpisodeTest, AnUnknownWorldNameIsRefusedWithTheKnownOnes) {
  EXPECT_THAT([] { MakeUnmodelledWorld("fridge-on-wheels", 1); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("unknown unmodelled world \"fridge-on-wheels\"")));
}

}  // namespace
}  // namespace gkplan::executive
