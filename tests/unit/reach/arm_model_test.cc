// SPDX-License-Identifier: Apache-2.0
// ArmModel on the real deploy/robots/pr2_arm.urdf: forward kinematics against
// the link lengths summed by hand, IK round trips, limits, and every load error.
#include "robot_bridge/reach/arm_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>

#include "core/gkgraph/types.h"
#include "tests/unit/error_of.h"

namespace gkplan::reach {
namespace {

using ::gkplan::testing::ErrorOf;

constexpr double kShoulderOffset = 0.1;   // [m] shoulder pan axis to shoulder lift axis
constexpr double kUpperArm = 0.4;         // [m] shoulder to elbow flex axis
constexpr double kForearm = 0.321;        // [m] elbow to wrist flex axis
constexpr double kToolOffset = 0.18;      // [m] wrist to tool_frame
constexpr double kShoulderY = -0.188;     // [m] right shoulder pan axis in the torso frame
constexpr double kFk = 1e-9;              // [m] FK agreement with the hand sums
constexpr double kPosTol = 1e-3;          // [m] the round-trip tolerance
constexpr double kRotTol = std::numbers::pi / 180.0;  // [rad]

std::string Urdf() { return GKPLAN_PR2_ARM_URDF; }

ArmModel LoadArm(const Eigen::Isometry3d& X_W_base = Eigen::Isometry3d::Identity()) {
  return ArmModel::Load(Urdf(), "torso_lift_link", "tool_frame", X_W_base);
}

/// Writes `text` to a fresh file under the test's temporary directory.
std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A joint vector drawn uniformly within the limits (continuous joints in [-π, π]).
Eigen::VectorXd RandomWithinLimits(const ArmModel& arm, std::mt19937_64& rng) {
  Eigen::VectorXd q(arm.num_joints());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < arm.num_joints(); ++i) {
    const ArmJoint& j = arm.joints()[static_cast<std::size_t>(i)];
    const double lo = j.type == ArmJointType::kContinuous ? -std::numbers::pi : j.lower;
    const double hi = j.type == ArmJointType::kContinuous ? std::numbers::pi : j.upper;
    q(i) = lo + (hi - lo) * u(rng);
  }
  return q;
}

double Angle(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

TEST(ArmModelTest, TheChainHasThePr2ArmJointsInOrderWithTheirLimits) {
  const ArmModel arm = LoadArm();
  ASSERT_EQ(arm.num_joints(), 7);
  const std::vector<std::string> names{"r_shoulder_pan_joint", "r_shoulder_lift_joint", "r_upper_arm_roll_joint",
                                       "r_elbow_flex_joint",   "r_forearm_roll_joint",  "r_wrist_flex_joint",
                                       "r_wrist_roll_joint"};
  for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(arm.joints()[i].name, names[i]);
  // Right side of the PR2 description: pan = -π/4 ∓ 1.5, roll = -1.55 ∓ 2.35.
  EXPECT_NEAR(arm.joints()[0].lower, -std::numbers::pi / 4 - 1.5, 1e-9);
  EXPECT_NEAR(arm.joints()[0].upper, -std::numbers::pi / 4 + 1.5, 1e-9);
  EXPECT_DOUBLE_EQ(arm.joints()[1].lower, -0.5236);
  EXPECT_DOUBLE_EQ(arm.joints()[1].upper, 1.3963);
  EXPECT_DOUBLE_EQ(arm.joints()[2].lower, -3.9);
  EXPECT_DOUBLE_EQ(arm.joints()[2].upper, 0.8);
  EXPECT_DOUBLE_EQ(arm.joints()[3].lower, -2.3213);
  EXPECT_DOUBLE_EQ(arm.joints()[3].upper, 0.0);
  EXPECT_EQ(arm.joints()[4].type, ArmJointType::kContinuous);
  EXPECT_DOUBLE_EQ(arm.joints()[5].lower, -2.18);
  EXPECT_DOUBLE_EQ(arm.joints()[5].upper, 0.0);
  EXPECT_EQ(arm.joints()[6].type, ArmJointType::kContinuous);
}

TEST(ArmModelTest, ZeroPosePutsTheToolAtTheSummedLinkLengthsAheadOfTheShoulder) {
  const ArmModel arm = LoadArm();
  const Eigen::Isometry3d X = arm.CalcTipPose(Eigen::VectorXd::Zero(7));
  const Eigen::Vector3d p_shoulder(0.0, kShoulderY, 0.0);
  EXPECT_NEAR((arm.p_W_first_joint() - p_shoulder).norm(), 0.0, kFk);
  const Eigen::Vector3d expected = p_shoulder + Eigen::Vector3d(kShoulderOffset + kUpperArm + kForearm + kToolOffset, 0, 0);
  EXPECT_NEAR((X.translation() - expected).norm(), 0.0, kFk) << X.translation().transpose();
  EXPECT_NEAR(Angle(X.linear(), Eigen::Matrix3d::Identity()), 0.0, 1e-12);
  EXPECT_NEAR(arm.reach_bound(), kShoulderOffset + kUpperArm + kForearm + kToolOffset, kFk);
}

TEST(ArmModelTest, ElbowFlexedANegativeQuarterTurnPointsTheForearmUp) {
  const ArmModel arm = LoadArm();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q(3) = -std::numbers::pi / 2;  // about +y: R_y(-π/2) takes x to +z
  const Eigen::Isometry3d X = arm.CalcTipPose(q);
  const Eigen::Vector3d expected(kShoulderOffset + kUpperArm, kShoulderY, kForearm + kToolOffset);
  EXPECT_NEAR((X.translation() - expected).norm(), 0.0, kFk) << X.translation().transpose();
  EXPECT_NEAR((X.linear().col(0) - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
}

TEST(ArmModelTest, TheBasePoseMountsTheWholeChain) {
  Eigen::Isometry3d X_W_base = Eigen::Translation3d(1.0, 2.0, 0.9) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
  const ArmModel here = LoadArm();
  const ArmModel there = here.MovedTo(X_W_base);
  std::mt19937_64 rng(3);
  const Eigen::VectorXd q = RandomWithinLimits(here, rng);
  const Eigen::Isometry3d expected = X_W_base * here.CalcTipPose(q);
  EXPECT_TRUE(there.CalcTipPose(q).isApprox(expected, 1e-12));
  EXPECT_TRUE((there.p_W_first_joint() - X_W_base * here.p_W_first_joint()).norm() < kFk);
}

TEST(ArmModelTest, IkRoundTripsRandomPosesWithinOneMillimetreAndOneDegree) {
  const Eigen::Isometry3d X_W_base = Eigen::Translation3d(0.8, 0.0, 1.0) * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ());
  const ArmModel arm = LoadArm(X_W_base);
  std::mt19937_64 rng(20261215);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::VectorXd q_true = RandomWithinLimits(arm, rng);
    const Eigen::Isometry3d X_target = arm.CalcTipPose(q_true);
    const Reach r = arm.Solve(X_target);
    ASSERT_TRUE(r.reachable) << "trial " << trial << ": " << r.message;
    ASSERT_TRUE(arm.WithinLimits(r.q)) << "trial " << trial;
    const Eigen::Isometry3d X = arm.CalcTipPose(r.q);
    EXPECT_LE((X.translation() - X_target.translation()).norm(), kPosTol) << "trial " << trial;
    EXPECT_LE(Angle(X.linear(), X_target.linear()), kRotTol) << "trial " << trial;
    EXPECT_NEAR(r.position_error, (X.translation() - X_target.translation()).norm(), 1e-12);
    EXPECT_NE(r.message.find("reachable: hand at p_W = "), std::string::npos) << r.message;
  }
}

TEST(ArmModelTest, PositionOnlyIgnoresTheOrientationButNotThePosition) {
  const ArmModel arm = LoadArm();
  std::mt19937_64 rng(11);
  IkOptions options;
  options.orientation = OrientationMode::kPositionOnly;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Isometry3d X_target = arm.CalcTipPose(RandomWithinLimits(arm, rng));
    // Any orientation: the position alone was reached by some joint vector.
    X_target.linear() = Eigen::AngleAxisd(0.1 * trial, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    const Reach r = arm.Solve(X_target, {}, options);
    ASSERT_TRUE(r.reachable) << "trial " << trial << ": " << r.message;
    EXPECT_TRUE(arm.WithinLimits(r.q));
    EXPECT_LE((arm.CalcTipPose(r.q).translation() - X_target.translation()).norm(), kPosTol);
  }
}

TEST(ArmModelTest, ASeedAtASolutionIsTriedFirstAndKept) {
  const ArmModel arm = LoadArm();
  std::mt19937_64 rng(5);
  const Eigen::VectorXd q_true = RandomWithinLimits(arm, rng);
  const Reach r = arm.Solve(arm.CalcTipPose(q_true), Seed{q_true});
  ASSERT_TRUE(r.reachable) << r.message;
  EXPECT_EQ(r.attempts, 1);
  EXPECT_LT((r.q - q_true).norm(), 1e-6);
}

TEST(ArmModelTest, APoseOneAndAHalfMetresFromTheShoulderIsUnreachableAndNamed) {
  const ArmModel arm = LoadArm();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = arm.p_W_first_joint() + Eigen::Vector3d(1.5, 0.0, 0.0);  // (1.5, -0.188, 0)
  for (OrientationMode mode : {OrientationMode::kFull, OrientationMode::kPositionOnly}) {
    IkOptions options;
    options.orientation = mode;
    const Reach r = arm.Solve(X, {}, options);
    EXPECT_FALSE(r.reachable);
    EXPECT_EQ(r.message,
              "unreachable: hand at p_W = (1.5, -0.188, 0) m, rpy = (0, 0, 0) rad is 1.5 m from r_shoulder_pan_joint "
              "at p_W = (0, -0.188, 0) m; the arm reaches at most 1.001 m");
  }
}

TEST(ArmModelTest, JointLimitsAreRespected) {
  // The same arm with the elbow allowed only [-0.1, 0] rad: a pose the real
  // arm reaches with its elbow bent at -π/2 needs a wrist 0.49–0.69 m from
  // the shoulder lift axis, which a nearly straight elbow (≥ 0.72 m) cannot give.
  std::string text = ReadFile(Urdf());
  const std::string elbow = R"(<limit lower="-2.3213" upper="0.0")";
  ASSERT_NE(text.find(elbow), std::string::npos);
  text.replace(text.find(elbow), elbow.size(), R"(<limit lower="-0.1" upper="0.0")");
  const ArmModel stiff = ArmModel::Load(WriteTemp("stiff_elbow.urdf", text), "torso_lift_link", "tool_frame",
                                        Eigen::Isometry3d::Identity());
  const ArmModel arm = LoadArm();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q(3) = -std::numbers::pi / 2;
  const Eigen::Isometry3d X = arm.CalcTipPose(q);
  ASSERT_TRUE(arm.Solve(X).reachable);
  const Reach r = stiff.Solve(X);
  EXPECT_FALSE(r.reachable) << r.message;
  EXPECT_NE(r.message.find("unreachable: hand at p_W = (0.5, -0.188, 0.501) m"), std::string::npos) << r.message;
  // Whatever it reports as its best try lies within the stiff limits.
  if (r.q.size() == 7) {
    EXPECT_TRUE(stiff.WithinLimits(r.q));
  }
}

TEST(ArmModelTest, LoadErrorsNameTheFileAndWhatIsWrong) {
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_EQ(ErrorOf([&] { ArmModel::Load("/nonexistent/arm.urdf", "a", "b", I); }),
            "urdf_path: '/nonexistent/arm.urdf' does not exist");

  const std::string garbage = WriteTemp("garbage.urdf", "this is not xml");
  const std::string e1 = ErrorOf([&] { ArmModel::Load(garbage, "a", "b", I); });
  EXPECT_EQ(e1.rfind("urdf_path: '" + garbage + "' is not a valid URDF: ", 0), 0u) << e1;

  const std::string dangling = WriteTemp("dangling.urdf", R"(<robot name="r"><link name="a"/>
    <joint name="j" type="fixed"><parent link="a"/><child link="nowhere"/></joint></robot>)");
  const std::string e2 = ErrorOf([&] { ArmModel::Load(dangling, "a", "b", I); });
  EXPECT_EQ(e2.rfind("urdf_path: '" + dangling + "' is not a valid URDF: ", 0), 0u) << e2;
  EXPECT_NE(e2.find("nowhere"), std::string::npos) << e2;

  const std::string e3 = ErrorOf([&] { ArmModel::Load(Urdf(), "base_link", "tool_frame", I); });
  EXPECT_EQ(e3.rfind("base_link: no link 'base_link' in '" + Urdf() + "' (links: r_elbow_flex_link, ", 0), 0u) << e3;
  EXPECT_NE(e3.find("tool_frame, torso_lift_link)"), std::string::npos) << e3;

  const std::string e4 = ErrorOf([&] { ArmModel::Load(Urdf(), "torso_lift_link", "r_gripper_tool_frame", I); });
  EXPECT_EQ(e4.rfind("tip_link: no link 'r_gripper_tool_frame' in '" + Urdf() + "'", 0), 0u) << e4;

  EXPECT_EQ(ErrorOf([&] { ArmModel::Load(Urdf(), "tool_frame", "torso_lift_link", I); }),
            "tip_link: 'torso_lift_link' is not below base_link 'tool_frame' in '" + Urdf() +
                "' (its root is 'torso_lift_link')");

  EXPECT_EQ(ErrorOf([&] { ArmModel::Load(Urdf(), "torso_lift_link", "r_elbow_flex_link", I); }),
            "base_link, tip_link: the chain 'torso_lift_link' -> 'r_elbow_flex_link' in '" + Urdf() +
                "' has 4 moving joints (r_shoulder_pan_joint, r_shoulder_lift_joint, r_upper_arm_roll_joint, "
                "r_elbow_flex_joint), expected 7");

  const std::string floating = WriteTemp("floating.urdf", R"(<robot name="r"><link name="a"/><link name="b"/>
    <joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>)");
  EXPECT_EQ(ErrorOf([&] { ArmModel::Load(floating, "a", "b", I, 1); }),
            "urdf_path: '" + floating + "': joint 'free' between 'a' and 'b' is floating or planar; an arm chain takes "
                                        "revolute, continuous, prismatic and fixed joints");

  EXPECT_EQ(ErrorOf([&] { ArmModel::Load(Urdf(), "torso_lift_link", "tool_frame", I, 0); }),
            "expected_joints: 0, expected > 0");

  Eigen::Isometry3d sheared = Eigen::Isometry3d::Identity();
  sheared.linear()(0, 1) = 0.5;
  const std::string e5 = ErrorOf([&] { ArmModel::Load(Urdf(), "torso_lift_link", "tool_frame", sheared); });
  EXPECT_EQ(e5.rfind("X_W_base: rotation is not orthonormal and right-handed", 0), 0u) << e5;
}

TEST(ArmModelTest, BadQueriesNameTheirField) {
  const ArmModel arm = LoadArm();
  EXPECT_EQ(ErrorOf([&] { arm.CalcTipPose(Eigen::VectorXd::Zero(6)); }),
            "q: 6 joint values, expected 7 (r_shoulder_pan_joint, r_shoulder_lift_joint, r_upper_arm_roll_joint, "
            "r_elbow_flex_joint, r_forearm_roll_joint, r_wrist_flex_joint, r_wrist_roll_joint)");
  Eigen::Isometry3d nan = Eigen::Isometry3d::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_EQ(ErrorOf([&] { arm.Solve(nan); }).rfind("X_W_hand: not finite", 0), 0u);
  EXPECT_EQ(ErrorOf([&] { arm.Solve(Eigen::Isometry3d::Identity(), Seed{Eigen::VectorXd::Zero(3)}); }),
            "seed.q: 3 joint values, expected 7 or none");
  IkOptions bad;
  bad.position_tolerance = 0.0;
  EXPECT_EQ(ErrorOf([&] { arm.Solve(Eigen::Isometry3d::Identity(), {}, bad); }),
            "options.position_tolerance: 0 m, expected > 0");
}

TEST(ArmModelTest, OrientationModesParseByName) {
  EXPECT_EQ(ParseOrientationMode("full", "reach.orientation"), OrientationMode::kFull);
  EXPECT_EQ(ParseOrientationMode("position-only", "reach.orientation"), OrientationMode::kPositionOnly);
  EXPECT_EQ(OrientationModeName(OrientationMode::kPositionOnly), "position-only");
  EXPECT_EQ(ErrorOf([] { ParseOrientationMode("loose", "reach.orientation"); }),
            "reach.orientation: 'loose' is not an orientation mode (expected 'full' or 'position-only')");
}

}  // namespace
}  // namespace gkplan::reach
