// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/dds/image.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "core/gkgraph/types.h"

namespace gkplan::dds {
namespace {

/// The cv::Mat type of an encoding, or -1.
int MatType(const std::string& encoding) {
  if (encoding == "bgr8" || encoding == "rgb8") return CV_8UC3;
  if (encoding == "bgra8" || encoding == "rgba8") return CV_8UC4;
  if (encoding == "mono8") return CV_8UC1;
  if (encoding == "16UC1" || encoding == "mono16") return CV_16UC1;
  if (encoding == "32FC1") return CV_32FC1;
  return -1;
}

std::string TypeName(int type) { return cv::typeToString(type); }

/// The pixels of a valid `msg` in a cv::Mat of its own (host byte order).
cv::Mat CopyPixels(const Image& msg) {
  if (auto error = Validate(msg)) throw InvalidArgument(*error);
  const int type = MatType(msg.encoding);
  cv::Mat mat(static_cast<int>(msg.height), static_cast<int>(msg.width), type);
  const std::size_t row_bytes = mat.cols * mat.elemSize();
  for (int r = 0; r < mat.rows; ++r) {
    std::memcpy(mat.ptr(r), msg.data.data() + static_cast<std::size_t>(r) * msg.step, row_bytes);
  }
  constexpr bool kHostBigEndian = std::endian::native == std::endian::big;
  if (mat.elemSize1() > 1 && (msg.is_bigendian != 0) != kHostBigEndian) {
    const std::size_t n = mat.elemSize1();
    for (int r = 0; r < mat.rows; ++r) {
      std::uint8_t* p = mat.ptr(r);
      for (std::size_t i = 0; i + n <= row_bytes; i += n) std::reverse(p + i, p + i + n);
    }
  }
  return mat;
}

}  // namespace

Image ImageFromMat(const cv::Mat& mat, const std::string& encoding, const Header& header) {
  const int type = MatType(encoding);
  if (type < 0) {
    throw InvalidArgument(fmt::format(
        "encoding: \"{}\": expected bgr8, rgb8, bgra8, rgba8, mono8, 16UC1, mono16 or 32FC1", encoding));
  }
  if (mat.type() != type) {
    throw InvalidArgument(fmt::format("encoding: \"{}\": expected a {} image (got {})", encoding,
                                      TypeName(type), TypeName(mat.type())));
  }
  Image msg;
  msg.header = header;
  msg.height = static_cast<std::uint32_t>(mat.rows);
  msg.width = static_cast<std::uint32_t>(mat.cols);
  msg.encoding = encoding;
  msg.is_bigendian = std::endian::native == std::endian::big ? 1 : 0;
  const std::size_t row_bytes = mat.cols * mat.elemSize();
  msg.step = static_cast<std::uint32_t>(row_bytes);
  msg.data.resize(row_bytes * static_cast<std::size_t>(mat.rows));
  for (int r = 0; r < mat.rows; ++r) {
    std::memcpy(msg.data.data() + static_cast<std::size_t>(r) * row_bytes, mat.ptr(r), row_bytes);
  }
  return msg;
}

cv::Mat ToBgrMat(const Image& msg) {
  const std::string& e = msg.encoding;
  if (e != "bgr8" && e != "rgb8" && e != "bgra8" && e != "rgba8" && e != "mono8") {
    throw InvalidArgument(
        fmt::format("encoding: \"{}\": expected a colour encoding (bgr8, rgb8, bgra8, rgba8, mono8)", e));
  }
  cv::Mat mat = CopyPixels(msg);
  if (e == "bgr8") return mat;
  cv::Mat bgr;
  if (e == "rgb8") cv::cvtColor(mat, bgr, cv::COLOR_RGB2BGR);
  if (e == "bgra8") cv::cvtColor(mat, bgr, cv::COLOR_BGRA2BGR);
  if (e == "rgba8") cv::cvtColor(mat, bgr, cv::COLOR_RGBA2BGR);
  if (e == "mono8") cv::cvtColor(mat, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

cv::Mat ToDepthMat(const Image& msg) {
  const std::string& e = msg.encoding;
  if (e != "16UC1" && e != "mono16" && e != "32FC1") {
    throw InvalidArgument(fmt::format("encoding: \"{}\": expected a depth encoding (16UC1, mono16, 32FC1)", e));
  }
  cv::Mat mat = CopyPixels(msg);
  if (e != "32FC1") return mat;
  cv::Mat mm(mat.rows, mat.cols, CV_16UC1);
  std::size_t finite = 0;  ///< pixels with a finite depth
  for (int r = 0; r < mat.rows; ++r) {
    const float* in = mat.ptr<float>(r);
    std::uint16_t* out = mm.ptr<std::uint16_t>(r);
    for (int c = 0; c < mat.cols; ++c) {
      if (std::isfinite(in[c])) ++finite;
      const double millimetres = std::round(static_cast<double>(in[c]) * 1000.0);
      out[c] = std::isfinite(millimetres) && millimetres > 0.0 && millimetres <= 65535.0
                   ? static_cast<std::uint16_t>(millimetres)
                   : 0;
    }
  }
  // NaN (or ±inf) is a pixel without a reading (REP 118); a frame with no
  // reading at all is a broken sensor, not a scene: refused, so it is reported.
  if (finite == 0 && !mm.empty()) {
    throw InvalidArgument(fmt::format("data: no finite depth in any of the {} x {} pixels (all NaN or inf)",
                                      msg.width, msg.height));
  }
  return mm;
}

CameraInfo CameraInfoFromIntrinsics(const perception::Intrinsics& K, const Header& header) {
  CameraInfo info;
  info.header = header;
  info.width = static_cast<std::uint32_t>(K.width);
  info.height = static_cast<std::uint32_t>(K.height);
  info.distortion_model = "plumb_bob";
  info.d.assign(5, 0.0);
  info.k = {K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0};
  info.r = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  info.p = {K.fx, 0.0, K.cx, 0.0, 0.0, K.fy, K.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return info;
}

perception::Intrinsics IntrinsicsFromCameraInfo(const CameraInfo& msg) {
  if (auto error = Validate(msg)) throw InvalidArgument(*error);
  if (!(msg.k[0] > 0.0)) throw InvalidArgument(fmt::format("k[0]: {}: expected fx > 0 (an uncalibrated camera)", msg.k[0]));
  if (!(msg.k[4] > 0.0)) throw InvalidArgument(fmt::format("k[4]: {}: expected fy > 0", msg.k[4]));
  if (msg.width == 0 || msg.height == 0) {
    throw InvalidArgument(fmt::format("width, height: {} x {}: expected a calibrated image size > 0", msg.width,
                                      msg.height));
  }
  perception::Intrinsics K;
  K.width = static_cast<int>(msg.width);
  K.height = static_cast<int>(msg.height);
  K.fx = msg.k[0];
  K.fy = msg.k[4];
  K.cx = msg.k[2];
  K.cy = msg.k[5];
  K.depth_scale = 0.001;
  return K;
}

}  // namespace gkplan::dds
