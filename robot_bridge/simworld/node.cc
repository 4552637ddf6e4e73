// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/simworld/node.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <iterator>
#include <opencv2/core.hpp>

#include "core/util/format.h"
#include "proto/convert/world.h"
#include "robot_bridge/dds/image.h"

namespace gkplan::simworld {
namespace {

spdlog::logger& Log() {
  static const std::shared_ptr<spdlog::logger> logger = [] {
    if (auto existing = spdlog::get("gkplan-simworld")) return existing;
    return spdlog::stderr_logger_mt("gkplan-simworld");
  }();
  return *logger;
}

std::string KnownScenarios() {
  std::string names;
  for (const std::string& name : ScenarioNames()) names += (names.empty() ? "" : ", ") + name;
  return names;
}

std::string ReadWorldFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument(Format("{}: cannot read ({})", path, std::strerror(errno)));
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Depth as the topic carries it: 16UC1 millimetres when the camera counts in
/// millimetres, else 32FC1 metres (0 stays "no reading").
dds::Image DepthImage(const cv::Mat& depth, double depth_scale, const dds::Header& header) {
  if (std::abs(depth_scale - 0.001) < 1e-12) return dds::ImageFromMat(depth, "16UC1", header);
  cv::Mat metres;
  depth.convertTo(metres, CV_32FC1, depth_scale);
  return dds::ImageFromMat(metres, "32FC1", header);
}

}  // namespace

WorldSpec LoadWorld(const NodeOptions& options) {
  if (options.world_file.empty() == options.scenario.empty()) {
    throw InvalidArgument("--world / --scenario: expected exactly one of them");
  }
  WorldSpec world;
  if (!options.world_file.empty()) {
    try {
      world = convert::ParseWorldJson(ReadWorldFile(options.world_file), options.world_file);
    } catch (const InvalidArgument& e) {
      const std::string message = e.what();
      // JSON syntax errors already start with the file name.
      if (message.rfind(options.world_file + ":", 0) == 0) throw;
      throw InvalidArgument(Format("{}: {}", options.world_file, message));
    }
  } else {
    const std::vector<std::string> names = ScenarioNames();
    if (std::find(names.begin(), names.end(), options.scenario) == names.end()) {
      throw InvalidArgument(
          Format("--scenario: unknown scenario '{}' (known: {})", options.scenario, KnownScenarios()));
    }
    world = MakeWorld(MakeScenario(options.scenario, options.seed));
  }
  if (options.no_noise) world.camera.noise.enabled = false;
  return world;
}

double PublishRate(const NodeOptions& options, const WorldSpec& world) {
  if (options.rate) {
    if (!std::isfinite(*options.rate) || *options.rate <= 0.0) {
      throw InvalidArgument(Format("--rate: {}: expected a finite rate > 0 Hz", FormatDouble(*options.rate)));
    }
    return *options.rate;
  }
  return std::min(world.camera.frame_rate, kDefaultMaxRate);
}

std::string TruthLogLine(double time, std::uint64_t seq, const dds::Time& stamp,
                         const std::vector<std::string>& vertex_ids, const State& x) {
  namespace pb = google::protobuf;
  const auto number = [](double v) {
    pb::Value value;
    value.set_number_value(v);
    return value;
  };
  const auto list = [&number](std::initializer_list<double> values) {
    pb::Value value;
    for (double v : values) *value.mutable_list_value()->add_values() = number(v);
    return value;
  };
  pb::Struct line;
  auto& fields = *line.mutable_fields();
  fields["time"] = number(time);
  fields["seq"] = number(static_cast<double>(seq));
  pb::Value stamp_value;
  (*stamp_value.mutable_struct_value()->mutable_fields())["sec"] = number(stamp.sec);
  (*stamp_value.mutable_struct_value()->mutable_fields())["nanosec"] = number(stamp.nanosec);
  fields["stamp"] = stamp_value;
  pb::ListValue& vertices = *fields["vertices"].mutable_list_value();
  for (std::size_t v = 0; v < x.size() && v < vertex_ids.size(); ++v) {
    const Eigen::Vector3d p = x[v].translation();
    const Eigen::Quaterniond q(x[v].linear());
    auto& vertex = *vertices.add_values()->mutable_struct_value()->mutable_fields();
    vertex["id"].set_string_value(vertex_ids[v]);
    vertex["position"] = list({p.x(), p.y(), p.z()});
    vertex["orientation"] = list({q.w(), q.x(), q.y(), q.z()});
  }
  std::string json;
  if (!pb::util::MessageToJsonString(line, &json).ok()) {
    // Every value above is finite or a string: a failure is a broken invariant.
    Log().critical("truth log: protobuf JSON printing failed");
    std::abort();
  }
  return json;
}

SimNode::SimNode(const WorldSpec& world, const NodeOptions& options)
    : world_(world),
      vertex_ids_(world_.vertex_ids()),
      rate_(PublishRate(options, world)),
      participant_({options.domain_id, options.dds_config}),
      color_(participant_),
      depth_(participant_),
      info_(participant_),
      pose_(participant_),
      state_(participant_),
      commands_(participant_) {
  if (!options.truth_log.empty()) {
    truth_log_ = std::make_unique<std::ofstream>(options.truth_log, std::ios::trunc);
    if (!*truth_log_) {
      throw InvalidArgument(
          Format("--truth-log: {}: cannot open for writing ({})", options.truth_log, std::strerror(errno)));
    }
  }
}

SimNode::~SimNode() = default;

dds::Time SimNode::NextStamp() {
  last_stamp_ns_ = std::max(dds::Time::Now().nanoseconds(), last_stamp_ns_ + 1);
  return dds::Time::FromNanoseconds(last_stamp_ns_);
}

void SimNode::LogTruth() {
  if (!truth_log_) return;
  *truth_log_ << TruthLogLine(world_.ee_state().time, last_seq_, last_state_stamp_, vertex_ids_, world_.true_state())
              << '\n';
  truth_log_->flush();
}

void SimNode::PublishState(bool log_truth) {
  const EeState& ee = world_.ee_state();
  dds::EeState msg;
  msg.header = {NextStamp(), kBaseFrame};
  msg.command_seq = last_seq_;
  msg.hand_pose = dds::Pose::FromIsometry(ee.X_WE);
  msg.grasped = ee.grasped;
  msg.settled = ee.settled;
  last_state_stamp_ = msg.header.stamp;
  if (log_truth) LogTruth();
  state_.Write(msg);
}

void SimNode::PublishFrame() {
  const RgbdFrame frame = world_.Render(frames_);
  const dds::Time stamp = NextStamp();
  ++frames_;
  const dds::Header camera{stamp, kCameraFrame};
  pose_.Write({{stamp, kBaseFrame}, dds::Pose::FromIsometry(frame.X_WC)});
  info_.Write(dds::CameraInfoFromIntrinsics(frame.K, camera));
  depth_.Write(DepthImage(frame.depth, frame.K.depth_scale, camera));
  color_.Write(dds::ImageFromMat(frame.color, "bgr8", camera));
}

bool SimNode::Handle(const dds::EeCommand& command) {
  if (command.seq <= last_seq_) {
    Log().debug("ee_command seq {}: ignored (seq {} already answered)", command.seq, last_seq_);
    return false;
  }
  const Eigen::Vector3d travel = command.step * command.force;
  if (!travel.allFinite()) {
    Log().warn("ee_command seq {}: dropped: step × force is not finite", command.seq);
    return false;
  }
  try {
    world_.Execute({command.seq, command.force, command.step});
  } catch (const InvalidArgument& e) {
    Log().warn("ee_command seq {}: dropped: {}", command.seq, e.what());
    return false;
  }
  last_seq_ = command.seq;
  PublishState(true);
  PublishFrame();
  return true;
}

void SimNode::Run(const std::atomic<bool>& stop) {
  using Clock = std::chrono::steady_clock;
  // At most a day between frames: a tiny rate must not overflow the clock.
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(std::min(1.0 / rate_, 86400.0)));
  constexpr auto kPoll = std::chrono::milliseconds(100);
  // The starting state, then the first frame at once.
  PublishState(true);
  bool first = true;
  auto next_frame = Clock::now();
  while (!stop.load()) {
    auto now = Clock::now();
    if (now >= next_frame) {
      // Until the first answer, the start state (command_seq 0) goes with
      // every frame, so that a reader that joins late still gets it (the
      // stream is volatile).
      if (last_seq_ == 0 && !first) PublishState(false);
      first = false;
      PublishFrame();
      next_frame += period;
      now = Clock::now();
      // Rendering slower than the rate: the next frame follows at once, no burst.
      if (next_frame < now) next_frame = now;
    }
    const auto wait = std::clamp<Clock::duration>(next_frame - now, Clock::duration::zero(), kPoll);
    if (auto command = commands_.Take(wait)) {
      if (Handle(*command)) next_frame = Clock::now() + period;
    }
  }
}

}  // namespace gkplan::simworld
