// SPDX-License-Identifier: Apache-2.0
// The default PR2 stance in front of the bundled objects (core/scenarios):
// every grasp vertex within reach, and none from 2 m farther back.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "core/gkgraph/types.h"
#include "core/scenarios/scenarios.h"
#include "robot_bridge/reach/arm_reachability.h"
#include "robot_bridge/reach/pr2.h"

namespace gkplan::reach {
namespace {

constexpr int kScenarioSeeds = 10;  // marker layouts and hinge sides per scenario
constexpr double kStepBack = 2.0;   // [m]

ArmModel ArmAt(const Pr2Stance& stance) {
  return ArmModel::Load(GKPLAN_PR2_ARM_URDF, kPr2ArmBaseLink, kPr2ArmTipLink, CalcTorsoPose(stance));
}

Eigen::Isometry3d GraspOf(const Scenario& s) {
  for (const Vertex& v : s.problem.vertices) {
    if (v.id == s.problem.goal.vertex) return HandPoseAtGrasp(v.pose);
  }
  ADD_FAILURE() << s.name << ": no vertex " << s.problem.goal.vertex;
  return Eigen::Isometry3d::Identity();
}

TEST(ScenariosReachTest, TheDefaultStanceFacesTheObjectsWithTheTorsoWhereTheDescriptionPutsIt) {
  const Eigen::Isometry3d X_WT = CalcTorsoPose(DefaultPr2Stance());
  // Footprint at x = 0.75 facing −x; the torso 0.05 m behind the base centre
  // (so at larger x), 0.051 + 0.739675 + 0.2 m up.
  EXPECT_TRUE(X_WT.translation().isApprox(Eigen::Vector3d(0.8, 0.0, 0.990675), 1e-12)) << X_WT.translation().transpose();
  EXPECT_TRUE(X_WT.linear().col(0).isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
  // The right shoulder (y = −0.188 in the torso) is at W y = +0.188: the robot's right is +y.
  EXPECT_TRUE(ArmAt(DefaultPr2Stance()).p_W_first_joint().isApprox(Eigen::Vector3d(0.8, 0.188, 0.990675), 1e-12));
}

TEST(ScenariosReachTest, EveryBundledGraspVertexIsReachableFromTheDefaultStance) {
  ArmReachability reach(ArmAt(DefaultPr2Stance()));
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 0; seed < kScenarioSeeds; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      std::string why;
      EXPECT_TRUE(reach.Check(GraspOf(s), &why)) << name << " seed " << seed << ": " << why;
    }
  }
}

TEST(ScenariosReachTest, TheDrawerStaysReachableAllAlongItsPull) {
  // The drawer's true mechanism is the slide along W +x; its goal is 0.3 m.
  const Scenario s = MakeScenario("drawer", 0);
  ASSERT_EQ(s.problem.candidates[s.truth].name, "slide");
  ArmReachability reach(ArmAt(DefaultPr2Stance()));
  for (int step = 0; step <= 6; ++step) {
    Eigen::Isometry3d X = GraspOf(s);
    X.translation().x() += 0.05 * step;
    std::string why;
    EXPECT_TRUE(reach.Check(X, &why)) << "pulled " << 0.05 * step << " m: " << why;
  }
}

TEST(ScenariosReachTest, TwoMetresFartherBackNoGraspVertexIsReachable) {
  Pr2Stance back = DefaultPr2Stance();
  back.X_W_footprint.translation().x() += kStepBack;
  ArmReachability reach(ArmAt(back));
  for (const std::string& name : ScenarioNames()) {
    const Scenario s = MakeScenario(name, 0);
    std::string why;
    EXPECT_FALSE(reach.Check(GraspOf(s), &why)) << name;
    EXPECT_NE(why.find("from r_shoulder_pan_joint at p_W = (2.8, 0.188, 0.990675) m; the arm reaches at most 1.001 m"),
              std::string::npos)
        << name << ": " << why;
  }
}

TEST(ScenariosReachTest, ATorsoLiftOutsideItsTravelIsNamed) {
  Pr2Stance s = DefaultPr2Stance();
  s.torso_lift = 0.4;
  try {
    CalcTorsoPose(s);
    FAIL() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "stance.torso_lift: 0.4 m, expected within [0, 0.33] m");
  }
}

}  // namespace
}  // namespace gkplan::reach
