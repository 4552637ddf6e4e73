// SPDX-License-Identifier: Apache-2.0
// `gkplan topics list` and `gkplan topics echo TOPIC`: the gkplan DDS topics
// from the command line, each sample one line of JSON (protobuf's JSON
// printer over a google.protobuf.Struct).
#include "client/topics.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/type_resolver_util.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>

#include "client/cli.h"
#include "core/util/format.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/topics.h"

namespace gkplan::client {
namespace {

namespace pb = google::protobuf;

struct EchoOptions {
  std::string topic;
  std::uint64_t count = 0;
  double timeout_s = 0.0;
  std::uint32_t domain = dds::DefaultDomainId();
  std::string config_file;
};

// ------------------------------------------------------- samples as Structs

pb::Value Number(double x) {
  pb::Value v;
  v.set_number_value(x);
  return v;
}
pb::Value Text(const std::string& s) {
  pb::Value v;
  v.set_string_value(s);
  return v;
}
pb::Value Flag(bool b) {
  pb::Value v;
  v.set_bool_value(b);
  return v;
}
pb::Value Object(pb::Struct s) {
  pb::Value v;
  *v.mutable_struct_value() = std::move(s);
  return v;
}
template <class Range>
pb::Value Numbers(const Range& xs) {
  pb::Value v;
  for (const auto x : xs) v.mutable_list_value()->add_values()->set_number_value(static_cast<double>(x));
  return v;
}
pb::Value Texts(const std::vector<std::string>& xs) {
  pb::Value v;
  for (const std::string& x : xs) v.mutable_list_value()->add_values()->set_string_value(x);
  return v;
}

/// A Struct under construction: `Put(s, "a", Number(1))`.
void Put(pb::Struct& s, const char* key, pb::Value value) { (*s.mutable_fields())[key] = std::move(value); }

pb::Value Stamp(const dds::Time& t) {
  pb::Struct s;
  Put(s, "sec", Number(t.sec));
  Put(s, "nanosec", Number(t.nanosec));
  return Object(std::move(s));
}
void PutHeader(pb::Struct& s, const dds::Header& h) {
  Put(s, "stamp", Stamp(h.stamp));
  Put(s, "frame_id", Text(h.frame_id));
}
pb::Value Vector(const Eigen::Vector3d& v) {
  pb::Struct s;
  Put(s, "x", Number(v.x()));
  Put(s, "y", Number(v.y()));
  Put(s, "z", Number(v.z()));
  return Object(std::move(s));
}
pb::Value PoseValue(const dds::Pose& p) {
  pb::Struct q;
  Put(q, "x", Number(p.orientation.x()));
  Put(q, "y", Number(p.orientation.y()));
  Put(q, "z", Number(p.orientation.z()));
  Put(q, "w", Number(p.orientation.w()));
  pb::Struct s;
  Put(s, "position", Vector(p.position));
  Put(s, "orientation", Object(std::move(q)));
  return Object(std::move(s));
}

pb::Struct ToStruct(const dds::Image& m) {
  pb::Struct s;
  PutHeader(s, m.header);
  Put(s, "width", Number(m.width));
  Put(s, "height", Number(m.height));
  Put(s, "encoding", Text(m.encoding));
  Put(s, "step", Number(m.step));
  Put(s, "bytes", Number(static_cast<double>(m.data.size())));
  return s;
}
pb::Struct ToStruct(const dds::CameraInfo& m) {
  pb::Struct s;
  PutHeader(s, m.header);
  Put(s, "width", Number(m.width));
  Put(s, "height", Number(m.height));
  Put(s, "distortion_model", Text(m.distortion_model));
  Put(s, "d", Numbers(m.d));
  Put(s, "k", Numbers(m.k));
  Put(s, "r", Numbers(m.r));
  Put(s, "p", Numbers(m.p));
  return s;
}
pb::Struct ToStruct(const dds::PoseStamped& m) {
  pb::Struct s;
  PutHeader(s, m.header);
  Put(s, "pose", PoseValue(m.pose));
  return s;
}
pb::Struct ToStruct(const dds::Observation& m) {
  pb::Struct s;
  PutHeader(s, m.header);
  pb::Value markers;
  for (const dds::MarkerObservation& marker : m.markers) {
    pb::Struct o;
    Put(o, "vertex_id", Text(marker.vertex_id));
    Put(o, "marker_id", Number(marker.marker_id));
    Put(o, "pose", PoseValue(marker.pose));
    const Eigen::Matrix<double, 6, 6, Eigen::RowMajor> row_major = marker.covariance;
    Put(o, "covariance", Numbers(std::vector<double>(row_major.data(), row_major.data() + 36)));
    Put(o, "visible", Flag(marker.visible));
    *markers.mutable_list_value()->add_values() = Object(std::move(o));
  }
  if (m.markers.empty()) markers.mutable_list_value();
  Put(s, "markers", std::move(markers));
  return s;
}
pb::Struct ToStruct(const dds::CandidateSet& m) {
  pb::Struct s;
  PutHeader(s, m.header);
  Put(s, "seq", Number(static_cast<double>(m.seq)));
  Put(s, "candidate_names", Texts(m.candidate_names));
  Put(s, "prior", Numbers(m.prior));
  Put(s, "problem_bytes", Number(static_cast<double>(m.problem.size())));
  // The reader has validated the set, so the problem decodes.
  const v1::PlanningProblem problem = dds::UnpackProblem(m);
  std::string json;
  pb::Value value;
  if (pb::util::MessageToJsonString(problem, &json).ok() && pb::util::JsonStringToMessage(json, &value).ok()) {
    Put(s, "problem", std::move(value));
  }
  return s;
}
pb::Struct ToStruct(const dds::EeCommand& m) {
  pb::Struct s;
  PutHeader(s, m.header);
  Put(s, "seq", Number(static_cast<double>(m.seq)));
  Put(s, "force", Vector(m.force));
  Put(s, "step", Number(m.step));
  return s;
}
pb::Struct ToStruct(const dds::EeState& m) {
  pb::Struct s;
  PutHeader(s, m.header);
  Put(s, "command_seq", Number(static_cast<double>(m.command_seq)));
  Put(s, "hand_pose", PoseValue(m.hand_pose));
  Put(s, "grasped", Flag(m.grasped));
  Put(s, "settled", Flag(m.settled));
  return s;
}
pb::Struct ToStruct(const dds::EpisodeStatus& m) {
  pb::Struct s;
  PutHeader(s, m.header);
  Put(s, "state", Text(dds::EpisodeStateName(m.state)));
  Put(s, "step", Number(m.step));
  Put(s, "replans", Number(m.replans));
  Put(s, "candidate_names", Texts(m.candidate_names));
  Put(s, "belief", Numbers(m.belief));
  Put(s, "last_action", Number(m.last_action));
  Put(s, "last_force", Vector(m.last_force));
  Put(s, "message", Text(m.message));
  Put(s, "done", Flag(m.done));
  return s;
}

/// `s` as one line of JSON with its keys sorted at every level (the JSON
/// printer writes keys in serialization order, and a deterministic
/// serialization sorts map keys), so every line reads the same way.
std::string OneLineJson(const pb::Struct& s) {
  std::string bytes;
  {
    pb::io::StringOutputStream stream(&bytes);
    pb::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    s.SerializeToCodedStream(&coded);
  }
  static const std::unique_ptr<pb::util::TypeResolver> resolver(
      pb::util::NewTypeResolverForDescriptorPool("type.googleapis.com", pb::DescriptorPool::generated_pool()));
  std::string json;
  const auto status =
      pb::util::BinaryToJsonString(resolver.get(), "type.googleapis.com/google.protobuf.Struct", bytes, &json);
  if (!status.ok()) throw std::runtime_error(Format("cannot print a sample as JSON: {}", status.message()));
  return json;
}

// ------------------------------------------------------------------ commands

template <class T>
void Echo(const EchoOptions& options, CliContext& ctx) {
  dds::Participant participant({options.domain, options.config_file});
  dds::Reader<T> reader(participant);
  const auto patience = std::chrono::duration<double>(options.timeout_s);
  std::uint64_t received = 0;
  while (options.count == 0 || received < options.count) {
    const auto waiting_since = std::chrono::steady_clock::now();
    std::optional<typename T::Message> sample;
    // In slices, so that Ctrl-C ends the wait promptly.
    while (!sample) {
      if (ctx.cancel.load()) return;
      sample = reader.Take(std::chrono::milliseconds(100));
      if (!sample && options.timeout_s > 0.0 && std::chrono::steady_clock::now() - waiting_since >= patience) {
        throw CliError(kExitBackendError,
                       Format("no sample on {} within {} s ({} received)", T::kName, options.timeout_s, received));
      }
    }
    pb::Struct line = ToStruct(*sample);
    Put(line, "topic", Text(T::kName));
    std::cout << OneLineJson(line) << '\n' << std::flush;
    if (!std::cout) throw CliError(kExitBadInput, "<stdout>: cannot write");
    ++received;
  }
}

std::string KnownTopics() {
  std::string names;
  dds::ForEachTopic([&](auto tag) {
    using T = typename decltype(tag)::type;
    names += names.empty() ? "" : ", ";
    names += T::kName;
  });
  return names;
}

void RunEcho(const EchoOptions& options, CliContext& ctx) {
  bool found = false;
  try {
    dds::ForEachTopic([&](auto tag) {
      using T = typename decltype(tag)::type;
      if (found || options.topic != T::kName) return;
      found = true;
      Echo<T>(options, ctx);
    });
  } catch (const dds::DdsError& e) {
    throw CliError(kExitBackendError, e.what());
  }
  if (!found) {
    throw CliError(kExitBadInput, Format("topic: \"{}\": not a gkplan topic; known: {}", options.topic, KnownTopics()));
  }
}

void RunList() {
  std::string out;
  dds::ForEachTopic([&](auto tag) {
    using T = typename decltype(tag)::type;
    char line[256];
    std::snprintf(line, sizeof(line), "%-36s %-40s %s\n", T::kName, T::kTypeName, dds::DescribeQos(T::kQos).c_str());
    out += line;
  });
  WriteOutput("", out);
}

}  // namespace

void RegisterTopicsCommands(CLI::App& app, CliContext& ctx) {
  CLI::App* topics = app.add_subcommand("topics", "The gkplan DDS topics: list them, echo one");
  topics->require_subcommand(1);

  CLI::App* list = topics->add_subcommand("list", "Every gkplan topic with its DDS type and QoS");
  list->callback([] { RunList(); });

  auto options = std::make_shared<EchoOptions>();
  CLI::App* echo = topics->add_subcommand("echo", "Print each sample of a topic as one JSON line");
  echo->add_option("topic", options->topic, "DDS topic name, e.g. rt/gkplan/ee_state (see `topics list`)")
      ->required();
  echo->add_option("--count", options->count, "Exit 0 after this many samples; 0 = until Ctrl-C");
  echo->add_option("--timeout", options->timeout_s, "Exit 1 when no sample comes for this long [s]; 0 = wait forever")
      ->check(CLI::NonNegativeNumber);
  echo->add_option("--domain", options->domain, "DDS domain id (default: $ROS_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0u, dds::kMaxDomainId));
  echo->add_option("--dds-config", options->config_file,
                   "Cyclone DDS XML configuration file (default: $CYCLONEDDS_URI)");
  echo->callback([options, &ctx] { RunEcho(*options, ctx); });
}

}  // namespace gkplan::client
