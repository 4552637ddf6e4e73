// SPDX-License-Identifier: Apache-2.0
// `gkplan-perception node`: the pipeline of docs/design.md §7 run incrementally
// on camera frames that arrive over DDS (docs/perception.md "node",
// docs/dds.md). NodeTracker is the frame-by-frame logic without transport;
// RunNode wires it to the camera, observation and candidate topics. Library
// gkplan_perception_node, so that gkplan_perception itself needs no DDS.
#pragma once

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "perception/pipeline.h"
#include "robot_bridge/dds/messages.h"

namespace gkplan::perception {

struct NodeOptions {
  /// The pipeline's settings; its X_WC is ignored (every frame brings its own
  /// camera pose) and its displacement is the goal's.
  PipelineOptions pipeline;
  Eigen::Vector3d grasp_W = Eigen::Vector3d::Zero();  ///< [m] grasp point in the world (base) frame
  /// Consecutive frames with the same marker ids, each marker within
  /// stable_position / stable_angle of its pose in the first of them, before
  /// a candidate set is published.
  int stable_frames = 3;
  double stable_position = 0.005;             ///< [m]
  double stable_angle = 2.0 * M_PI / 180.0;   ///< [rad]
  /// Standard deviations written into each observed marker's covariance
  /// (isotropic, so the same in every frame).
  double position_sigma = 0.005;             ///< [m]
  double angle_sigma = 2.0 * M_PI / 180.0;    ///< [rad]
};

/// One usable camera frame: decoded images, intrinsics, and the camera's pose
/// in the world (base) frame.
struct NodeFrame {
  dds::Time stamp;
  std::string frame_id = "base";  ///< the world frame's name, written into the outputs
  cv::Mat color;  ///< 8UC3 BGR
  cv::Mat depth;  ///< 16UC1 millimetres
  Intrinsics K;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
};

/// What one frame produced.
struct NodeOutput {
  /// Every marker seen in the frame (visible) and every marker seen before
  /// but not in it (visible = false, its last pose), sorted by marker id.
  dds::Observation observation;
  /// A candidate set to publish (rt/gkplan/candidates), when this frame made one due.
  std::optional<dds::CandidateSet> candidates;
  /// The problem `candidates` carries (poses in W), for logs and tests.
  std::optional<Problem> problem;
  /// Why no candidate set was published although one was due (e.g. no
  /// rectangle found); empty otherwise.
  std::vector<std::string> warnings;
  int stable_count = 0;  ///< consecutive frames the current marker set has held still
};

/// The node's state across frames. Publication rule for the candidate set
/// (docs/perception.md "node"):
/// - the first set goes out once `stable_frames` consecutive frames show the
///   same marker ids with every marker within the stable tolerance of its
///   pose in the first of them, and the pipeline proposes at least one
///   candidate;
/// - a new set goes out only when such a stable window shows a marker id the
///   published set does not have, and no marker of the published set has ever
///   been seen away (beyond the stable tolerance) from its published pose;
/// - once a published marker has been seen moved, the object is being
///   actuated: the set is frozen for good, and the observations alone carry
///   the motion. Markers that disappear never cause a new set.
class NodeTracker {
 public:
  /// @throws InvalidArgument for stable_frames < 1 or non-positive tolerances
  ///   or sigmas (naming the option).
  explicit NodeTracker(NodeOptions options);

  /// Runs the pipeline on `frame` and updates the state.
  /// @throws InvalidArgument for a frame the pipeline cannot use (images that
  ///   do not match each other or the intrinsics); the state is unchanged.
  NodeOutput Process(const NodeFrame& frame);

  /// seq of the last published candidate set; 0 = none yet.
  std::uint64_t candidate_seq() const { return seq_; }
  /// A published marker has been seen moved: no further candidate sets.
  bool frozen() const { return frozen_; }
  const NodeOptions& options() const { return options_; }

 private:
  bool Near(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) const;

  NodeOptions options_;
  MarkerTracker markers_{options_.pipeline.tracking};  ///< tag search regions across frames
  std::map<int, Eigen::Isometry3d> last_seen_;   ///< X_WM of every marker ever seen, its latest pose
  std::map<int, Eigen::Isometry3d> window_;      ///< the first frame of the current stable window
  int stable_count_ = 0;
  std::map<int, Eigen::Isometry3d> published_;   ///< the markers of the published set, at publication
  std::uint64_t seq_ = 0;
  bool frozen_ = false;
  bool warned_ = false;  ///< the "no candidates" warning was returned for this window
};

/// Decodes one colour/depth pair with its camera info into a NodeFrame.
/// @throws InvalidArgument naming the message and field: a colour image whose
///   encoding is not a colour one, a depth image whose is not a depth one,
///   stamps that differ, uncalibrated camera info, or images whose sizes do
///   not match each other or the camera info.
NodeFrame DecodeFrame(const dds::Image& color, const dds::Image& depth, const dds::CameraInfo& info,
                      const Eigen::Isometry3d& X_WC, const std::string& frame_id);

struct NodeRunOptions {
  std::uint32_t domain_id = 0;
  std::string config_file;  ///< Cyclone XML; empty: CYCLONEDDS_URI
  /// X_WC given on the command line; unset: the latest rt/gkplan/camera/pose.
  std::optional<Eigen::Isometry3d> camera_pose;
  std::string frame_id = "base";  ///< the world frame's name with a fixed camera_pose
  NodeOptions node;
};

/// Subscribes the camera topics, runs a NodeTracker on the newest colour/depth
/// pair with equal stamps (older frames are never queued: the readers keep
/// the last sample only), publishes an observation per processed frame and
/// candidate sets as NodeTracker decides (a pair whose stamp is not newer
/// than the last one processed is ignored: a repeated frame), until `stop` becomes true (checked
/// at least every 100 ms and between frames). Unusable frames are logged to
/// `log` and skipped. Writes "gkplan-perception: node ready ..." to `log`
/// once subscribed.
/// @throws DdsError or InvalidArgument when the participant, a reader or a
///   writer cannot be created.
void RunNode(const NodeRunOptions& options, const std::atomic<bool>& stop, std::ostream& log);

}  // namespace gkplan::perception
