// SPDX-License-Identifier: Apache-2.0
// ArmReachability through the Reachability interface the executive uses.
#include "robot_bridge/reach/arm_reachability.h"

#include <gtest/gtest.h>

#include <memory>
#include <numbers>
#include <string>

#include "core/gkgraph/types.h"

namespace gkplan::reach {
namespace {

ArmModel LoadArm() {
  return ArmModel::Load(GKPLAN_PR2_ARM_URDF, "torso_lift_link", "tool_frame", Eigen::Isometry3d::Identity());
}

/// A hand in the torso frame 0.7 m ahead of the right shoulder, pointing forward.
Eigen::Isometry3d AheadOfTheShoulder(double ahead) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(ahead, -0.188, 0.0);
  return X;
}

TEST(ArmReachabilityTest, AnswersThroughTheInterfaceAndExplainsOnlyARefusal) {
  std::unique_ptr<Reachability> reach = std::make_unique<ArmReachability>(LoadArm());
  std::string why = "untouched";
  EXPECT_TRUE(reach->Check(AheadOfTheShoulder(0.7), &why));
  EXPECT_EQ(why, "untouched");
  EXPECT_FALSE(reach->Check(AheadOfTheShoulder(1.2), &why));
  EXPECT_NE(why.find("unreachable: hand at p_W = (1.2, -0.188, 0) m"), std::string::npos) << why;
  EXPECT_FALSE(reach->Check(AheadOfTheShoulder(1.2), nullptr));
}

TEST(ArmReachabilityTest, EachAnswerSeedsTheNextSoTheJointsMoveLittle) {
  ArmReachability reach(LoadArm());
  ASSERT_TRUE(reach.Check(AheadOfTheShoulder(0.7), nullptr));
  Eigen::VectorXd q = reach.last()->q;
  for (int step = 1; step <= 10; ++step) {
    ASSERT_TRUE(reach.Check(AheadOfTheShoulder(0.7 - 0.01 * step), nullptr)) << step;
    EXPECT_EQ(reach.last()->attempts, 1) << "step " << step << " was not solved from the previous joints";
    EXPECT_LT((reach.last()->q - q).norm(), 0.1) << step;  // [rad] for 1 cm of hand travel
    q = reach.last()->q;
  }
  reach.ResetSeed();
  ASSERT_TRUE(reach.Check(AheadOfTheShoulder(0.6), nullptr));
}

TEST(ArmReachabilityTest, PositionOnlyAcceptsAHandTurnedBackWhereFullRefuses) {
  // 0.95 m ahead of the shoulder, pointing back at the robot: the wrist would
  // sit 1.13 m out, beyond the 0.821 m to the wrist; the tool point alone is
  // within the 1.001 m the stretched arm reaches.
  Eigen::Isometry3d X = AheadOfTheShoulder(0.95);
  X.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  ArmReachability full(LoadArm());
  std::string why;
  EXPECT_FALSE(full.Check(X, &why));
  EXPECT_NE(why.find("unreachable: hand at p_W = (0.95, -0.188, 0) m"), std::string::npos) << why;
  IkOptions options;
  options.orientation = OrientationMode::kPositionOnly;
  ArmReachability free(LoadArm(), options);
  EXPECT_TRUE(free.Check(X, &why)) << why;
}

TEST(ArmReachabilityTest, TheDefaultKeepsTheGraspOrientation) {
  EXPECT_EQ(ArmReachability(LoadArm()).options().orientation, OrientationMode::kFull);
}

TEST(ArmReachabilityTest, BadOptionsAreRefusedAtConstruction) {
  IkOptions bad;
  bad.orientation_tolerance = -1.0;
  try {
    ArmReachability reach(LoadArm(), bad);
    FAIL() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "options.orientation_tolerance: -1 rad, expected > 0");
  }
}

TEST(ArmReachabilityTest, AGraspingHandApproachesIntoTheSurface) {
  // A front-face vertex of the bundled scenarios: z_V = W +x (out of the
  // face), x_V = W +y, y_V = W +z.
  Eigen::Isometry3d X_WV = Eigen::Isometry3d::Identity();
  X_WV.linear().col(0) = Eigen::Vector3d::UnitY();
  X_WV.linear().col(1) = Eigen::Vector3d::UnitZ();
  X_WV.linear().col(2) = Eigen::Vector3d::UnitX();
  X_WV.translation() = Eigen::Vector3d(0.12, 0.0, 0.75);
  const Eigen::Isometry3d X_WH = HandPoseAtGrasp(X_WV);
  EXPECT_TRUE(X_WH.translation().isApprox(X_WV.translation()));
  EXPECT_TRUE(X_WH.linear().col(0).isApprox(-Eigen::Vector3d::UnitX()));  // approach: into the face
  EXPECT_TRUE(X_WH.linear().col(1).isApprox(Eigen::Vector3d::UnitZ()));   // fingers close vertically
  EXPECT_TRUE(X_WH.linear().col(2).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(X_WH.linear().determinant(), 1.0, 1e-12);
}

TEST(OffsetReachabilityTest, AsksTheArmAboutTheToolFrameHeldAtTheOffset) {
  // The executive commands a grasp frame G; the arm's tool frame is G · X_GH.
  // G 0.7 m ahead of the shoulder with the tool turned back 0.1 m behind it:
  // the arm is asked about the tool frame, 0.6 m ahead, turned.
  ArmReachability arm(LoadArm());
  Eigen::Isometry3d X_GH = Eigen::Isometry3d::Identity();
  X_GH.translation() = Eigen::Vector3d(-0.1, 0.0, 0.0);
  X_GH.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  OffsetReachability offset(arm, X_GH);
  std::string why;
  EXPECT_TRUE(offset.Check(AheadOfTheShoulder(0.7), &why)) << why;
  ASSERT_TRUE(arm.last().has_value());
  const Eigen::Isometry3d asked = AheadOfTheShoulder(0.7) * X_GH;
  EXPECT_TRUE(arm.model().CalcTipPose(arm.last()->q).isApprox(asked, 1e-3));
  // G 1.2 m ahead puts the tool at 1.1 m, beyond the arm's 1.001 m; the message names the tool.
  EXPECT_FALSE(offset.Check(AheadOfTheShoulder(1.2), &why));
  EXPECT_NE(why.find("unreachable: hand at p_W = (1.1, -0.188, 0) m"), std::string::npos) << why;
}

TEST(OffsetReachabilityTest, ANonRigidOffsetIsRefused) {
  AlwaysReachable everywhere;
  Eigen::Isometry3d X_GH = Eigen::Isometry3d::Identity();
  X_GH.linear() *= 2.0;
  try {
    OffsetReachability offset(everywhere, X_GH);
    FAIL() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "X_GH: not a rigid pose (det R = 8, expected a rotation)");
  }
}

}  // namespace
}  // namespace gkplan::reach
