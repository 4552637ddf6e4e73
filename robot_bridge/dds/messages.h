// SPDX-License-Identifier: Apache-2.0
// The C++ values of the gkplan DDS topics. Each mirrors one IDL struct of
// proto/dds/*.idl field for field (ROS 2 sensor_msgs, geometry_msgs and the
// gkplan_msgs package); the readers and writers of topics.h convert them to
// and from the idlc-generated C types, so nothing outside robot_bridge/dds
// sees the DDS C API.
//
// Frames: X_AB is the pose of frame B in frame A. "base" (B) is the robot base
// frame, the frame W of the planning problem's vertex poses; C is the camera's
// optical frame (x right, y down, z forward); H is the hand. Units: metres,
// radians, seconds.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gkplan::dds {

/// builtin_interfaces/msg/Time: sec + nanosec / 1e9 seconds since the Unix
/// epoch on the system clock, as ROS 2 stamps messages.
struct Time {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;  ///< [ns], < 1e9 in a valid stamp

  /// The system clock now.
  static Time Now();
  /// `ns` nanoseconds since the epoch.
  static Time FromNanoseconds(std::int64_t ns);
  std::int64_t nanoseconds() const { return std::int64_t{sec} * 1'000'000'000 + nanosec; }
  double seconds() const { return static_cast<double>(nanoseconds()) * 1e-9; }
  bool operator==(const Time&) const = default;
};

/// std_msgs/msg/Header.
struct Header {
  Time stamp;
  std::string frame_id;  ///< the frame the message's data are expressed in
  bool operator==(const Header&) const = default;
};

/// geometry_msgs/msg/Pose: a frame's position [m] and orientation (a unit
/// quaternion) in its parent frame.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  /// The pose as a transform (the quaternion normalised).
  Eigen::Isometry3d isometry() const;
  /// The pose of a transform whose linear part is a rotation.
  static Pose FromIsometry(const Eigen::Isometry3d& X);
  bool operator==(const Pose& other) const {
    return position == other.position && orientation.coeffs() == other.orientation.coeffs();
  }
};

/// sensor_msgs/msg/Image: `height` rows of `step` bytes.
struct Image {
  Header header;  ///< acquisition time; frame_id: the camera optical frame
  std::uint32_t height = 0;  ///< [px]
  std::uint32_t width = 0;   ///< [px]
  /// "bgr8", "rgb8", "bgra8", "rgba8", "mono8" (colour) or "16UC1" / "mono16"
  /// (depth in millimetres, 0 = no reading) or "32FC1" (depth in metres,
  /// NaN or 0 = no reading). Anything else is not read.
  std::string encoding;
  std::uint8_t is_bigendian = 0;  ///< byte order of 16/32-bit pixels
  std::uint32_t step = 0;         ///< [bytes] per row, >= width × bytes per pixel
  std::vector<std::uint8_t> data;  ///< height × step bytes
  bool operator==(const Image&) const = default;
};

/// sensor_msgs/msg/RegionOfInterest.
struct RegionOfInterest {
  std::uint32_t x_offset = 0;  ///< [px]
  std::uint32_t y_offset = 0;  ///< [px]
  std::uint32_t height = 0;    ///< [px] 0 = full image
  std::uint32_t width = 0;     ///< [px] 0 = full image
  bool do_rectify = false;
  bool operator==(const RegionOfInterest&) const = default;
};

/// sensor_msgs/msg/CameraInfo (matrices row-major).
struct CameraInfo {
  Header header;  ///< acquisition time; frame_id: the camera optical frame
  std::uint32_t height = 0;  ///< [px] calibrated image size
  std::uint32_t width = 0;   ///< [px]
  /// "plumb_bob" (5 coefficients), "rational_polynomial" (8), "equidistant"
  /// (4); other models are passed through unchecked.
  std::string distortion_model = "plumb_bob";
  std::vector<double> d;
  std::array<double, 9> k{};   ///< [fx 0 cx; 0 fy cy; 0 0 1] [px]; k[0] = 0: uncalibrated
  std::array<double, 9> r{};   ///< rectification rotation
  std::array<double, 12> p{};  ///< projection [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0] [px]
  std::uint32_t binning_x = 0;
  std::uint32_t binning_y = 0;
  RegionOfInterest roi;
  bool operator==(const CameraInfo&) const = default;
};

/// geometry_msgs/msg/PoseStamped: the pose of a frame in `header.frame_id`.
/// On rt/gkplan/camera/pose: X_BC, the camera optical frame in the base frame.
struct PoseStamped {
  Header header;
  Pose pose;
  bool operator==(const PoseStamped&) const = default;
};

/// One marker (a GK-Graph vertex) in one camera frame.
struct MarkerObservation {
  std::string vertex_id;      ///< the planning problem's vertex id, e.g. "tag3"
  std::int32_t marker_id = 0;  ///< the fiducial's id in its family
  Pose pose;                   ///< X_BV in the observation's frame
  /// Covariance of (x, y, z, rotation about X, Y, Z) [m², m·rad, rad²],
  /// symmetric with a non-negative diagonal.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  /// Seen in this frame; false: `pose` is the last or a predicted pose.
  bool visible = true;
  bool operator==(const MarkerObservation&) const = default;
};

/// rt/gkplan/observation: the vertices seen in one camera frame.
struct Observation {
  Header header;  ///< stamp: the camera frame's; frame_id: the base frame
  std::vector<MarkerObservation> markers;  ///< vertex ids unique
  bool operator==(const Observation&) const = default;
};

/// rt/gkplan/candidates: the candidate mechanisms and everything else a
/// gkplan.v1.PlanningProblem holds. `problem` is that message's protobuf
/// binary encoding; candidates.h packs and unpacks it. `candidate_names` and
/// `prior` repeat the problem's candidates and belief for readers that do not
/// speak protobuf; a reader drops a set in which they disagree.
struct CandidateSet {
  Header header;  ///< frame_id: the frame of the problem's poses
  std::uint64_t seq = 0;  ///< increases with every new set of a publisher
  std::vector<std::string> candidate_names;
  std::vector<double> prior;  ///< one per candidate, >= 0, sum 1 within 1e-6
  std::string problem;        ///< serialized gkplan.v1.PlanningProblem
  bool operator==(const CandidateSet&) const = default;
};

/// rt/gkplan/ee_command: one action. The hand's set point moves by
/// step × force.
struct EeCommand {
  Header header;  ///< frame_id: the frame of `force` (the base frame)
  std::uint64_t seq = 0;  ///< 1, 2, ...: a new one for every command
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< [unit force]
  double step = 0.05;  ///< [m] per unit of force, > 0
  bool operator==(const EeCommand&) const = default;
};

/// rt/gkplan/ee_state: where the hand is after (or while) executing a command.
struct EeState {
  Header header;  ///< frame_id: the frame of `hand_pose` (the base frame)
  std::uint64_t command_seq = 0;  ///< the command this state answers; 0 = none yet
  Pose hand_pose;                 ///< X_BH achieved
  bool grasped = false;  ///< the hand holds (is in contact with) the handle
  bool settled = false;  ///< the motion of `command_seq` has come to rest
  bool operator==(const EeState&) const = default;
};

/// The values of EpisodeStatus::state (gkplan_msgs EPISODE_* constants).
enum class EpisodeState : std::uint8_t {
  kPlanning = 0,
  kExecuting = 1,
  kReplanning = 2,
  kSucceeded = 3,
  kStopped = 4,
};

/// "planning", "executing", "replanning", "succeeded", "stopped".
const char* EpisodeStateName(EpisodeState state);

/// rt/gkplan/episode/status: how an episode (sense-plan-act) goes.
struct EpisodeStatus {
  Header header;
  EpisodeState state = EpisodeState::kPlanning;
  std::uint32_t step = 0;     ///< actions executed so far
  std::uint32_t replans = 0;  ///< replans so far
  std::vector<std::string> candidate_names;
  std::vector<double> belief;  ///< one per candidate, >= 0, sum 1 within 1e-6
  std::int32_t last_action = -1;  ///< index into the action set; -1 = none yet
  Eigen::Vector3d last_force = Eigen::Vector3d::Zero();  ///< [unit force], base frame
  std::string message;  ///< why the episode stopped, or what it is doing
  bool done = false;    ///< succeeded or stopped: no further status follows
  bool operator==(const EpisodeStatus&) const = default;
};

/// What is wrong with a sample, as "field.path: value: what was expected", or
/// nullopt for a sample a reader accepts. Readers drop (and log) every sample
/// for which this is not nullopt; writers may call it before publishing.
/// Checks: finite numbers, unit quaternions (|q| within 1e-3 of 1), stamps
/// with nanosec < 1e9; images: a known encoding, step >= width × bytes per
/// pixel, data of height × step bytes; camera info: the coefficient count of
/// a known distortion model; observations: non-empty unique vertex ids,
/// symmetric covariances with a non-negative diagonal; candidate sets and
/// episode status: one name per prior/belief entry, entries >= 0 summing to 1
/// within 1e-6; ee commands: step > 0.
std::optional<std::string> Validate(const Image& msg);
std::optional<std::string> Validate(const CameraInfo& msg);
std::optional<std::string> Validate(const PoseStamped& msg);
std::optional<std::string> Validate(const Observation& msg);
/// Also decodes `problem` (candidates.h UnpackProblem): undecodable bytes, a
/// problem proto/convert rejects, or names/prior that disagree with the
/// problem's candidates and belief are errors.
std::optional<std::string> Validate(const CandidateSet& msg);
std::optional<std::string> Validate(const EeCommand& msg);
std::optional<std::string> Validate(const EeState& msg);
std::optional<std::string> Validate(const EpisodeStatus& msg);

/// Bytes per pixel of an image encoding this layer reads (see Image), or 0
/// for any other.
int BytesPerPixel(const std::string& encoding);

}  // namespace gkplan::dds
