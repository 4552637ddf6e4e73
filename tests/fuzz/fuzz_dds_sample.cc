// SPDX-License-Identifier: Apache-2.0
// Fuzz target: what a reader does with a DDS sample once Cyclone DDS has
// deserialized it (robot_bridge/dds): Validate, then the decoding its user
// applies: a CandidateSet's embedded problem (UnpackProblem), an Image
// turned into a colour or depth cv::Mat (ToBgrMat / ToDepthMat, the
// perception node's frame path), a CameraInfo's intrinsics, an Observation.
// The first byte picks the message (modulo 4); the fields follow.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/gkgraph/types.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/image.h"
#include "robot_bridge/dds/internal.h"
#include "robot_bridge/dds/messages.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

using namespace gkplan;
using dds::Validate;

dds::Header TakeHeader(fuzz::ByteReader& in) {
  dds::Header h;
  h.stamp.sec = in.Take<std::int32_t>();
  h.stamp.nanosec = in.Take<std::uint32_t>();
  h.frame_id = in.TakeString(16);
  return h;
}

void FuzzCandidateSet(fuzz::ByteReader& in) {
  dds::CandidateSet set;
  set.header = TakeHeader(in);
  set.seq = in.Take<std::uint64_t>();
  const auto flags = in.Take<std::uint8_t>();
  const unsigned names = in.Take<std::uint8_t>() % 8u;
  for (unsigned k = 0; k < names; ++k) set.candidate_names.push_back(in.TakeString(12));
  for (unsigned k = 0; k < names; ++k) set.prior.push_back(in.Take<double>());
  set.problem = in.Rest();
  // Half the inputs carry the names and prior of the problem they hold, as a
  // correct publisher sends them, so the problem itself is what gets checked.
  v1::PlanningProblem problem;
  if ((flags & 1) != 0 && problem.ParseFromString(set.problem)) {
    set.candidate_names.clear();
    set.prior.clear();
    for (const auto& c : problem.candidates()) set.candidate_names.push_back(c.name());
    set.prior.assign(problem.belief().begin(), problem.belief().end());
    if (set.prior.empty() && problem.candidates_size() > 0) {
      set.prior.assign(static_cast<std::size_t>(problem.candidates_size()), 1.0 / problem.candidates_size());
    }
  }
  // Validate is the message's own fields (header, names, prior: internal::
  // CheckCandidateFields) and then UnpackProblem, which decodes and checks
  // only the problem: a set UnpackProblem accepts is valid exactly when its
  // fields are (a bad header stamp with a good problem is rejected by
  // Validate alone).
  const auto error = Validate(set);
  const auto fields = dds::internal::CheckCandidateFields(set);
  try {
    const v1::PlanningProblem unpacked = dds::UnpackProblem(set);
    fuzz::Require(error.has_value() == fields.has_value(),
                  "UnpackProblem accepted a set whose fields " + std::string(fields ? "are bad" : "are good") +
                      " and Validate " + (error ? "rejects: " + *error : std::string("accepts")));
  } catch (const InvalidArgument& e) {
    fuzz::Require(error.has_value(), std::string("Validate accepted a set UnpackProblem rejects: ") + e.what());
  }
}

void FuzzImage(fuzz::ByteReader& in) {
  static const std::vector<std::string> kEncodings = {"bgr8", "rgb8", "bgra8", "rgba8", "mono8",
                                                      "16UC1", "mono16", "32FC1", "yuv422", ""};
  dds::Image image;
  image.header = TakeHeader(in);
  image.height = in.Take<std::uint8_t>();
  image.width = in.Take<std::uint8_t>();
  image.encoding = kEncodings[in.Take<std::uint8_t>() % kEncodings.size()];
  image.is_bigendian = in.Take<std::uint8_t>() % 3;
  const auto step = in.Take<std::uint16_t>();
  image.step = (step & 0x8000) != 0 ? image.width * static_cast<std::uint32_t>(dds::BytesPerPixel(image.encoding))
                                    : step;
  const std::string rest = in.Rest();
  image.data.assign(rest.begin(), rest.end());
  const auto error = Validate(image);
  const int bpp = dds::BytesPerPixel(image.encoding);
  const bool colour = bpp == 1 || bpp == 3 || bpp == 4;
  try {
    const cv::Mat mat = colour ? dds::ToBgrMat(image) : dds::ToDepthMat(image);
    fuzz::Require(!error.has_value(), "an image Validate rejects was decoded: " + error.value_or(""));
    fuzz::Require(mat.rows == static_cast<int>(image.height) && mat.cols == static_cast<int>(image.width),
                  "the decoded image has another size");
  } catch (const InvalidArgument&) {
  }
}

void FuzzCameraInfo(fuzz::ByteReader& in) {
  dds::CameraInfo info;
  info.header = TakeHeader(in);
  info.height = in.Take<std::uint16_t>();
  info.width = in.Take<std::uint16_t>();
  info.distortion_model = in.TakeString(24);
  const unsigned nd = in.Take<std::uint8_t>() % 16u;
  for (unsigned k = 0; k < nd; ++k) info.d.push_back(in.Take<double>());
  for (double& v : info.k) v = in.Take<double>();
  for (double& v : info.r) v = in.Take<double>();
  for (double& v : info.p) v = in.Take<double>();
  if (Validate(info).has_value()) return;
  try {
    const perception::Intrinsics K = dds::IntrinsicsFromCameraInfo(info);
    fuzz::Require(std::isfinite(K.fx) && K.fx > 0 && std::isfinite(K.fy) && K.fy > 0 && K.width > 0 && K.height > 0,
                  "IntrinsicsFromCameraInfo accepted unusable intrinsics");
  } catch (const InvalidArgument&) {
  }
}

void FuzzObservation(fuzz::ByteReader& in) {
  dds::Observation obs;
  obs.header = TakeHeader(in);
  const unsigned n = in.Take<std::uint8_t>() % 8u;
  for (unsigned k = 0; k < n; ++k) {
    dds::MarkerObservation m;
    m.vertex_id = in.TakeString(8);
    m.marker_id = in.Take<std::int32_t>();
    m.pose.position = {in.Take<double>(), in.Take<double>(), in.Take<double>()};
    m.pose.orientation = Eigen::Quaterniond(in.Take<double>(), in.Take<double>(), in.Take<double>(), in.Take<double>());
    for (int i = 0; i < 6; ++i) m.covariance(i, i) = in.Take<float>();
    m.visible = (in.Take<std::uint8_t>() & 1) != 0;
    obs.markers.push_back(m);
  }
  if (!Validate(obs).has_value()) {
    for (const auto& m : obs.markers) {
      fuzz::Require(m.pose.position.allFinite(), "Validate accepted a non-finite marker position");
      fuzz::Require(std::abs(m.pose.orientation.norm() - 1.0) < 1e-3, "Validate accepted a non-unit orientation");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  fuzz::ByteReader in(data + 1, size - 1);
  switch (data[0] % 4) {
    case 0: FuzzCandidateSet(in); break;
    case 1: FuzzImage(in); break;
    case 2: FuzzCameraInfo(in); break;
    default: FuzzObservation(in); break;
  }
  return 0;
}
