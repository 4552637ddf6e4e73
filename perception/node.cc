// SPDX-License-Identifier: Apache-2.0
#include "perception/node.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <set>

#include "core/planner.h"
#include "perception/io.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/image.h"
#include "robot_bridge/dds/topics.h"

namespace gkplan::perception {
namespace {

/// The markers of a frame with a pose, by id (the first of a repeated id, as
/// RunPipeline keeps it), in W.
std::map<int, Eigen::Isometry3d> MarkersInWorld(const Scene& scene, const Eigen::Isometry3d& X_WC) {
  std::map<int, Eigen::Isometry3d> out;
  for (const MarkerDetection& m : scene.markers) {
    if (m.X_CM) out.emplace(m.id, X_WC * *m.X_CM);
  }
  return out;
}

std::set<int> Ids(const std::map<int, Eigen::Isometry3d>& markers) {
  std::set<int> ids;
  for (const auto& [id, pose] : markers) ids.insert(id);
  return ids;
}

std::string Stamp(const dds::Time& t) { return fmt::format("{}.{:09d}", t.sec, t.nanosec); }

}  // namespace

NodeTracker::NodeTracker(NodeOptions options) : options_(std::move(options)) {
  auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0.0)) throw InvalidArgument(fmt::format("{}: {}: expected a number > 0", name, v));
  };
  if (options_.stable_frames < 1) {
    throw InvalidArgument(fmt::format("stable_frames: {}: expected at least 1", options_.stable_frames));
  }
  positive(options_.stable_position, "stable_position");
  positive(options_.stable_angle, "stable_angle");
  positive(options_.position_sigma, "position_sigma");
  positive(options_.angle_sigma, "angle_sigma");
  positive(options_.pipeline.displacement, "displacement");
  if (!options_.grasp_W.allFinite()) throw InvalidArgument("grasp: not finite");
}

bool NodeTracker::Near(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) const {
  return (a.translation() - b.translation()).norm() <= options_.stable_position &&
         Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() <= options_.stable_angle;
}

NodeOutput NodeTracker::Process(const NodeFrame& frame) {
  PipelineOptions pipeline = options_.pipeline;
  pipeline.X_WC = frame.X_WC;
  GraspInput grasp;
  grasp.p_C = frame.X_WC.inverse() * options_.grasp_W;
  // Throws before any state changes for a frame that does not fit.
  PerceptionResult r = RunPipeline(frame.color, frame.depth, frame.K, grasp, pipeline, &markers_);
  const std::map<int, Eigen::Isometry3d> seen = MarkersInWorld(r, frame.X_WC);

  NodeOutput out;
  // The observation: this frame's markers, then the ones seen before.
  out.observation.header = {frame.stamp, frame.frame_id};
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  covariance.diagonal().head<3>().setConstant(options_.position_sigma * options_.position_sigma);
  covariance.diagonal().tail<3>().setConstant(options_.angle_sigma * options_.angle_sigma);
  for (const auto& [id, pose] : seen) last_seen_[id] = pose;
  for (const auto& [id, pose] : last_seen_) {
    dds::MarkerObservation m;
    m.vertex_id = "tag" + std::to_string(id);
    m.marker_id = id;
    m.pose = dds::Pose::FromIsometry(pose);
    m.covariance = covariance;
    m.visible = seen.count(id) > 0;
    out.observation.markers.push_back(std::move(m));
  }

  // Has the object started to move? Any published marker away from its pose.
  for (const auto& [id, pose] : published_) {
    const auto it = seen.find(id);
    if (it != seen.end() && !Near(it->second, pose)) frozen_ = true;
  }

  // The stable window: the same ids, each near its pose in the window's first frame.
  bool same = !window_.empty() && Ids(window_) == Ids(seen);
  for (const auto& [id, pose] : seen) {
    if (!same) break;
    same = Near(window_.at(id), pose);
  }
  if (same) {
    ++stable_count_;
  } else {
    window_ = seen;
    stable_count_ = seen.empty() ? 0 : 1;
    warned_ = false;
  }
  out.stable_count = stable_count_;
  if (stable_count_ < options_.stable_frames || frozen_) return out;

  // Due: the first set, or a stable view with a marker the published set lacks.
  const std::set<int> ids = Ids(seen);
  if (seq_ > 0) {
    const bool new_marker = std::any_of(ids.begin(), ids.end(), [&](int id) { return published_.count(id) == 0; });
    if (!new_marker) return out;
  }
  if (r.problem.candidates.empty()) {
    if (!warned_) {
      out.warnings = r.warnings;
      if (out.warnings.empty()) out.warnings.push_back("no candidate mechanisms");
      warned_ = true;
    }
    return out;
  }
  try {
    ValidateProblem(r.problem);
    out.candidates = dds::PackCandidateSet(convert::ToProto(r.problem), {frame.stamp, frame.frame_id}, seq_ + 1);
  } catch (const InvalidArgument& e) {
    // A broken problem from the pipeline: report it, publish nothing.
    if (!warned_) out.warnings.push_back(std::string("candidate set not published: ") + e.what());
    warned_ = true;
    return out;
  }
  ++seq_;
  published_ = seen;
  out.problem = std::move(r.problem);
  return out;
}

NodeFrame DecodeFrame(const dds::Image& color, const dds::Image& depth, const dds::CameraInfo& info,
                      const Eigen::Isometry3d& X_WC, const std::string& frame_id) {
  if (color.header.stamp != depth.header.stamp) {
    throw InvalidArgument(fmt::format("depth.header.stamp: {}: expected the colour image's {}",
                                      Stamp(depth.header.stamp), Stamp(color.header.stamp)));
  }
  auto prefixed = [](const char* what, auto&& f) {
    try {
      return f();
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(std::string(what) + "." + e.what());
    }
  };
  NodeFrame frame;
  frame.stamp = color.header.stamp;
  frame.frame_id = frame_id;
  frame.X_WC = X_WC;
  frame.color = prefixed("color", [&] { return dds::ToBgrMat(color); });
  frame.depth = prefixed("depth", [&] { return dds::ToDepthMat(depth); });
  frame.K = prefixed("camera_info", [&] { return dds::IntrinsicsFromCameraInfo(info); });
  CheckFrame(frame.color, frame.depth, frame.K);
  return frame;
}

void RunNode(const NodeRunOptions& options, const std::atomic<bool>& stop, std::ostream& log) {
  using std::chrono::milliseconds;
  NodeTracker tracker(options.node);
  dds::Participant participant({options.domain_id, options.config_file});
  dds::Reader<dds::ColorImageTopic> color_reader(participant);
  dds::Reader<dds::DepthImageTopic> depth_reader(participant);
  dds::Reader<dds::CameraInfoTopic> info_reader(participant);
  std::optional<dds::Reader<dds::CameraPoseTopic>> pose_reader;
  if (!options.camera_pose) pose_reader.emplace(participant);
  dds::Writer<dds::ObservationTopic> observations(participant);
  dds::Writer<dds::CandidatesTopic> candidates(participant);
  log << "gkplan-perception: node ready on domain " << participant.domain_id() << " (camera pose "
      << (options.camera_pose ? "fixed" : "from rt/gkplan/camera/pose") << ")" << std::endl;

  std::optional<dds::Image> color, depth;
  std::optional<dds::CameraInfo> info;
  std::optional<dds::PoseStamped> pose;
  std::int64_t last_processed = std::numeric_limits<std::int64_t>::min();  ///< stamp [ns]
  auto newest = [](auto& reader, auto& slot) {
    while (auto m = reader.Take()) slot = std::move(m);
  };
  auto skip = [&](const dds::Time& stamp, const std::string& why) {
    log << "gkplan-perception: frame " << Stamp(stamp) << " skipped: " << why << std::endl;
  };
  // A missing camera_info or pose holds up every frame: say so once, not 30 times a second.
  std::string waiting_for;
  auto wait_for = [&](const dds::Time& stamp, const std::string& why) {
    if (why != waiting_for) skip(stamp, why + " (logged once)");
    waiting_for = why;
  };
  while (!stop.load()) {
    // Wait for whichever half of the pair is missing, then take the newest of everything.
    if (!color) {
      if (auto m = color_reader.Take(milliseconds(100))) color = std::move(m);
    } else if (!depth) {
      if (auto m = depth_reader.Take(milliseconds(100))) depth = std::move(m);
    }
    newest(color_reader, color);
    newest(depth_reader, depth);
    newest(info_reader, info);
    if (pose_reader) newest(*pose_reader, pose);
    if (!color || !depth) continue;
    const std::int64_t tc = color->header.stamp.nanoseconds(), td = depth->header.stamp.nanoseconds();
    if (tc != td) {
      // Keep the newer half and wait for its partner; the older one's is gone.
      if (tc < td) color.reset(); else depth.reset();
      continue;
    }
    const dds::Image c = std::move(*color), d = std::move(*depth);
    color.reset();
    depth.reset();
    // A frame sent again (best-effort senders repeat) or out of order: seen already.
    if (tc <= last_processed) continue;
    if (!info) {
      wait_for(c.header.stamp, "no camera_info yet (rt/gkplan/camera/color/camera_info)");
      continue;
    }
    if (!options.camera_pose && !pose) {
      wait_for(c.header.stamp, "no camera pose yet (rt/gkplan/camera/pose)");
      continue;
    }
    waiting_for.clear();
    const Eigen::Isometry3d X_WC = options.camera_pose ? *options.camera_pose : pose->pose.isometry();
    const std::string& frame_id = options.camera_pose ? options.frame_id : pose->header.frame_id;
    try {
      const NodeOutput out = tracker.Process(DecodeFrame(c, d, *info, X_WC, frame_id));
      last_processed = tc;
      observations.Write(out.observation);
      for (const std::string& w : out.warnings) {
        log << "gkplan-perception: frame " << Stamp(c.header.stamp) << ": markers stable, no candidate set: " << w
            << std::endl;
      }
      if (out.candidates) {
        candidates.Write(*out.candidates);
        log << "gkplan-perception: published candidate set " << out.candidates->seq << " ("
            << out.candidates->candidate_names.size() << " candidates over " << out.problem->vertices.size()
            << " vertices) at frame " << Stamp(c.header.stamp) << std::endl;
      }
    } catch (const InvalidArgument& e) {
      skip(c.header.stamp, e.what());
    } catch (const cv::Exception& e) {
      skip(c.header.stamp, std::string("OpenCV: ") + e.what());
    }
  }
}

}  // namespace gkplan::perception
