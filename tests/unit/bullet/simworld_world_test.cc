// SPDX-License-Identifier: Apache-2.0
// SimWorld (robot_bridge/simworld/world.h) on the world of every bundled
// scenario, in real Bullet worlds: against the kinematic model of its true
// mechanism, limits, locks, the latch, determinism, and the camera.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <random>

#include "core/scenarios/scenarios.h"
#include "core/sim/simulator.h"
#include "proto/convert/world.h"
#include "robot_bridge/simworld/world.h"

namespace gkplan::simworld {
namespace {

constexpr double kSmallStep = 0.02;  // [m]
constexpr double kPerStep = 0.005;   // [m] agreement with the kinematic SIM per small step
constexpr double kHeld = 5e-4;       // [m] a held (locked) joint gives at most this under load

WorldSpec WorldOf(const std::string& name, std::uint64_t seed) { return MakeWorld(MakeScenario(name, seed)); }

double MaxGap(const State& a, const State& b) {
  double worst = 0.0;
  for (std::size_t v = 0; v < a.size(); ++v) worst = std::max(worst, (a[v].translation() - b[v].translation()).norm());
  return worst;
}

TEST(SimWorld, CommandsMoveEveryScenarioAsItsTrueMechanismSays) {
  const auto kinematic = MakeKinematicSimulator(kSmallStep);
  for (const std::string& name : ScenarioNames()) {
    const WorldSpec spec = WorldOf(name, 2);
    const VertexTable table(spec.vertices);
    const GkGraph truth(table, spec.truth, "truth");
    const int grasp = table.Find(spec.grasp_vertex);
    std::uint64_t sequence = 0;
    for (const Eigen::Vector3d& f : SphereForces(20)) {
      SimWorld world(spec);
      const EeState ee = world.Execute({++sequence, f, kSmallStep});
      const State expected = kinematic->Step(truth, table.start_state(), grasp, f);
      EXPECT_LT(MaxGap(world.true_state(), expected), kPerStep) << name << " force " << f.transpose();
      EXPECT_EQ(ee.sequence, sequence);
      EXPECT_TRUE(ee.grasped);
      EXPECT_TRUE(ee.settled) << name;
      EXPECT_EQ(ee.X_WE.matrix(), world.true_state()[static_cast<std::size_t>(grasp)].matrix());
    }
  }
}

TEST(SimWorld, LimitsHoldUnderRandomCommandsInEveryScenario) {
  for (const std::string& name : ScenarioNames()) {
    const WorldSpec spec = WorldOf(name, 1);
    const VertexTable table(spec.vertices);
    const GkGraph truth(table, spec.truth, "truth");
    SimWorld world(spec);
    std::mt19937_64 rng(5);
    const std::vector<Eigen::Vector3d> forces = SphereForces(20);
    for (int k = 0; k < 40; ++k) {
      // Mostly outward, so that the joints reach their limits.
      const Eigen::Vector3d f = k % 2 == 0 ? Eigen::Vector3d::UnitX() : forces[rng() % forces.size()];
      world.Execute({static_cast<std::uint64_t>(k + 1), f, 0.05});
      const State& x = world.true_state();
      for (std::size_t e = 0; e < truth.edges().size(); ++e) {
        const int mode = truth.ActiveMode(static_cast<int>(e), x);
        const Joint& joint = truth.JointOf(static_cast<int>(e), mode);
        if (joint.type == JointType::kRigid) continue;
        const double q = truth.JointCoordinate(static_cast<int>(e), joint, x);
        EXPECT_GE(q, joint.lower - 2e-3) << name << " edge " << truth.edges()[e].id;
        EXPECT_LE(q, joint.upper + 2e-3) << name << " edge " << truth.edges()[e].id;
      }
    }
  }
}

TEST(SimWorld, ALockedMechanismDoesNotMove) {
  // maybe-locked-cabinet draws its truth from the seed: find seeds where it is locked.
  std::vector<WorldSpec> locked{WorldOf("locked-cabinet", 0)};
  for (std::uint64_t seed = 0; seed < 50 && locked.size() < 2; ++seed) {
    const Scenario s = MakeScenario("maybe-locked-cabinet", seed);
    if (s.problem.candidates[s.truth].name == "locked") locked.push_back(MakeWorld(s));
  }
  ASSERT_EQ(locked.size(), 2u);
  for (const WorldSpec& spec : locked) {
    SimWorld world(spec);
    const State start = world.true_state();
    for (const Eigen::Vector3d& f : SphereForces(20)) world.Execute({1, f, 0.1});
    EXPECT_LT(MaxGap(world.true_state(), start), 1e-9) << spec.name;
  }
}

TEST(SimWorld, TheLatchHoldsUntilTheHandleHasTurnedThenTheDoorSwings) {
  for (std::uint64_t seed : {0u, 1u}) {
    const WorldSpec spec = WorldOf("latched-door", seed);
    const VertexTable table(spec.vertices);
    const GkGraph truth(table, spec.truth, "truth");
    int handle = -1;
    for (std::size_t e = 0; e < truth.edges().size(); ++e) {
      if (truth.edges()[e].id == "handle") handle = static_cast<int>(e);
    }
    ASSERT_GE(handle, 0);
    const int door = truth.edges()[static_cast<std::size_t>(handle)].from;
    SimWorld world(spec);
    const Eigen::Vector3d door0 = world.true_state()[static_cast<std::size_t>(door)].translation();
    auto door_moved = [&] {
      return (world.true_state()[static_cast<std::size_t>(door)].translation() - door0).norm();
    };
    // Pulled and pushed sideways while latched: the door stays.
    for (const Eigen::Vector3d& f : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, -1, 0)}) {
      world.Execute({1, f, 0.05});
      EXPECT_LT(door_moved(), kHeld) << "seed " << seed;
    }
    // The lever turns down; the door stays until it has passed 0.5 rad.
    double q = truth.JointCoordinate(handle, world.true_state());
    for (int k = 0; k < 30 && q <= 0.55; ++k) {
      EXPECT_LT(door_moved(), kHeld) << "seed " << seed << ", lever at " << q << " rad";
      world.Execute({2, -Eigen::Vector3d::UnitZ(), kSmallStep});
      q = truth.JointCoordinate(handle, world.true_state());
    }
    ASSERT_GT(q, 0.5);
    for (int k = 0; k < 4; ++k) world.Execute({3, Eigen::Vector3d::UnitX(), 0.05});
    EXPECT_GT(door_moved(), 0.05) << "seed " << seed;
  }
}

TEST(SimWorld, SameCommandsTwiceGiveIdenticalStatesAndFrames) {
  WorldSpec spec = WorldOf("cabinet", 4);
  spec.camera.width = 160;  // a small frame keeps the test fast
  spec.camera.height = 120;
  spec.camera.fx = spec.camera.fy = 131.25;
  spec.camera.cx = 79.5;
  spec.camera.cy = 59.5;
  auto run = [&] {
    SimWorld world(spec);
    std::uint64_t k = 0;
    for (const Eigen::Vector3d& f : SphereForces(12)) world.Execute({++k, f, 0.04});
    return std::make_pair(world.true_state(), world.Render(7));
  };
  const auto [a, frame_a] = run();
  const auto [b, frame_b] = run();
  for (std::size_t v = 0; v < a.size(); ++v) EXPECT_EQ(a[v].matrix(), b[v].matrix());
  EXPECT_EQ(cv::norm(frame_a.depth, frame_b.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(frame_a.color, frame_b.color, cv::NORM_INF), 0.0);
}

TEST(SimWorld, FramesShowTheObjectWhereTheTruthIsAndDifferOnlyInNoiseBetweenIndices) {
  WorldSpec spec = WorldOf("drawer", 0);
  spec.camera.noise.enabled = false;
  SimWorld world(spec);
  const Scenario scenario = MakeScenario("drawer", 0);
  // At the start the world renders what the camera renders for the scenario.
  const RgbdFrame first = world.Render(0);
  const RgbdFrame reference = SyntheticCamera({}, CameraNoise{false}).Render(scenario, spec.camera.X_WC, 0);
  EXPECT_EQ(cv::norm(first.depth, reference.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(first.X_WC.matrix(), spec.camera.X_WC.matrix());
  // Pulling the drawer out changes the depth image; rendering the scenario at
  // the true state gives the same image.
  for (int k = 0; k < 3; ++k) world.Execute({static_cast<std::uint64_t>(k + 1), Eigen::Vector3d::UnitX(), 0.05});
  const RgbdFrame moved = world.Render(1);
  EXPECT_GT(cv::norm(first.depth, moved.depth, cv::NORM_L1), 0.0);
  const RgbdFrame expected =
      SyntheticCamera({}, CameraNoise{false}).Render(scenario, world.true_state(), spec.camera.X_WC, 1);
  EXPECT_EQ(cv::norm(moved.depth, expected.depth, cv::NORM_INF), 0.0);

  // With noise, two indices draw different noise over the same scene.
  spec.camera.noise.enabled = true;
  const SimWorld noisy(spec);
  EXPECT_GT(cv::norm(noisy.Render(0).depth, noisy.Render(1).depth, cv::NORM_L1), 0.0);
  EXPECT_DOUBLE_EQ(noisy.frame_period(), 1.0 / 30.0);
}

TEST(SimWorld, BadCommandsAreRefusedWithTheFieldAndLeaveTheWorldAlone) {
  SimWorld world(WorldOf("drawer", 0));
  const State before = world.true_state();
  try {
    world.Execute({1, Eigen::Vector3d(std::nan(""), 0, 0), 0.05});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()), "force: not finite (nan, 0, 0)");
  }
  try {
    world.Execute({1, Eigen::Vector3d::UnitX(), -0.1});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()), "step: -0.1 (expected a finite number of metres > 0)");
  }
  EXPECT_EQ(MaxGap(world.true_state(), before), 0.0);
  EXPECT_EQ(world.ee_state().sequence, 0u);
}

TEST(SimWorld, TheHandLetsGoAboveTheBreakForceAndThenMovesAlone) {
  WorldSpec spec = WorldOf("locked-cabinet", 0);
  spec.physics.grasp_break_force = 20.0;  // [N]
  SimWorld world(spec);
  const State start = world.true_state();
  // 0.05 m into a locked door stretches the 1000 N/m hand by 50 N.
  const EeState ee = world.Execute({1, Eigen::Vector3d::UnitX(), 0.05});
  EXPECT_FALSE(ee.grasped);
  EXPECT_NEAR(ee.X_WE.translation().x() - start[world.world_for_tests().vertices.size() - 1].translation().x(), 0.05, 1e-12);
  const EeState free = world.Execute({2, Eigen::Vector3d::UnitX(), 0.05});
  EXPECT_NEAR(free.X_WE.translation().x() - ee.X_WE.translation().x(), 0.05, 1e-12);
  EXPECT_EQ(MaxGap(world.true_state(), start), 0.0);
  world.Regrasp();
  EXPECT_TRUE(world.ee_state().grasped);
}

TEST(SimWorld, AnInvalidWorldIsRefusedWithItsFieldPath) {
  WorldSpec spec = WorldOf("drawer", 0);
  spec.markers[2].vertex = "tag9";
  try {
    SimWorld world(spec);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()), "markers[2].vertex: \"tag9\" is not a vertex");
  }
}

}  // namespace
}  // namespace gkplan::simworld

namespace gkplan::simworld {
namespace {

/// The first ```json block of docs/worlds.md after its "A world, field by
/// field" heading: the hand-written example.
std::string DocExample() {
  std::ifstream in(std::string(GKPLAN_DOCS_DIR) + "/worlds.md");
  const std::string doc{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::size_t section = doc.find("## A world, field by field");
  const std::size_t begin = doc.find("```json\n", section);
  const std::size_t end = doc.find("```", begin + 8);
  if (section == std::string::npos || begin == std::string::npos || end == std::string::npos) return "";
  return doc.substr(begin + 8, end - begin - 8);
}

TEST(WorldDoc, TheExampleWorldIsValidAndItsDrawerSlides) {
  const std::string json = DocExample();
  ASSERT_FALSE(json.empty());
  const WorldSpec spec = convert::ParseWorldJson(json, "docs/worlds.md");
  EXPECT_EQ(spec.name, "small-drawer");
  EXPECT_EQ(spec.camera.noise_seed, 7u);
  EXPECT_DOUBLE_EQ(spec.camera.cx, 319.5);  // defaulted from the width
  SimWorld world(spec);
  const Eigen::Vector3d start = world.true_state()[2].translation();
  world.Execute({1, Eigen::Vector3d::UnitY(), 0.05});  // across the slide
  EXPECT_LT((world.true_state()[2].translation() - start).norm(), 1e-6);
  const EeState ee = world.Execute({2, Eigen::Vector3d::UnitX(), 0.05});  // along it
  // One step less friction / stiffness = 0.5 N / 1000 N/m.
  EXPECT_NEAR(ee.X_WE.translation().x() - start.x(), 0.05 - 0.0005, 5e-4);
  EXPECT_EQ(ee.sequence, 2u);
}

}  // namespace
}  // namespace gkplan::simworld
