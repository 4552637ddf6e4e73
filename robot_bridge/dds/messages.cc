// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/dds/messages.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "robot_bridge/dds/internal.h"

namespace gkplan::dds {

Time Time::Now() {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  return FromNanoseconds(ns.count());
}

Time Time::FromNanoseconds(std::int64_t ns) {
  constexpr std::int64_t kNs = 1'000'000'000;
  std::int64_t sec = ns / kNs;
  std::int64_t rest = ns % kNs;
  if (rest < 0) {
    rest += kNs;
    --sec;
  }
  return {static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(rest)};
}

Eigen::Isometry3d Pose::isometry() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = orientation.normalized().toRotationMatrix();
  X.translation() = position;
  return X;
}

Pose Pose::FromIsometry(const Eigen::Isometry3d& X) {
  Pose pose;
  pose.position = X.translation();
  pose.orientation = Eigen::Quaterniond(X.linear()).normalized();
  return pose;
}

const char* EpisodeStateName(EpisodeState state) {
  switch (state) {
    case EpisodeState::kPlanning:
      return "planning";
    case EpisodeState::kExecuting:
      return "executing";
    case EpisodeState::kReplanning:
      return "replanning";
    case EpisodeState::kSucceeded:
      return "succeeded";
    case EpisodeState::kStopped:
      return "stopped";
  }
  return "unknown";
}

int BytesPerPixel(const std::string& encoding) {
  if (encoding == "bgr8" || encoding == "rgb8") return 3;
  if (encoding == "bgra8" || encoding == "rgba8" || encoding == "32FC1") return 4;
  if (encoding == "mono8") return 1;
  if (encoding == "16UC1" || encoding == "mono16") return 2;
  return 0;
}

namespace {

using Error = std::optional<std::string>;

Error CheckStamp(const Time& t, const std::string& path) {
  if (t.nanosec >= 1'000'000'000u) {
    return fmt::format("{}.nanosec: {}: expected < 1000000000", path, t.nanosec);
  }
  return std::nullopt;
}

Error CheckFinite(double value, const std::string& path) {
  if (!std::isfinite(value)) return fmt::format("{}: {}: expected a finite number", path, value);
  return std::nullopt;
}

Error CheckVector(const Eigen::Vector3d& v, const std::string& path) {
  if (Error e = CheckFinite(v.x(), path + ".x")) return e;
  if (Error e = CheckFinite(v.y(), path + ".y")) return e;
  return CheckFinite(v.z(), path + ".z");
}

Error CheckPose(const Pose& pose, const std::string& path) {
  if (Error e = CheckVector(pose.position, path + ".position")) return e;
  const Eigen::Vector4d q = pose.orientation.coeffs();
  if (!q.allFinite()) {
    return fmt::format("{}.orientation: ({}, {}, {}, {}): expected finite numbers", path, q.x(), q.y(),
                       q.z(), q.w());
  }
  if (std::abs(q.norm() - 1.0) > 1e-3) {
    return fmt::format("{}.orientation: |q| = {}: expected a unit quaternion (within 1e-3)", path,
                       q.norm());
  }
  return std::nullopt;
}

/// One probability per name, each >= 0, summing to 1 within 1e-6.
Error CheckDistribution(const std::vector<std::string>& names, const std::vector<double>& p,
                        const char* names_path, const char* p_path) {
  if (names.size() != p.size()) {
    return fmt::format("{}: {} entries: expected one per {} ({})", p_path, p.size(), names_path,
                       names.size());
  }
  if (p.empty()) return std::nullopt;
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!std::isfinite(p[i]) || p[i] < 0.0) {
      return fmt::format("{}[{}]: {}: expected a finite number >= 0", p_path, i, p[i]);
    }
    sum += p[i];
  }
  if (std::abs(sum - 1.0) > 1e-6) return fmt::format("{}: sums to {}: expected 1 (within 1e-6)", p_path, sum);
  return std::nullopt;
}

}  // namespace

std::optional<std::string> Validate(const Image& msg) {
  if (Error e = CheckStamp(msg.header.stamp, "header.stamp")) return e;
  const int bpp = BytesPerPixel(msg.encoding);
  if (bpp == 0) {
    return fmt::format("encoding: \"{}\": expected bgr8, rgb8, bgra8, rgba8, mono8, 16UC1, mono16 or 32FC1",
                       msg.encoding);
  }
  if (msg.is_bigendian > 1) return fmt::format("is_bigendian: {}: expected 0 or 1", msg.is_bigendian);
  // A frame has pixels, and OpenCV counts rows and columns in an int.
  constexpr std::uint32_t kMaxSide = 65536;
  if (msg.width < 1 || msg.width > kMaxSide) {
    return fmt::format("width: {}: expected a whole number of pixels from 1 to {}", msg.width, kMaxSide);
  }
  if (msg.height < 1 || msg.height > kMaxSide) {
    return fmt::format("height: {}: expected a whole number of pixels from 1 to {}", msg.height, kMaxSide);
  }
  const std::uint64_t row = std::uint64_t{msg.width} * static_cast<std::uint64_t>(bpp);
  if (msg.step < row) {
    return fmt::format("step: {}: expected >= width × {} bytes = {}", msg.step, bpp, row);
  }
  const std::uint64_t size = std::uint64_t{msg.height} * msg.step;
  if (msg.data.size() != size) {
    return fmt::format("data: {} bytes: expected height × step = {} × {} = {}", msg.data.size(), msg.height,
                       msg.step, size);
  }
  return std::nullopt;
}

std::optional<std::string> Validate(const CameraInfo& msg) {
  if (Error e = CheckStamp(msg.header.stamp, "header.stamp")) return e;
  std::size_t expected = 0;
  if (msg.distortion_model == "plumb_bob") expected = 5;
  if (msg.distortion_model == "rational_polynomial") expected = 8;
  if (msg.distortion_model == "equidistant") expected = 4;
  if (expected != 0 && msg.d.size() != expected) {
    return fmt::format("d: {} coefficients: expected {} for \"{}\"", msg.d.size(), expected,
                       msg.distortion_model);
  }
  for (std::size_t i = 0; i < msg.d.size(); ++i) {
    if (Error e = CheckFinite(msg.d[i], fmt::format("d[{}]", i))) return e;
  }
  for (std::size_t i = 0; i < msg.k.size(); ++i) {
    if (Error e = CheckFinite(msg.k[i], fmt::format("k[{}]", i))) return e;
  }
  for (std::size_t i = 0; i < msg.r.size(); ++i) {
    if (Error e = CheckFinite(msg.r[i], fmt::format("r[{}]", i))) return e;
  }
  for (std::size_t i = 0; i < msg.p.size(); ++i) {
    if (Error e = CheckFinite(msg.p[i], fmt::format("p[{}]", i))) return e;
  }
  return std::nullopt;
}

std::optional<std::string> Validate(const PoseStamped& msg) {
  if (Error e = CheckStamp(msg.header.stamp, "header.stamp")) return e;
  return CheckPose(msg.pose, "pose");
}

std::optional<std::string> Validate(const Observation& msg) {
  if (Error e = CheckStamp(msg.header.stamp, "header.stamp")) return e;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < msg.markers.size(); ++i) {
    const MarkerObservation& m = msg.markers[i];
    const std::string path = fmt::format("markers[{}]", i);
    if (m.vertex_id.empty()) return fmt::format("{}.vertex_id: \"\": expected a vertex id", path);
    if (!seen.insert(m.vertex_id).second) {
      return fmt::format("{}.vertex_id: \"{}\": expected unique vertex ids (repeated)", path, m.vertex_id);
    }
    if (Error e = CheckPose(m.pose, path + ".pose")) return e;
    if (!m.covariance.allFinite()) return fmt::format("{}.covariance: expected finite numbers", path);
    const double scale = std::max(1.0, m.covariance.cwiseAbs().maxCoeff());
    if ((m.covariance - m.covariance.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
      return fmt::format("{}.covariance: expected a symmetric matrix", path);
    }
    for (int d = 0; d < 6; ++d) {
      if (m.covariance(d, d) < 0.0) {
        return fmt::format("{}.covariance[{}]: {}: expected a variance >= 0", path, 7 * d, m.covariance(d, d));
      }
    }
  }
  return std::nullopt;
}

std::optional<std::string> Validate(const EeCommand& msg) {
  if (Error e = CheckStamp(msg.header.stamp, "header.stamp")) return e;
  if (Error e = CheckVector(msg.force, "force")) return e;
  if (!std::isfinite(msg.step) || msg.step <= 0.0) {
    return fmt::format("step: {}: expected a finite number > 0 [m]", msg.step);
  }
  return std::nullopt;
}

std::optional<std::string> Validate(const EeState& msg) {
  if (Error e = CheckStamp(msg.header.stamp, "header.stamp")) return e;
  return CheckPose(msg.hand_pose, "hand_pose");
}

std::optional<std::string> Validate(const EpisodeStatus& msg) {
  if (Error e = CheckStamp(msg.header.stamp, "header.stamp")) return e;
  if (Error e = CheckDistribution(msg.candidate_names, msg.belief, "candidate_names", "belief")) return e;
  if (msg.last_action < -1) return fmt::format("last_action: {}: expected an action index or -1", msg.last_action);
  return CheckVector(msg.last_force, "last_force");
}

namespace internal {
std::optional<std::string> CheckCandidateFields(const CandidateSet& msg) {
  if (Error e = CheckStamp(msg.header.stamp, "header.stamp")) return e;
  return CheckDistribution(msg.candidate_names, msg.prior, "candidate_names", "prior");
}
}  // namespace internal

}  // namespace gkplan::dds
