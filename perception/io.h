// SPDX-License-Identifier: Apache-2.0
// Reading RGB-D frames and intrinsics from files.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "perception/intrinsics.h"

namespace gkplan::perception {

/// Reads a colour image (PNG, JPEG, TIFF; grey images are accepted) as 8UC3 BGR.
/// @throws InvalidArgument naming `path` when the file is missing or not an
///   image OpenCV can decode.
cv::Mat LoadColor(const std::string& path);

/// Reads a 16-bit single-channel depth image (0 = no reading) as 16UC1.
/// @throws InvalidArgument naming `path` when the file is missing, not an
///   image, or not 16-bit single-channel (the message gives the type found).
cv::Mat LoadDepth(const std::string& path);

/// Reads intrinsics from either
/// - JSON: `{"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5,
///   "depthScale": 0.001, "width": 640, "height": 480}` (`depth_scale` also
///   accepted; width/height optional, default 640×480; depthScale optional,
///   default 0.001 m/unit), or
/// - PCL's grabber XML (`<depth><focal_length_x>…</focal_length_x>…
///   <z_multiplication_factor>…</z_multiplication_factor></depth>`; the
///   `<depth>` block is used, `<rgb>` when there is no depth block).
/// @throws InvalidArgument naming the file and the missing or bad field.
Intrinsics LoadIntrinsics(const std::string& path);

/// Checks that colour and depth match the intrinsics' size and type.
/// @throws InvalidArgument naming the image ("color"/"depth"), the size or
///   type found and the one expected.
void CheckFrame(const cv::Mat& color, const cv::Mat& depth, const Intrinsics& K);

}  // namespace gkplan::perception
