// SPDX-License-Identifier: Apache-2.0
// The gkplan DDS topics — name, type and QoS of each in one place — and the
// typed Topic, Writer and Reader over them. Names follow ROS 2's mapping
// (`rt/` + the ROS topic name) and the types are the ones ROS 2 registers, so
// ROS 2 nodes on Cyclone DDS can read and write them.
//
//   dds::Participant participant({.domain_id = 7, .config_file = "loopback.xml"});
//   dds::Writer<dds::EeCommandTopic> commands(participant);
//   commands.Write({.header = {dds::Time::Now(), "base"}, .seq = 1, .force = {1, 0, 0}});
//   dds::Reader<dds::EeStateTopic> states(participant);
//   if (auto state = states.Take(std::chrono::seconds(2))) { ... }
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "robot_bridge/dds/messages.h"
#include "robot_bridge/dds/participant.h"

namespace gkplan::dds {

/// The three QoS profiles of gkplan's topics.
enum class Qos {
  /// best-effort, volatile, keep-last 1: a reader gets the newest sample and
  /// never stalls a writer (camera, observation).
  kSensor,
  /// reliable, volatile, keep-last kStreamDepth: every sample arrives, in
  /// order, unless a reader falls kStreamDepth samples behind (commands and
  /// states).
  kStream,
  /// reliable, transient-local, keep-last 1: a reader that joins late still
  /// gets the last sample (the candidate set).
  kLatched,
};

/// History depth of Qos::kStream on both sides [samples]: at one command per
/// second, four minutes of a reader that does not take.
inline constexpr int kStreamDepth = 256;

/// E.g. "reliable, transient-local, keep-last 1".
std::string DescribeQos(Qos qos);

// Each topic: its DDS name, the C++ message (messages.h), the DDS type name
// ROS 2 registers for it, and its QoS.

struct ColorImageTopic {
  using Message = Image;
  static constexpr const char* kName = "rt/gkplan/camera/color/image_raw";
  static constexpr const char* kTypeName = "sensor_msgs::msg::dds_::Image_";
  static constexpr Qos kQos = Qos::kSensor;
};
/// Depth registered to the colour image: 16UC1 in millimetres (0 = no
/// reading) or 32FC1 in metres.
struct DepthImageTopic {
  using Message = Image;
  static constexpr const char* kName = "rt/gkplan/camera/depth/image_raw";
  static constexpr const char* kTypeName = "sensor_msgs::msg::dds_::Image_";
  static constexpr Qos kQos = Qos::kSensor;
};
/// Intrinsics of the colour image (and the registered depth image).
struct CameraInfoTopic {
  using Message = CameraInfo;
  static constexpr const char* kName = "rt/gkplan/camera/color/camera_info";
  static constexpr const char* kTypeName = "sensor_msgs::msg::dds_::CameraInfo_";
  static constexpr Qos kQos = Qos::kSensor;
};
/// X_BC: the camera optical frame in the base frame (header.frame_id).
struct CameraPoseTopic {
  using Message = PoseStamped;
  static constexpr const char* kName = "rt/gkplan/camera/pose";
  static constexpr const char* kTypeName = "geometry_msgs::msg::dds_::PoseStamped_";
  static constexpr Qos kQos = Qos::kSensor;
};
struct ObservationTopic {
  using Message = Observation;
  static constexpr const char* kName = "rt/gkplan/observation";
  static constexpr const char* kTypeName = "gkplan_msgs::msg::dds_::Observation_";
  static constexpr Qos kQos = Qos::kSensor;
};
struct CandidatesTopic {
  using Message = CandidateSet;
  static constexpr const char* kName = "rt/gkplan/candidates";
  static constexpr const char* kTypeName = "gkplan_msgs::msg::dds_::CandidateSet_";
  static constexpr Qos kQos = Qos::kLatched;
};
struct EeCommandTopic {
  using Message = EeCommand;
  static constexpr const char* kName = "rt/gkplan/ee_command";
  static constexpr const char* kTypeName = "gkplan_msgs::msg::dds_::EeCommand_";
  static constexpr Qos kQos = Qos::kStream;
};
struct EeStateTopic {
  using Message = EeState;
  static constexpr const char* kName = "rt/gkplan/ee_state";
  static constexpr const char* kTypeName = "gkplan_msgs::msg::dds_::EeState_";
  static constexpr Qos kQos = Qos::kStream;
};
struct EpisodeStatusTopic {
  using Message = EpisodeStatus;
  static constexpr const char* kName = "rt/gkplan/episode/status";
  static constexpr const char* kTypeName = "gkplan_msgs::msg::dds_::EpisodeStatus_";
  static constexpr Qos kQos = Qos::kStream;
};

/// Calls `f(std::type_identity<T>{})` for every topic above, in that order.
template <class F>
void ForEachTopic(F&& f) {
  f(std::type_identity<ColorImageTopic>{});
  f(std::type_identity<DepthImageTopic>{});
  f(std::type_identity<CameraInfoTopic>{});
  f(std::type_identity<CameraPoseTopic>{});
  f(std::type_identity<ObservationTopic>{});
  f(std::type_identity<CandidatesTopic>{});
  f(std::type_identity<EeCommandTopic>{});
  f(std::type_identity<EeStateTopic>{});
  f(std::type_identity<EpisodeStatusTopic>{});
}

namespace internal {

/// An owned DDS entity handle, deleted (with its children) on destruction.
class Entity {
 public:
  Entity() = default;
  explicit Entity(std::int32_t handle) : handle_(handle) {}
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  ~Entity();
  std::int32_t get() const { return handle_; }

 private:
  std::int32_t handle_ = 0;
};

}  // namespace internal

/// The DDS topic T::kName of type T::Message in a participant, with T's QoS.
template <class T>
class Topic {
 public:
  /// @throws DdsError from dds_create_topic, e.g. when the participant
  ///   already has a topic of that name with another type.
  explicit Topic(const Participant& participant);

  const char* name() const { return T::kName; }
  /// The type name as registered with DDS (e.g.
  /// "sensor_msgs::msg::dds_::Image_").
  std::string type_name() const;
  const Participant& participant() const { return participant_; }
  std::int32_t handle() const { return topic_.get(); }

 private:
  Participant participant_;
  internal::Entity topic_;
};

/// Publishes T::Message samples. Samples go out as given: call Validate
/// (messages.h) first to catch a bad sample before its readers drop it.
template <class T>
class Writer {
 public:
  using Message = typename T::Message;
  /// @throws DdsError from the topic or dds_create_writer.
  explicit Writer(const Participant& participant);

  /// @throws DdsError from dds_write (a deleted participant, or a reliable
  ///   write that timed out).
  void Write(const Message& msg);
  /// Waits until at least `count` readers match, at most `timeout`.
  /// @returns whether they did.
  bool WaitForReaders(int count, std::chrono::nanoseconds timeout);
  /// Readers matched right now.
  int matched_readers() const;
  const Topic<T>& topic() const { return topic_; }

 private:
  Topic<T> topic_;
  internal::Entity writer_;
  internal::Entity waitset_;
};

/// Takes T::Message samples. A sample that fails Validate (messages.h) is
/// dropped with a warning on the `gkplan-dds` spdlog logger (stderr) and
/// counted in dropped(); samples Cyclone cannot deserialize (truncated or
/// malformed CDR) never reach the reader. Take from one thread at a time.
template <class T>
class Reader {
 public:
  using Message = typename T::Message;
  /// @throws DdsError from the topic, dds_create_reader or the wait set.
  explicit Reader(const Participant& participant);

  /// The oldest valid sample not yet taken, waiting up to `timeout` for one
  /// (0: do not wait). nullopt when none came.
  /// @throws DdsError from dds_take or dds_waitset_wait.
  std::optional<Message> Take(std::chrono::nanoseconds timeout = std::chrono::nanoseconds(0));
  /// Waits until at least `count` writers match, at most `timeout`.
  /// @returns whether they did.
  bool WaitForWriters(int count, std::chrono::nanoseconds timeout);
  /// Writers matched right now.
  int matched_writers() const;
  /// Samples dropped by validation so far.
  std::uint64_t dropped() const { return dropped_; }
  const Topic<T>& topic() const { return topic_; }

 private:
  Topic<T> topic_;
  internal::Entity reader_;
  internal::Entity data_waitset_;
  internal::Entity match_waitset_;
  std::uint64_t dropped_ = 0;
};

// Instantiated once, in topics.cc, for every topic.
extern template class Topic<ColorImageTopic>;
extern template class Writer<ColorImageTopic>;
extern template class Reader<ColorImageTopic>;
extern template class Topic<DepthImageTopic>;
extern template class Writer<DepthImageTopic>;
extern template class Reader<DepthImageTopic>;
extern template class Topic<CameraInfoTopic>;
extern template class Writer<CameraInfoTopic>;
extern template class Reader<CameraInfoTopic>;
extern template class Topic<CameraPoseTopic>;
extern template class Writer<CameraPoseTopic>;
extern template class Reader<CameraPoseTopic>;
extern template class Topic<ObservationTopic>;
extern template class Writer<ObservationTopic>;
extern template class Reader<ObservationTopic>;
extern template class Topic<CandidatesTopic>;
extern template class Writer<CandidatesTopic>;
extern template class Reader<CandidatesTopic>;
extern template class Topic<EeCommandTopic>;
extern template class Writer<EeCommandTopic>;
extern template class Reader<EeCommandTopic>;
extern template class Topic<EeStateTopic>;
extern template class Writer<EeStateTopic>;
extern template class Reader<EeStateTopic>;
extern template class Topic<EpisodeStatusTopic>;
extern template class Writer<EpisodeStatusTopic>;
extern template class Reader<EpisodeStatusTopic>;

}  // namespace gkplan::dds
