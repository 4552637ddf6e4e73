// SPDX-License-Identifier: Apache-2.0
// The gkplan-simworld node: SimWorld (world.h) on DDS (robot_bridge/dds).
// It publishes the synthetic camera's RGB-D frames, the camera's pose and
// intrinsics, executes rt/gkplan/ee_command in sequence order and answers each
// with rt/gkplan/ee_state followed at once by a frame of the new state. The
// truth never goes on the wire; it goes to the truth log when one is asked
// for (docs/simworld.md).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "core/scenarios/world.h"
#include "robot_bridge/dds/topics.h"
#include "robot_bridge/simworld/world.h"

namespace gkplan::simworld {

/// frame_id of the base (world) frame W on every topic.
inline constexpr const char* kBaseFrame = "base";
/// frame_id of the camera optical frame C (images and camera info).
inline constexpr const char* kCameraFrame = "camera_optical";
/// Default publishing rate cap [Hz]: a 640 × 480 frame costs about 45 ms to
/// render on one core of the 2-core reference machine (docs/benchmarks.md,
/// BM_RenderFrame) plus ~1.5 MB to serialize, so 5 Hz keeps the node under a
/// third of a core. The world's camera.frameRate applies when lower.
inline constexpr double kDefaultMaxRate = 5.0;

/// Where the world comes from and how it is served (the command-line flags).
struct NodeOptions {
  std::string world_file;  ///< a gkplan.v1.World JSON file; or
  std::string scenario;    ///< a bundled scenario's world, drawn by `seed`
  std::uint64_t seed = 0;
  std::uint32_t domain_id = 0;
  std::string dds_config;      ///< Cyclone XML; empty: CYCLONEDDS_URI
  std::optional<double> rate;  ///< [Hz] frames; unset: min(camera.frameRate, kDefaultMaxRate)
  std::string truth_log;       ///< JSON lines of the true state; empty: none
  bool no_noise = false;       ///< a perfect sensor (camera.noise disabled)
};

/// The world of `options`: the world file through proto/convert (JSON and
/// field-path errors prefixed with the file name) or the bundled scenario's
/// world for the seed; --no-noise applied.
/// @throws InvalidArgument e.g. `bad.json: world.markers[2].vertex: "tag9" is
///   not a vertex`, `bad.json: cannot read (No such file or directory)`, or
///   `--scenario: unknown scenario 'x' (known: drawer, ...)`, or when neither
///   or both of world_file and scenario are given.
WorldSpec LoadWorld(const NodeOptions& options);

/// [Hz] the node publishes frames at for `options` and `world`.
/// @throws InvalidArgument `--rate: <value>: expected a finite rate > 0 Hz`.
double PublishRate(const NodeOptions& options, const WorldSpec& world);

/// One line of the truth log: protobuf JSON (no newline) of an object with
/// `time` (physics time [s]), `seq` (the command answered), `stamp` (`sec`,
/// `nanosec` of the ee_state answering it) and `vertices` (each vertex's `id`
/// and true pose X_WV: `position` [m], `orientation` quaternion w, x, y, z).
std::string TruthLogLine(double time, std::uint64_t seq, const dds::Time& stamp,
                         const std::vector<std::string>& vertex_ids, const State& x);

/// The running node: a participant in the options' domain, the camera and
/// ee_state writers and the ee_command reader. Single-threaded: Run() renders,
/// executes and publishes in one loop, so every sample it publishes is stamped
/// from one strictly increasing clock.
class SimNode {
 public:
  /// @throws InvalidArgument for the world (as SimWorld), the rate, the
  ///   participant options, or a truth log that cannot be opened
  ///   (`--truth-log: <path>: cannot open for writing`).
  /// @throws dds::DdsError when a DDS entity cannot be created.
  SimNode(const WorldSpec& world, const NodeOptions& options);
  ~SimNode();
  SimNode(const SimNode&) = delete;
  SimNode& operator=(const SimNode&) = delete;

  /// Serves until `stop` becomes true (checked at least every 100 ms):
  /// the start state (command_seq 0) and a frame at once, then frames every
  /// 1 / rate() s and each new command executed and answered. Until the first
  /// command is answered, every periodic frame is preceded by the start state
  /// again (command_seq 0), for readers that join late.
  void Run(const std::atomic<bool>& stop);

  /// Executes `command` if its seq is newer than the last one answered and it
  /// is finite; then appends the truth log, publishes ee_state and one frame.
  /// @returns whether it was executed.
  bool Handle(const dds::EeCommand& command);
  /// Renders the current true state and publishes colour, depth, camera info
  /// and camera pose with one stamp.
  void PublishFrame();

  double rate() const { return rate_; }
  std::uint32_t domain_id() const { return participant_.domain_id(); }
  std::uint64_t last_seq() const { return last_seq_; }
  std::uint64_t frames() const { return frames_; }

 private:
  dds::Time NextStamp();
  /// Publishes ee_state for last_seq_ (and, with `log_truth`, a truth log line).
  void PublishState(bool log_truth);
  void LogTruth();

  SimWorld world_;
  std::vector<std::string> vertex_ids_;
  double rate_;
  dds::Participant participant_;
  dds::Writer<dds::ColorImageTopic> color_;
  dds::Writer<dds::DepthImageTopic> depth_;
  dds::Writer<dds::CameraInfoTopic> info_;
  dds::Writer<dds::CameraPoseTopic> pose_;
  dds::Writer<dds::EeStateTopic> state_;
  dds::Reader<dds::EeCommandTopic> commands_;
  std::unique_ptr<std::ofstream> truth_log_;
  std::int64_t last_stamp_ns_ = 0;
  dds::Time last_state_stamp_;
  std::uint64_t last_seq_ = 0;
  std::uint64_t frames_ = 0;
};

}  // namespace gkplan::simworld
