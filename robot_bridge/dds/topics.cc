// SPDX-License-Identifier: Apache-2.0
// Topic, Writer and Reader over the idlc-generated C types, and the
// conversions between those C types and the C++ messages of messages.h.
//
// Writing borrows: the C sample points into the C++ message (strings,
// sequences with _release = false), dds_write serializes it at once, and
// nothing is allocated or freed. Reading loans: dds_take lends Cyclone's
// deserialized sample, it is copied into the C++ message and the loan goes
// back (dds_return_loan) before Take returns, on every path.
#include "robot_bridge/dds/topics.h"

#include <limits>
#include <utility>

#include "builtin_interfaces.h"
#include "core/gkgraph/types.h"
#include "geometry_msgs.h"
#include "gkplan_msgs.h"
#include "robot_bridge/dds/internal.h"
#include "sensor_msgs.h"
#include "std_msgs.h"

namespace gkplan::dds {

using internal::Check;

namespace {

// ------------------------------------------------------------ field helpers

char* CStr(const std::string& s) { return const_cast<char*>(s.c_str()); }
std::string FromCStr(const char* s) { return s == nullptr ? std::string() : std::string(s); }

std::uint32_t SequenceLength(std::size_t size, const char* field) {
  if (size > std::numeric_limits<std::uint32_t>::max()) {
    throw InvalidArgument(fmt::format("{}: {} elements: at most 2^32 - 1 expected", field, size));
  }
  return static_cast<std::uint32_t>(size);
}

/// A borrowed C sequence over `v` (Seq: any idlc dds_sequence_*).
template <class Seq, class Elem>
Seq Borrow(Elem* data, std::size_t size, const char* field) {
  Seq seq{};
  seq._maximum = seq._length = SequenceLength(size, field);
  seq._buffer = data;
  seq._release = false;
  return seq;
}

dds_sequence_octet BorrowBytes(const void* data, std::size_t size, const char* field) {
  return Borrow<dds_sequence_octet>(static_cast<std::uint8_t*>(const_cast<void*>(data)), size, field);
}
dds_sequence_double BorrowDoubles(const std::vector<double>& v, const char* field) {
  return Borrow<dds_sequence_double>(const_cast<double*>(v.data()), v.size(), field);
}

/// Keeps the char* array of a borrowed string sequence alive.
struct StringSequence {
  StringSequence(const std::vector<std::string>& strings, const char* field) {
    pointers.reserve(strings.size());
    for (const std::string& s : strings) pointers.push_back(CStr(s));
    seq = Borrow<dds_sequence_string>(pointers.data(), pointers.size(), field);
  }
  std::vector<char*> pointers;
  dds_sequence_string seq;
};

std::vector<std::string> FromStrings(const dds_sequence_string& seq) {
  std::vector<std::string> out;
  out.reserve(seq._length);
  for (std::uint32_t i = 0; i < seq._length; ++i) out.push_back(FromCStr(seq._buffer[i]));
  return out;
}
std::vector<double> FromDoubles(const dds_sequence_double& seq) {
  return std::vector<double>(seq._buffer, seq._buffer + seq._length);
}

std_msgs_msg_dds__Header_ ToC(const Header& h) {
  return {{h.stamp.sec, h.stamp.nanosec}, CStr(h.frame_id)};
}
Header FromC(const std_msgs_msg_dds__Header_& h) {
  return {{h.stamp.sec, h.stamp.nanosec}, FromCStr(h.frame_id)};
}
geometry_msgs_msg_dds__Pose_ ToC(const Pose& p) {
  return {{p.position.x(), p.position.y(), p.position.z()},
          {p.orientation.x(), p.orientation.y(), p.orientation.z(), p.orientation.w()}};
}
Pose FromC(const geometry_msgs_msg_dds__Pose_& p) {
  Pose pose;
  pose.position = {p.position.x, p.position.y, p.position.z};
  pose.orientation = Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  return pose;
}
geometry_msgs_msg_dds__Vector3_ ToC(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d FromC(const geometry_msgs_msg_dds__Vector3_& v) { return {v.x, v.y, v.z}; }

void WriteC(dds_entity_t writer, const void* sample, const char* topic) {
  Check(dds_write(writer, sample), fmt::format("dds_write({})", topic));
}

// ------------------------------------------------------------------ codecs
// Codec<Message>: the C type and its descriptor, Write (C++ -> C -> DDS) and
// Read (C -> C++; an error for what the C++ type cannot hold).

template <class M>
struct Codec;

template <>
struct Codec<Image> {
  using CType = sensor_msgs_msg_dds__Image_;
  static const dds_topic_descriptor_t* descriptor() { return &sensor_msgs_msg_dds__Image__desc; }
  static void Write(dds_entity_t writer, const Image& m, const char* topic) {
    const CType c{ToC(m.header), m.height, m.width, CStr(m.encoding), m.is_bigendian, m.step,
                  BorrowBytes(m.data.data(), m.data.size(), "data")};
    WriteC(writer, &c, topic);
  }
  static std::optional<std::string> Read(const CType& c, Image* m) {
    m->header = FromC(c.header);
    m->height = c.height;
    m->width = c.width;
    m->encoding = FromCStr(c.encoding);
    m->is_bigendian = c.is_bigendian;
    m->step = c.step;
    m->data.assign(c.data._buffer, c.data._buffer + c.data._length);
    return std::nullopt;
  }
};

template <>
struct Codec<CameraInfo> {
  using CType = sensor_msgs_msg_dds__CameraInfo_;
  static const dds_topic_descriptor_t* descriptor() { return &sensor_msgs_msg_dds__CameraInfo__desc; }
  static void Write(dds_entity_t writer, const CameraInfo& m, const char* topic) {
    CType c{};
    c.header = ToC(m.header);
    c.height = m.height;
    c.width = m.width;
    c.distortion_model = CStr(m.distortion_model);
    c.d = BorrowDoubles(m.d, "d");
    std::copy(m.k.begin(), m.k.end(), c.k);
    std::copy(m.r.begin(), m.r.end(), c.r);
    std::copy(m.p.begin(), m.p.end(), c.p);
    c.binning_x = m.binning_x;
    c.binning_y = m.binning_y;
    c.roi = {m.roi.x_offset, m.roi.y_offset, m.roi.height, m.roi.width, m.roi.do_rectify};
    WriteC(writer, &c, topic);
  }
  static std::optional<std::string> Read(const CType& c, CameraInfo* m) {
    m->header = FromC(c.header);
    m->height = c.height;
    m->width = c.width;
    m->distortion_model = FromCStr(c.distortion_model);
    m->d = FromDoubles(c.d);
    std::copy(std::begin(c.k), std::end(c.k), m->k.begin());
    std::copy(std::begin(c.r), std::end(c.r), m->r.begin());
    std::copy(std::begin(c.p), std::end(c.p), m->p.begin());
    m->binning_x = c.binning_x;
    m->binning_y = c.binning_y;
    m->roi = {c.roi.x_offset, c.roi.y_offset, c.roi.height, c.roi.width, c.roi.do_rectify};
    return std::nullopt;
  }
};

template <>
struct Codec<PoseStamped> {
  using CType = geometry_msgs_msg_dds__PoseStamped_;
  static const dds_topic_descriptor_t* descriptor() { return &geometry_msgs_msg_dds__PoseStamped__desc; }
  static void Write(dds_entity_t writer, const PoseStamped& m, const char* topic) {
    const CType c{ToC(m.header), ToC(m.pose)};
    WriteC(writer, &c, topic);
  }
  static std::optional<std::string> Read(const CType& c, PoseStamped* m) {
    m->header = FromC(c.header);
    m->pose = FromC(c.pose);
    return std::nullopt;
  }
};

template <>
struct Codec<Observation> {
  using CType = gkplan_msgs_msg_dds__Observation_;
  using CMarker = gkplan_msgs_msg_dds__MarkerObservation_;
  static const dds_topic_descriptor_t* descriptor() { return &gkplan_msgs_msg_dds__Observation__desc; }
  static void Write(dds_entity_t writer, const Observation& m, const char* topic) {
    std::vector<CMarker> markers(m.markers.size());
    for (std::size_t i = 0; i < m.markers.size(); ++i) {
      const MarkerObservation& in = m.markers[i];
      CMarker& out = markers[i];
      out.vertex_id = CStr(in.vertex_id);
      out.marker_id = in.marker_id;
      out.pose.pose = ToC(in.pose);
      for (int r = 0; r < 6; ++r) {
        for (int col = 0; col < 6; ++col) out.pose.covariance[6 * r + col] = in.covariance(r, col);
      }
      out.visible = in.visible;
    }
    const CType c{ToC(m.header), Borrow<dds_sequence_gkplan_msgs_msg_dds__MarkerObservation_>(
                                     markers.data(), markers.size(), "markers")};
    WriteC(writer, &c, topic);
  }
  static std::optional<std::string> Read(const CType& c, Observation* m) {
    m->header = FromC(c.header);
    m->markers.resize(c.markers._length);
    for (std::uint32_t i = 0; i < c.markers._length; ++i) {
      const CMarker& in = c.markers._buffer[i];
      MarkerObservation& out = m->markers[i];
      out.vertex_id = FromCStr(in.vertex_id);
      out.marker_id = in.marker_id;
      out.pose = FromC(in.pose.pose);
      for (int r = 0; r < 6; ++r) {
        for (int col = 0; col < 6; ++col) out.covariance(r, col) = in.pose.covariance[6 * r + col];
      }
      out.visible = in.visible;
    }
    return std::nullopt;
  }
};

template <>
struct Codec<CandidateSet> {
  using CType = gkplan_msgs_msg_dds__CandidateSet_;
  static const dds_topic_descriptor_t* descriptor() { return &gkplan_msgs_msg_dds__CandidateSet__desc; }
  static void Write(dds_entity_t writer, const CandidateSet& m, const char* topic) {
    const StringSequence names(m.candidate_names, "candidate_names");
    const CType c{ToC(m.header), m.seq, names.seq, BorrowDoubles(m.prior, "prior"),
                  BorrowBytes(m.problem.data(), m.problem.size(), "problem")};
    WriteC(writer, &c, topic);
  }
  static std::optional<std::string> Read(const CType& c, CandidateSet* m) {
    m->header = FromC(c.header);
    m->seq = c.seq;
    m->candidate_names = FromStrings(c.candidate_names);
    m->prior = FromDoubles(c.prior);
    m->problem.assign(reinterpret_cast<const char*>(c.problem._buffer), c.problem._length);
    return std::nullopt;
  }
};

template <>
struct Codec<EeCommand> {
  using CType = gkplan_msgs_msg_dds__EeCommand_;
  static const dds_topic_descriptor_t* descriptor() { return &gkplan_msgs_msg_dds__EeCommand__desc; }
  static void Write(dds_entity_t writer, const EeCommand& m, const char* topic) {
    const CType c{ToC(m.header), m.seq, ToC(m.force), m.step};
    WriteC(writer, &c, topic);
  }
  static std::optional<std::string> Read(const CType& c, EeCommand* m) {
    m->header = FromC(c.header);
    m->seq = c.seq;
    m->force = FromC(c.force);
    m->step = c.step;
    return std::nullopt;
  }
};

template <>
struct Codec<EeState> {
  using CType = gkplan_msgs_msg_dds__EeState_;
  static const dds_topic_descriptor_t* descriptor() { return &gkplan_msgs_msg_dds__EeState__desc; }
  static void Write(dds_entity_t writer, const EeState& m, const char* topic) {
    const CType c{ToC(m.header), m.command_seq, ToC(m.hand_pose), m.grasped, m.settled};
    WriteC(writer, &c, topic);
  }
  static std::optional<std::string> Read(const CType& c, EeState* m) {
    m->header = FromC(c.header);
    m->command_seq = c.command_seq;
    m->hand_pose = FromC(c.hand_pose);
    m->grasped = c.grasped;
    m->settled = c.settled;
    return std::nullopt;
  }
};

template <>
struct Codec<EpisodeStatus> {
  using CType = gkplan_msgs_msg_dds__EpisodeStatus_;
  static const dds_topic_descriptor_t* descriptor() { return &gkplan_msgs_msg_dds__EpisodeStatus__desc; }
  static void Write(dds_entity_t writer, const EpisodeStatus& m, const char* topic) {
    const StringSequence names(m.candidate_names, "candidate_names");
    const CType c{ToC(m.header),
                  static_cast<std::uint8_t>(m.state),
                  m.step,
                  m.replans,
                  names.seq,
                  BorrowDoubles(m.belief, "belief"),
                  m.last_action,
                  ToC(m.last_force),
                  CStr(m.message),
                  m.done};
    WriteC(writer, &c, topic);
  }
  static std::optional<std::string> Read(const CType& c, EpisodeStatus* m) {
    if (c.state > gkplan_msgs_msg_dds__EPISODE_STOPPED) {
      return fmt::format("state: {}: expected 0..{} (EPISODE_PLANNING..EPISODE_STOPPED)", c.state,
                         gkplan_msgs_msg_dds__EPISODE_STOPPED);
    }
    m->header = FromC(c.header);
    m->state = static_cast<EpisodeState>(c.state);
    m->step = c.step;
    m->replans = c.replans;
    m->candidate_names = FromStrings(c.candidate_names);
    m->belief = FromDoubles(c.belief);
    m->last_action = c.last_action;
    m->last_force = FromC(c.last_force);
    m->message = FromCStr(c.message);
    m->done = c.done;
    return std::nullopt;
  }
};

static_assert(static_cast<int>(EpisodeState::kPlanning) == gkplan_msgs_msg_dds__EPISODE_PLANNING);
static_assert(static_cast<int>(EpisodeState::kExecuting) == gkplan_msgs_msg_dds__EPISODE_EXECUTING);
static_assert(static_cast<int>(EpisodeState::kReplanning) == gkplan_msgs_msg_dds__EPISODE_REPLANNING);
static_assert(static_cast<int>(EpisodeState::kSucceeded) == gkplan_msgs_msg_dds__EPISODE_SUCCEEDED);
static_assert(static_cast<int>(EpisodeState::kStopped) == gkplan_msgs_msg_dds__EPISODE_STOPPED);

// --------------------------------------------------------------------- QoS

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

QosPtr MakeQos(Qos profile) {
  QosPtr qos(dds_create_qos());
  if (!qos) throw DdsError("dds_create_qos", DDS_RETCODE_OUT_OF_RESOURCES);
  switch (profile) {
    case Qos::kSensor:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      break;
    case Qos::kStream:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kStreamDepth);
      break;
    case Qos::kLatched:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      break;
  }
  return qos;
}

dds_duration_t ToDuration(std::chrono::nanoseconds timeout) {
  return timeout.count() <= 0 ? 0 : static_cast<dds_duration_t>(timeout.count());
}

/// Waits on `waitset` until `matched()` reaches `count` or `timeout` passes.
template <class Matched>
bool WaitForMatches(dds_entity_t waitset, int count, std::chrono::nanoseconds timeout,
                    const Matched& matched, const char* topic) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (matched() >= count) return true;
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds(0)) return false;
    Check(dds_waitset_wait(waitset, nullptr, 0, ToDuration(left)),
          fmt::format("dds_waitset_wait({})", topic));
  }
}

/// Gives a loan from dds_take back on every path.
class Loan {
 public:
  Loan(dds_entity_t reader, void** samples, int count) : reader_(reader), samples_(samples), count_(count) {}
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;
  ~Loan() {
    const dds_return_t rc = dds_return_loan(reader_, samples_, count_);
    if (rc < 0) internal::Log().error("dds_return_loan: {}", dds_strretcode(rc));
  }

 private:
  dds_entity_t reader_;
  void** samples_;
  int count_;
};

}  // namespace

std::string DescribeQos(Qos qos) {
  switch (qos) {
    case Qos::kSensor:
      return "best-effort, volatile, keep-last 1";
    case Qos::kStream:
      return fmt::format("reliable, volatile, keep-last {}", kStreamDepth);
    case Qos::kLatched:
      return "reliable, transient-local, keep-last 1";
  }
  return "unknown";
}

namespace internal {

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    Entity old(std::move(*this));
    handle_ = std::exchange(other.handle_, 0);
  }
  return *this;
}

Entity::~Entity() {
  if (handle_ <= 0) return;
  const dds_return_t rc = dds_delete(handle_);
  // The participant already went (and took its children along) at exit.
  if (rc < 0 && rc != DDS_RETCODE_BAD_PARAMETER && rc != DDS_RETCODE_ALREADY_DELETED) {
    Log().warn("dds_delete: {}", dds_strretcode(rc));
  }
}

}  // namespace internal

// ------------------------------------------------------------------- Topic

template <class T>
Topic<T>::Topic(const Participant& participant) : participant_(participant) {
  const QosPtr qos = MakeQos(T::kQos);
  topic_ = internal::Entity(Check(dds_create_topic(participant_.state()->participant,
                                                   Codec<typename T::Message>::descriptor(), T::kName,
                                                   qos.get(), nullptr),
                                  fmt::format("dds_create_topic({})", T::kName)));
}

template <class T>
std::string Topic<T>::type_name() const {
  char name[256] = {};
  Check(dds_get_type_name(topic_.get(), name, sizeof(name)),
        fmt::format("dds_get_type_name({})", T::kName));
  return name;
}

// ------------------------------------------------------------------ Writer

template <class T>
Writer<T>::Writer(const Participant& participant) : topic_(participant) {
  const QosPtr qos = MakeQos(T::kQos);
  const dds_entity_t pp = participant.state()->participant;
  writer_ = internal::Entity(Check(dds_create_writer(pp, topic_.handle(), qos.get(), nullptr),
                                   fmt::format("dds_create_writer({})", T::kName)));
  Check(dds_set_status_mask(writer_.get(), DDS_PUBLICATION_MATCHED_STATUS),
        fmt::format("dds_set_status_mask({})", T::kName));
  waitset_ = internal::Entity(Check(dds_create_waitset(pp), fmt::format("dds_create_waitset({})", T::kName)));
  Check(dds_waitset_attach(waitset_.get(), writer_.get(), writer_.get()),
        fmt::format("dds_waitset_attach({})", T::kName));
}

template <class T>
void Writer<T>::Write(const Message& msg) {
  Codec<Message>::Write(writer_.get(), msg, T::kName);
}

template <class T>
int Writer<T>::matched_readers() const {
  dds_publication_matched_status_t status{};
  Check(dds_get_publication_matched_status(writer_.get(), &status),
        fmt::format("dds_get_publication_matched_status({})", T::kName));
  return static_cast<int>(status.current_count);
}

template <class T>
bool Writer<T>::WaitForReaders(int count, std::chrono::nanoseconds timeout) {
  return WaitForMatches(waitset_.get(), count, timeout, [this] { return matched_readers(); }, T::kName);
}

// ------------------------------------------------------------------ Reader

template <class T>
Reader<T>::Reader(const Participant& participant) : topic_(participant) {
  const QosPtr qos = MakeQos(T::kQos);
  const dds_entity_t pp = participant.state()->participant;
  reader_ = internal::Entity(Check(dds_create_reader(pp, topic_.handle(), qos.get(), nullptr),
                                   fmt::format("dds_create_reader({})", T::kName)));
  Check(dds_set_status_mask(reader_.get(), DDS_SUBSCRIPTION_MATCHED_STATUS),
        fmt::format("dds_set_status_mask({})", T::kName));
  // The read condition is the reader's child: it goes with the reader.
  const dds_entity_t condition = Check(dds_create_readcondition(reader_.get(), DDS_ANY_STATE),
                                       fmt::format("dds_create_readcondition({})", T::kName));
  data_waitset_ = internal::Entity(Check(dds_create_waitset(pp), fmt::format("dds_create_waitset({})", T::kName)));
  Check(dds_waitset_attach(data_waitset_.get(), condition, condition),
        fmt::format("dds_waitset_attach({})", T::kName));
  match_waitset_ = internal::Entity(Check(dds_create_waitset(pp), fmt::format("dds_create_waitset({})", T::kName)));
  Check(dds_waitset_attach(match_waitset_.get(), reader_.get(), reader_.get()),
        fmt::format("dds_waitset_attach({})", T::kName));
}

template <class T>
std::optional<typename T::Message> Reader<T>::Take(std::chrono::nanoseconds timeout) {
  using C = Codec<Message>;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    for (;;) {
      void* samples[1] = {nullptr};
      dds_sample_info_t info{};
      const int n = Check(dds_take(reader_.get(), samples, &info, 1, 1), fmt::format("dds_take({})", T::kName));
      if (n == 0) break;
      const Loan loan(reader_.get(), samples, n);
      if (!info.valid_data) continue;  // a dispose or unregister notice
      Message msg;
      std::optional<std::string> error = C::Read(*static_cast<const typename C::CType*>(samples[0]), &msg);
      if (!error) error = Validate(msg);
      if (error) {
        ++dropped_;
        internal::Log().warn("{}: dropped a sample: {}", T::kName, *error);
        continue;
      }
      return msg;
    }
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds(0)) return std::nullopt;
    Check(dds_waitset_wait(data_waitset_.get(), nullptr, 0, ToDuration(left)),
          fmt::format("dds_waitset_wait({})", T::kName));
  }
}

template <class T>
int Reader<T>::matched_writers() const {
  dds_subscription_matched_status_t status{};
  Check(dds_get_subscription_matched_status(reader_.get(), &status),
        fmt::format("dds_get_subscription_matched_status({})", T::kName));
  return static_cast<int>(status.current_count);
}

template <class T>
bool Reader<T>::WaitForWriters(int count, std::chrono::nanoseconds timeout) {
  return WaitForMatches(match_waitset_.get(), count, timeout, [this] { return matched_writers(); }, T::kName);
}

template class Topic<ColorImageTopic>;
template class Writer<ColorImageTopic>;
template class Reader<ColorImageTopic>;
template class Topic<DepthImageTopic>;
template class Writer<DepthImageTopic>;
template class Reader<DepthImageTopic>;
template class Topic<CameraInfoTopic>;
template class Writer<CameraInfoTopic>;
template class Reader<CameraInfoTopic>;
template class Topic<CameraPoseTopic>;
template class Writer<CameraPoseTopic>;
template class Reader<CameraPoseTopic>;
template class Topic<ObservationTopic>;
template class Writer<ObservationTopic>;
template class Reader<ObservationTopic>;
template class Topic<CandidatesTopic>;
template class Writer<CandidatesTopic>;
template class Reader<CandidatesTopic>;
template class Topic<EeCommandTopic>;
template class Writer<EeCommandTopic>;
template class Reader<EeCommandTopic>;
template class Topic<EeStateTopic>;
template class Writer<EeStateTopic>;
template class Reader<EeStateTopic>;
template class Topic<EpisodeStatusTopic>;
template class Writer<EpisodeStatusTopic>;
template class Reader<EpisodeStatusTopic>;

}  // namespace gkplan::dds
