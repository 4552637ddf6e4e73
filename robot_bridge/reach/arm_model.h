// SPDX-License-Identifier: Apache-2.0
// A serial arm read from a URDF (urdfdom), turned into a KDL chain
// (kdl_parser) and solved with orocos KDL's Levenberg–Marquardt inverse
// kinematics (KDL::ChainIkSolverPos_LMA), restarted from several seeds and
// checked against the URDF's joint limits.
//
// Frames: W is the world; B is the chain's base link (for
// deploy/robots/pr2_arm.urdf, the PR2's torso_lift_link); T is the chain's tip
// link (the hand's grasp frame, `tool_frame`). X_AB is the pose of frame B
// measured in frame A. Lengths in metres, angles in radians.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

namespace gkplan::reach {

/// What a hand pose constrains. kFull: position and orientation of the tip.
/// kPositionOnly: the tip's origin only (a hand whose grip lets it turn
/// freely about the handle).
enum class OrientationMode { kFull, kPositionOnly };

/// "full" or "position-only".
std::string_view OrientationModeName(OrientationMode mode);

/// Parses "full" or "position-only".
/// @param field the field path named in the error, e.g. "reach.orientation".
/// @throws InvalidArgument naming `field`, the text and the accepted values.
OrientationMode ParseOrientationMode(std::string_view text, std::string_view field);

/// The URDF joint types a chain may contain besides "fixed".
enum class ArmJointType { kRevolute, kContinuous, kPrismatic };

/// One moving joint of the chain, in chain order (base to tip).
struct ArmJoint {
  std::string name;
  ArmJointType type = ArmJointType::kRevolute;
  double lower = 0.0;  ///< [rad] ([m] if prismatic); -inf when continuous
  double upper = 0.0;  ///< [rad] ([m] if prismatic); +inf when continuous
};

struct IkOptions {
  OrientationMode orientation = OrientationMode::kFull;
  double position_tolerance = 1e-3;                 ///< [m] largest accepted |p_achieved − p_target|
  double orientation_tolerance = std::numbers::pi / 180.0;  ///< [rad] largest accepted rotation angle between the two
  int random_seeds = 64;        ///< restarts from joint vectors drawn uniformly within the limits
  std::uint64_t rng_seed = 1;   ///< draws those restarts: the same call always gives the same answer
  int max_iterations = 300;     ///< per restart (KDL LMA iterations)
};

/// @throws InvalidArgument naming the field ("options.position_tolerance",
///   ...) when a tolerance is not > 0, random_seeds < 0 or max_iterations <= 0.
void ValidateIkOptions(const IkOptions& options);

/// Where the IK starts. Empty `q`: from the middle of the joint ranges, then
/// the random restarts. Otherwise from `q` first (e.g. the previous solution,
/// so consecutive poses get nearby joint vectors).
struct Seed {
  Eigen::VectorXd q;  ///< [rad] one per moving joint, chain order; empty = none
};

/// The outcome of one inverse-kinematics query (a planning outcome, never an
/// exception).
struct Reach {
  bool reachable = false;
  Eigen::VectorXd q;               ///< [rad] the solution (within limits) or, when unreachable, the best found
  double position_error = 0.0;     ///< [m] |p_WT(q) − p_W_target|
  double orientation_error = 0.0;  ///< [rad] angle of R_WT(q)ᵀ R_W_target
  int attempts = 0;                ///< seeds tried
  std::string message;             ///< one line: the pose, the errors, and when unreachable why
};

/// An immutable serial chain with its base mounted at X_W_base. Cheap to copy
/// (the chain is shared); Solve and CalcTipPose are const and thread-safe.
class ArmModel {
 public:
  /// Reads `urdf_path` and extracts the chain from link `base_link` down to
  /// link `tip_link`, mounted so that the base link's pose in W is X_W_base.
  /// @param expected_joints the number of moving joints the chain must have
  ///   (7 for an arm with a redundant elbow, like the PR2's).
  /// @throws InvalidArgument, naming the file, when it is missing or
  ///   unreadable, is not a valid URDF (with urdfdom's reason), names no link
  ///   `base_link` or `tip_link` (listing the links), has `tip_link` not below
  ///   `base_link`, or gives a chain with a number of moving joints other than
  ///   `expected_joints` (listing them); and naming "X_W_base" when it is not
  ///   finite or its rotation is not orthonormal, and "expected_joints" when
  ///   it is not > 0.
  static ArmModel Load(const std::string& urdf_path, const std::string& base_link, const std::string& tip_link,
                       const Eigen::Isometry3d& X_W_base, int expected_joints = 7);

  /// The same chain mounted elsewhere (e.g. the robot standing at another spot).
  /// @throws InvalidArgument as Load does for X_W_base.
  ArmModel MovedTo(const Eigen::Isometry3d& X_W_base) const;

  /// Forward kinematics: X_WT, the tip's pose in W at joint vector `q` [rad].
  /// @throws InvalidArgument when q's size is not num_joints() or q is not finite.
  Eigen::Isometry3d CalcTipPose(const Eigen::VectorXd& q) const;

  /// Inverse kinematics: a joint vector within the joint limits that puts the
  /// tip at X_W_hand, within `options`' tolerances. Restarts from `seed`, the
  /// middle of the ranges and `options.random_seeds` random vectors, and stops
  /// at the first acceptable solution. A pose farther from the first joint
  /// than the chain can stretch is rejected without running the solver.
  /// @throws InvalidArgument when X_W_hand is not finite or its rotation is
  ///   not orthonormal, when seed.q is non-empty with the wrong size, or when
  ///   options are out of range (tolerances must be > 0, random_seeds ≥ 0,
  ///   max_iterations > 0).
  Reach Solve(const Eigen::Isometry3d& X_W_hand, const Seed& seed = {}, const IkOptions& options = {}) const;

  /// True when every entry of q is within its joint's limits (± 1e-9).
  bool WithinLimits(const Eigen::VectorXd& q) const;

  int num_joints() const;
  const std::vector<ArmJoint>& joints() const;
  const std::string& urdf_path() const;
  const std::string& base_link() const;
  const std::string& tip_link() const;
  const Eigen::Isometry3d& X_W_base() const { return X_W_base_; }
  /// p_W of the first moving joint's origin (for the PR2, the shoulder) [m].
  Eigen::Vector3d p_W_first_joint() const;
  /// [m] an upper bound on the distance from the first joint's origin to the
  /// tip: the sum of the fixed distances between consecutive joint origins
  /// and the tip (+inf when the chain has a prismatic joint).
  double reach_bound() const;

  struct Chain;  ///< the KDL side, defined in arm_model.cc

 private:
  ArmModel(std::shared_ptr<const Chain> chain, const Eigen::Isometry3d& X_W_base);

  std::shared_ptr<const Chain> chain_;
  Eigen::Isometry3d X_W_base_ = Eigen::Isometry3d::Identity();
};

}  // namespace gkplan::reach
