// SPDX-License-Identifier: Apache-2.0
// The episode record: episode.json, the belief and path pictures, the true
// candidate, and the kinematic world and options the episodes run on.
#include <google/protobuf/util/json_util.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iterator>
#include <regex>
#include <unistd.h>
#include <string>

#include "core/scenarios/scenarios.h"
#include "robot_bridge/executive/episode_json.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/kinematic_world.h"
#include "robot_bridge/executive/render.h"
#include "tests/unit/error_of.h"

namespace gkplan::executive {
namespace {

using ::gkplan::testing::ErrorOf;
using ::testing::HasSubstr;

EpisodeResult CabinetEpisode(std::uint64_t seed) {
  const Scenario s = MakeScenario("cabinet", seed);
  KinematicWorldOptions world_options;
  world_options.seed = seed;
  KinematicWorld world = MakeScenarioWorld(s, world_options);
  InProcessPlanner planner;
  EpisodeResult r = RunEpisode(s.problem, world, planner);
  r.true_candidate = TrueCandidate(s.problem.candidates[s.truth], s.problem.vertices, s.problem.candidates);
  return r;
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(EpisodeJsonTest, ParsesBackIntoTheEpisodeMessageWithEveryField) {
  const EpisodeResult r = CabinetEpisode(1);
  ASSERT_TRUE(r.success) << r.reason;
  const std::string json = EpisodeToJson(r);
  v1::Episode back;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &back).ok());
  EXPECT_TRUE(back.success());
  EXPECT_EQ(back.stop(), "GOAL_REACHED");
  EXPECT_EQ(back.reason(), r.reason);
  EXPECT_EQ(back.actions(), static_cast<std::uint32_t>(r.actions));
  EXPECT_EQ(back.replans(), static_cast<std::uint32_t>(r.replans));
  EXPECT_EQ(back.planning_ms_size(), static_cast<int>(r.plans.size()));
  EXPECT_EQ(back.true_candidate(), MakeScenario("cabinet", 1).problem.candidates[MakeScenario("cabinet", 1).truth].name);
  ASSERT_EQ(back.steps_size(), static_cast<int>(r.steps.size()));
  ASSERT_EQ(back.final_belief_size(), 5);
  EXPECT_EQ(back.final_belief(0).candidate(), "hinge-left");
  double sum = 0.0;
  for (const auto& c : back.final_belief()) sum += c.probability();
  EXPECT_NEAR(sum, 1.0, 1e-9);
  const v1::EpisodeStep& first = back.steps(0);
  EXPECT_EQ(first.action(), r.steps[0].action);
  EXPECT_NEAR(first.commanded_hand().position().x(), r.steps[0].X_W_hand.translation().x(), 1e-12);
  EXPECT_EQ(first.observed_size(), static_cast<int>(r.steps[0].observed.size()));
  EXPECT_EQ(first.match(), r.steps[0].match);
  // lowerCamelCase names, and false/zero facts printed, not left out.
  EXPECT_THAT(json, HasSubstr("\"trueCandidate\""));
  EXPECT_THAT(json, HasSubstr("\"planningMs\""));
  EXPECT_THAT(json, HasSubstr("\"replanned\": false"));
}

TEST(EpisodeJsonTest, EpisodeFromProtoGivesBackTheResultAndItsPictures) {
  const EpisodeResult r = CabinetEpisode(2);
  ASSERT_TRUE(r.success) << r.reason;
  const EpisodeResult back = EpisodeFromProto(EpisodeToProto(r), "episode.json");
  EXPECT_EQ(back.success, r.success);
  EXPECT_EQ(back.stop, r.stop);
  EXPECT_EQ(back.reason, r.reason);
  EXPECT_EQ(back.actions, r.actions);
  EXPECT_EQ(back.replans, r.replans);
  EXPECT_EQ(back.true_candidate, r.true_candidate);
  EXPECT_EQ(back.final_belief, r.final_belief);
  ASSERT_EQ(back.steps.size(), r.steps.size());
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    const StepRecord& a = back.steps[k];
    const StepRecord& b = r.steps[k];
    EXPECT_EQ(a.index, b.index);
    EXPECT_EQ(a.plan, b.plan);
    EXPECT_EQ(a.node, b.node);
    EXPECT_EQ(a.action, b.action);
    EXPECT_TRUE(a.force.isApprox(b.force));
    EXPECT_TRUE(a.X_W_hand.isApprox(b.X_W_hand, 1e-9));
    ASSERT_EQ(a.observed.size(), b.observed.size());
    for (std::size_t i = 0; i < a.observed.size(); ++i) EXPECT_EQ(a.observed[i].id, b.observed[i].id);
    EXPECT_EQ(a.estimated.size(), b.estimated.size());
    EXPECT_TRUE(a.grasp_W.isApprox(b.grasp_W));
    EXPECT_EQ(a.matched, b.matched);
    EXPECT_EQ(a.replanned, b.replanned);
    EXPECT_EQ(a.match, b.match);
    EXPECT_EQ(a.update_vertices, b.update_vertices);
    EXPECT_EQ(a.belief, b.belief);
  }
  ASSERT_EQ(back.plans.size(), r.plans.size());
  EXPECT_EQ(back.plans[0].believed, r.plans[0].believed);
  EXPECT_EQ(back.plans[0].belief, r.plans[0].belief);
  EXPECT_EQ(back.plans[0].status, r.plans[0].status);
  EXPECT_TRUE(back.grasp_start_W.isApprox(r.grasp_start_W));
  // The pictures drawn from the parsed record are the ones drawn from the run.
  EXPECT_EQ(RenderBeliefSvg(back), RenderBeliefSvg(r));

  v1::Episode bad = EpisodeToProto(r);
  bad.set_stop("DONE");
  EXPECT_THAT(ErrorOf([&] { EpisodeFromProto(bad, "episode.json"); }),
              HasSubstr("episode.json.stop: \"DONE\": expected one of GOAL_REACHED, CANNOT_OPEN"));
}

TEST(RenderTest, BeliefPictureNumbersTheSteps) {
  const EpisodeResult r = CabinetEpisode(1);
  ASSERT_TRUE(r.success) << r.reason;
  const std::string belief = RenderBeliefSvg(r);
  // Step 0 (the prior) to the last step, every one while there are at most ten.
  ASSERT_LE(r.steps.size(), 9u);
  EXPECT_EQ(Count(belief, "<text class=\"step-tick\""), static_cast<int>(r.steps.size()) + 1);
  EXPECT_THAT(belief, HasSubstr("data-step=\"0\""));
  EXPECT_THAT(belief, HasSubstr(">" + std::to_string(r.steps.size()) + "</text>"));
  // A long episode: about ten labels, not one per step.
  EpisodeResult longer = r;
  while (longer.steps.size() < 40) longer.steps.push_back(r.steps.back());
  EXPECT_LE(Count(RenderBeliefSvg(longer), "<text class=\"step-tick\""), 11);
}

TEST(RenderTest, BeliefAndPathPicturesAreWellFormedAndConvertToPng) {
  const Scenario s = MakeScenario("drawer", 1);
  KinematicWorld world = MakeScenarioWorld(s);
  InProcessPlanner planner;
  const EpisodeResult r = RunEpisode(s.problem, world, planner);
  ASSERT_TRUE(r.success) << r.reason;
  ASSERT_GT(r.replans, 0);  // so that the replan markers are drawn

  const std::string belief = RenderBeliefSvg(r);
  EXPECT_EQ(Count(belief, "<polyline class=\"belief\""), 5);
  EXPECT_EQ(Count(belief, "<line class=\"replan\""), r.replans);
  EXPECT_THAT(belief, HasSubstr("data-candidate=\"hinge-bottom\""));
  // One point per column: the prior and the belief after each step.
  const std::regex points("data-candidate=\"slide\"[^>]*points=\"([^\"]*)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(belief, m, points));
  EXPECT_EQ(Count(m[1].str(), ",") , static_cast<int>(r.steps.size()) + 1);

  const std::vector<std::optional<AxisLine>> believed = BelievedAxes(r, s.problem);
  ASSERT_EQ(believed.size(), r.plans.size());
  // The first plan starts from the uniform prior: its most likely candidate
  // is the first, the slide, whose axis pulls along W +x.
  ASSERT_TRUE(believed[0].has_value());
  EXPECT_EQ(believed[0]->label, "slide");
  const std::optional<AxisLine> truth = FirstAxis(s.problem.candidates[s.truth], s.problem.vertices);
  ASSERT_TRUE(truth.has_value());
  EXPECT_FALSE(truth->revolute);
  EXPECT_NEAR(truth->axis_W.x(), 1.0, 1e-9);  // the slide pulls out along W +x
  const std::string path = RenderPathSvg(r, truth, believed);
  EXPECT_EQ(Count(path, "<circle class=\"step\""), static_cast<int>(r.steps.size()));
  EXPECT_EQ(Count(path, "data-kind=\"true\""), 1);
  EXPECT_EQ(Count(path, "data-kind=\"believed\""), static_cast<int>(r.plans.size()));

  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("gkplan-render-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const auto& [name, svg] : {std::pair{"belief", belief}, std::pair{"path", path}}) {
    const std::string svg_file = (dir / (std::string(name) + ".svg")).string();
    const std::string png_file = (dir / (std::string(name) + ".png")).string();
    WriteSvgAndPng(svg, svg_file, png_file);
    EXPECT_EQ(ReadAll(svg_file), svg);
    const std::string png = ReadAll(png_file);
    ASSERT_GT(png.size(), 8u) << name;
    EXPECT_EQ(png.substr(1, 3), "PNG") << name;  // the PNG signature \x89PNG
  }
  // Malformed SVG: rsvg-convert refuses it, and the error names the file.
  const std::string bad = (dir / "bad.png").string();
  try {
    WriteSvgAndPng("<svg", (dir / "bad.svg").string(), bad);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(bad + ": rsvg-convert failed: "));
    EXPECT_THAT(e.what(), HasSubstr("bad.svg"));
  }
  std::filesystem::remove_all(dir);
}

TEST(TrueCandidateTest, NamesTheCandidateWhoseJointsMatchTheTruth) {
  for (const std::string name : {"drawer", "cabinet", "fridge", "latched-door", "maybe-locked-cabinet"}) {
    const Scenario s = MakeScenario(name, 3);
    EXPECT_EQ(TrueCandidate(s.problem.candidates[s.truth], s.problem.vertices, s.problem.candidates),
              s.problem.candidates[s.truth].name)
        << name;
  }
}

/// The cabinet's true hinge with every articulated joint changed by `change`.
Mechanism Perturbed(const Scenario& s, const std::function<void(Joint&)>& change) {
  Mechanism m = s.problem.candidates[s.truth];
  for (Edge& e : m.edges) {
    for (EdgeMode& mode : e.modes) {
      if (mode.joint.type != JointType::kRigid) change(mode.joint);
    }
  }
  return m;
}

TEST(TrueCandidateTest, ToleratesSmallErrorsAndRejectsLargeOnes) {
  const Scenario s = MakeScenario("cabinet", 1);
  const std::string truth = s.problem.candidates[s.truth].name;
  auto match = [&](const Mechanism& m) { return TrueCandidate(m, s.problem.vertices, s.problem.candidates); };
  auto tilt = [](double deg) {
    return [deg](Joint& j) {
      const Eigen::Vector3d side = j.axis.unitOrthogonal();
      j.axis = (Eigen::AngleAxisd(deg * 3.14159265358979323846 / 180.0, side) * j.axis).normalized();
    };
  };
  EXPECT_EQ(match(Perturbed(s, tilt(3.0))), truth);
  EXPECT_EQ(match(Perturbed(s, tilt(8.0))), "");
  // A hinge line 1 cm off is the same hinge; 5 cm off is not.
  auto shift = [](double m) {
    return [m](Joint& j) { j.point += m * j.axis.unitOrthogonal(); };
  };
  EXPECT_EQ(match(Perturbed(s, shift(0.01))), truth);
  EXPECT_EQ(match(Perturbed(s, shift(0.05))), "");
  // The reversed axis with negated limits turns the same way.
  EXPECT_EQ(match(Perturbed(s, [](Joint& j) {
              j.axis = -j.axis;
              const double lower = j.lower;
              j.lower = -j.upper;
              j.upper = -lower;
            })),
            truth);
  EXPECT_EQ(match(Perturbed(s, [](Joint& j) { j.upper += 0.5; })), "");
  EXPECT_EQ(match(Perturbed(s, [](Joint& j) { j.type = JointType::kPrismatic; })), "");
}

TEST(KinematicWorldTest, MovesTheTrueMechanismAndAnswersWithTheCommandsSeq) {
  const Scenario s = MakeScenario("drawer", 0);
  KinematicWorldOptions options;
  options.position_noise = 0.0;
  KinematicWorld world = MakeScenarioWorld(s, options);
  EXPECT_EQ(world.Observe().seq, 0u);
  EeCommand pull;
  pull.seq = 7;
  pull.force = Eigen::Vector3d(2.0, 0.0, 0.0);  // two unit forces along the slide
  pull.step = 0.05;
  const WorldObservation z = world.Execute(pull);
  EXPECT_EQ(z.seq, 7u);
  EXPECT_EQ(world.Observe().seq, 7u);
  // Hand computation: the slide moves v7 by step × f·x = 0.1 m along +x.
  const Eigen::Vector3d moved = z.vertices[6].X_WV.translation() - s.problem.vertices[6].pose.translation();
  EXPECT_NEAR(moved.x(), 0.1, 1e-9);
  EXPECT_NEAR(moved.y(), 0.0, 1e-9);
  EXPECT_NEAR((z.X_WE.translation() - z.vertices[6].X_WV.translation()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((z.vertices[0].X_WV.translation() - s.problem.vertices[0].pose.translation()).norm(), 0.0, 1e-12);
}

TEST(KinematicWorldTest, NoiseHasTheStatedSpreadAndTheSeedRepeatsIt) {
  const Scenario s = MakeScenario("drawer", 0);
  KinematicWorldOptions options;
  options.position_noise = 0.003;
  options.seed = 9;
  KinematicWorld a = MakeScenarioWorld(s, options);
  KinematicWorld b = MakeScenarioWorld(s, options);
  double sum2 = 0.0;
  int n = 0;
  for (int k = 0; k < 200; ++k) {
    const WorldObservation za = a.Observe();
    const WorldObservation zb = b.Observe();
    for (std::size_t v = 0; v < za.vertices.size(); ++v) {
      EXPECT_EQ(za.vertices[v].X_WV.translation(), zb.vertices[v].X_WV.translation());
      const Eigen::Vector3d e = za.vertices[v].X_WV.translation() - s.problem.vertices[v].pose.translation();
      sum2 += e.squaredNorm();
      n += 3;
    }
  }
  // 4800 draws: the sample deviation is within 5 % of 3 mm.
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.003, 0.00015);
}

TEST(KinematicWorldTest, OcclusionHidesTheVerticesInItsCommandRange) {
  const Scenario s = MakeScenario("drawer", 0);
  KinematicWorldOptions options;
  options.occlusions.push_back({{"v8", "v2"}, 1, 2});
  KinematicWorld world = MakeScenarioWorld(s, options);
  auto hidden = [](const WorldObservation& z) {
    std::vector<std::string> out;
    for (const VertexObservation& v : z.vertices) {
      if (!v.visible) out.push_back(v.id);
    }
    return out;
  };
  EXPECT_TRUE(hidden(world.Observe()).empty());
  EeCommand c;
  c.force = Eigen::Vector3d::UnitX();
  for (std::uint64_t k = 1; k <= 3; ++k) {
    c.seq = k;
    const WorldObservation z = world.Execute(c);
    if (k <= 2) {
      EXPECT_THAT(hidden(z), ::testing::ElementsAre("v2", "v8")) << k;
    } else {
      EXPECT_TRUE(hidden(z).empty()) << k;
    }
  }
}

TEST(KinematicWorldTest, BadInputIsRejectedNamingTheField) {
  const Scenario s = MakeScenario("drawer", 0);
  const Mechanism& truth = s.problem.candidates[s.truth];
  EXPECT_EQ(ErrorOf([&] { KinematicWorld(s.problem.vertices, truth, "v9"); }), "hand_vertex: unknown vertex 'v9'");
  KinematicWorldOptions noisy;
  noisy.position_noise = -1.0;
  EXPECT_EQ(ErrorOf([&] { KinematicWorld(s.problem.vertices, truth, "v7", noisy); }),
            "position_noise: -1 (expected a finite standard deviation >= 0)");
  KinematicWorldOptions occluded;
  occluded.occlusions.push_back({{"v8"}, 3, 1});
  EXPECT_EQ(ErrorOf([&] { KinematicWorld(s.problem.vertices, truth, "v7", occluded); }),
            "occlusions[0]: first = 3 > last = 1 (expected first <= last)");
  occluded.occlusions[0] = {{"tag9"}, 1, 1};
  EXPECT_EQ(ErrorOf([&] { KinematicWorld(s.problem.vertices, truth, "v7", occluded); }),
            "occlusions[0].vertices[0]: unknown vertex 'tag9'");
  KinematicWorld world = MakeScenarioWorld(s);
  EeCommand c;
  c.step = 0.0;
  EXPECT_EQ(ErrorOf([&] { world.Execute(c); }), "step: 0 (expected a finite travel > 0 m)");
}

TEST(ExecutiveOptionsTest, BadOptionsAreRejectedNamingTheField) {
  const Scenario s = MakeScenario("drawer", 0);
  KinematicWorld world = MakeScenarioWorld(s);
  InProcessPlanner planner;
  ExecutiveOptions options;
  options.match_tolerance = 0.0;
  EXPECT_EQ(ErrorOf([&] { RunEpisode(s.problem, world, planner, options); }),
            "match_tolerance: 0 (expected a finite distance > 0 m)");
  options = {};
  options.prune_below = 1.0;
  EXPECT_EQ(ErrorOf([&] { RunEpisode(s.problem, world, planner, options); }),
            "prune_below: 1 (expected a probability in [0, 1))");
  Problem bad = s.problem;
  bad.belief[0] = -1.0;
  EXPECT_THAT(ErrorOf([&] { RunEpisode(bad, world, planner); }), HasSubstr("belief[0]"));
  EXPECT_EQ(world.commands(), 0u);  // nothing was sent
}

TEST(SphereReachabilityTest, RefusesPosesBeyondTheRadiusSayingHowFar) {
  reach::SphereReachability arm(Eigen::Vector3d::Zero(), 0.5);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.3, 0.4, 0.0);
  std::string why;
  EXPECT_TRUE(arm.Check(X, &why));
  X.translation() = Eigen::Vector3d(0.3, 0.4, 0.1);
  EXPECT_FALSE(arm.Check(X, &why));
  EXPECT_THAT(why, HasSubstr("m from the shoulder, beyond the 0.5 m reach"));
  EXPECT_EQ(ErrorOf([] { reach::SphereReachability(Eigen::Vector3d::Zero(), 0.0); }),
            "radius: 0 (expected a finite reach > 0 m)");
}

}  // namespace
}  // namespace gkplan::executive
