// SPDX-License-Identifier: Apache-2.0
// Camera messages to and from OpenCV images and gkplan's pinhole intrinsics
// (library gkplan_dds_image, so that the DDS layer itself needs no OpenCV).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "perception/intrinsics.h"
#include "robot_bridge/dds/messages.h"

namespace gkplan::dds {

/// An Image of `mat` (copied row by row, so any cv::Mat works).
/// @param encoding one matching mat's type: bgr8/rgb8 (CV_8UC3), bgra8/rgba8
///   (CV_8UC4), mono8 (CV_8UC1), 16UC1/mono16 (CV_16UC1, depth: millimetres),
///   32FC1 (CV_32FC1, depth: metres).
/// @throws InvalidArgument `encoding: "bgr8": expected a CV_8UC3 image (got CV_16UC1)`
///   or `encoding: "yuv422": ...` for an encoding Image does not list.
Image ImageFromMat(const cv::Mat& mat, const std::string& encoding, const Header& header);

/// The colour image of `msg` as 8-bit BGR (CV_8UC3), converted from rgb8,
/// bgra8, rgba8 or mono8.
/// @throws InvalidArgument with Validate's message for a malformed image, or
///   `encoding: "16UC1": expected a colour encoding (bgr8, rgb8, bgra8, rgba8, mono8)`.
cv::Mat ToBgrMat(const Image& msg);

/// The depth image of `msg` in millimetres (CV_16UC1, 0 = no reading), as
/// perception reads it (Intrinsics::depth_scale 0.001): 16UC1/mono16 as is
/// (byte-swapped when big-endian), 32FC1 metres rounded to millimetres (NaN,
/// <= 0 or beyond 65.535 m: 0).
/// @throws InvalidArgument for a malformed image, a colour encoding, or a
///   32FC1 image without one finite pixel (a sensor that sees nothing).
cv::Mat ToDepthMat(const Image& msg);

/// The CameraInfo of pinhole intrinsics without distortion (plumb_bob, zero
/// coefficients; R identity; P = [K | 0]).
CameraInfo CameraInfoFromIntrinsics(const perception::Intrinsics& K, const Header& header);

/// The pinhole intrinsics of `msg` (fx, fy, cx, cy from k; depth_scale 0.001,
/// for 16UC1 millimetre depth). Distortion is ignored.
/// @throws InvalidArgument `k[0]: 0: expected fx > 0 (an uncalibrated camera)`
///   or for zero image sizes.
perception::Intrinsics IntrinsicsFromCameraInfo(const CameraInfo& msg);

}  // namespace gkplan::dds
