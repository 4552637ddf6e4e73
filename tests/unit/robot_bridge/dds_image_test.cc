// SPDX-License-Identifier: Apache-2.0
// Camera messages to and from OpenCV and gkplan's pinhole intrinsics.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/gkgraph/types.h"
#include "robot_bridge/dds/image.h"
#include "tests/unit/error_of.h"

namespace gkplan::dds {
namespace {

using ::gkplan::testing::ErrorOf;
using ::testing::HasSubstr;

TEST(ImageConversionTest, BgrMatRoundTripsThroughAnImage) {
  cv::Mat bgr(3, 5, CV_8UC3);
  cv::randu(bgr, 0, 255);
  const Image msg = ImageFromMat(bgr, "bgr8", {Time{1, 2}, "camera"});
  EXPECT_EQ(msg.width, 5u);
  EXPECT_EQ(msg.height, 3u);
  EXPECT_EQ(msg.step, 15u);
  EXPECT_EQ(msg.data.size(), 45u);
  EXPECT_EQ(Validate(msg), std::nullopt);
  const cv::Mat back = ToBgrMat(msg);
  EXPECT_EQ(cv::norm(back, bgr, cv::NORM_INF), 0.0);
}

TEST(ImageConversionTest, NonContinuousMatIsCopiedRowByRow) {
  cv::Mat big(6, 8, CV_8UC3);
  cv::randu(big, 0, 255);
  const cv::Mat roi = big(cv::Rect(1, 2, 4, 3));
  ASSERT_FALSE(roi.isContinuous());
  EXPECT_EQ(cv::norm(ToBgrMat(ImageFromMat(roi, "bgr8", {})), roi, cv::NORM_INF), 0.0);
}

TEST(ImageConversionTest, RgbPixelsComeBackAsBgrAndRowPaddingIsSkipped) {
  Image msg;
  msg.width = 2;
  msg.height = 1;
  msg.encoding = "rgb8";
  msg.step = 8;  // 6 bytes of pixels, 2 of padding
  msg.data = {10, 20, 30, 40, 50, 60, 99, 99};
  const cv::Mat bgr = ToBgrMat(msg);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 1), cv::Vec3b(60, 50, 40));
}

TEST(ImageConversionTest, MetreDepthBecomesMillimetresAndInvalidReadingsZero) {
  cv::Mat metres(1, 5, CV_32FC1);
  metres.at<float>(0, 0) = 0.5f;
  metres.at<float>(0, 1) = 1.25f;
  metres.at<float>(0, 2) = std::numeric_limits<float>::quiet_NaN();
  metres.at<float>(0, 3) = -1.0f;
  metres.at<float>(0, 4) = 70.0f;  // beyond 65.535 m
  const cv::Mat mm = ToDepthMat(ImageFromMat(metres, "32FC1", {}));
  ASSERT_EQ(mm.type(), CV_16UC1);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 0), 500);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 1), 1250);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 2), 0);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 3), 0);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 4), 0);
}

// A frame without one reading (every pixel NaN or inf) is refused with the
// reason, so the perception node reports it instead of seeing an empty scene.
TEST(ImageConversionTest, MetreDepthWithoutAFinitePixelIsRefused) {
  cv::Mat metres(2, 3, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  metres.at<float>(1, 2) = std::numeric_limits<float>::infinity();
  try {
    ToDepthMat(ImageFromMat(metres, "32FC1", {}));
    FAIL() << "an all-NaN depth image was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "data: no finite depth in any of the 3 x 2 pixels (all NaN or inf)");
  }
  metres.at<float>(0, 0) = 0.75f;  // one reading is a frame
  EXPECT_EQ(ToDepthMat(ImageFromMat(metres, "32FC1", {})).at<std::uint16_t>(0, 0), 750);
}

// Regression (fuzz_dds_sample, libFuzzer): a 0-pixel-wide image with no
// data passed Validate, and its decoding passed a null pointer to memcpy
// (undefined behaviour). An image without pixels is refused, naming the side.
TEST(ImageConversionTest, AnImageWithoutPixelsIsRefusedNamingTheSide) {
  Image msg;
  msg.encoding = "bgr8";
  msg.width = 0;
  msg.height = 2;
  msg.step = 0;
  EXPECT_EQ(Validate(msg).value_or(""), "width: 0: expected a whole number of pixels from 1 to 65536");
  EXPECT_EQ(ErrorOf([&] { ToBgrMat(msg); }), "width: 0: expected a whole number of pixels from 1 to 65536");
  msg.width = 3;
  msg.height = 0;
  msg.step = 9;
  EXPECT_EQ(Validate(msg).value_or(""), "height: 0: expected a whole number of pixels from 1 to 65536");
  msg.height = 70000;
  EXPECT_EQ(Validate(msg).value_or(""), "height: 70000: expected a whole number of pixels from 1 to 65536");
  msg.height = 1;
  msg.data.assign(9, 0);
  EXPECT_EQ(Validate(msg), std::nullopt);
  EXPECT_EQ(ToBgrMat(msg).cols, 3);
}

TEST(ImageConversionTest, BigEndianMillimetreDepthIsSwapped) {
  Image msg;
  msg.width = 2;
  msg.height = 1;
  msg.encoding = "16UC1";
  msg.is_bigendian = 1;
  msg.step = 4;
  msg.data = {0x03, 0xe8, 0x12, 0x34};  // 1000 mm, 4660 mm, big-endian
  const cv::Mat mm = ToDepthMat(msg);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 0), 1000);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 1), 0x1234);
}

TEST(ImageConversionTest, MismatchedEncodingsAreNamed) {
  const cv::Mat depth(2, 2, CV_16UC1, cv::Scalar(1000));
  EXPECT_EQ(ErrorOf([&] { ImageFromMat(depth, "bgr8", {}); }),
            "encoding: \"bgr8\": expected a CV_8UC3 image (got CV_16UC1)");
  EXPECT_THAT(ErrorOf([&] { ImageFromMat(depth, "yuv422", {}); }), HasSubstr("encoding: \"yuv422\": expected bgr8"));
  const Image depth_msg = ImageFromMat(depth, "16UC1", {});
  EXPECT_EQ(ErrorOf([&] { ToBgrMat(depth_msg); }),
            "encoding: \"16UC1\": expected a colour encoding (bgr8, rgb8, bgra8, rgba8, mono8)");
  Image truncated = depth_msg;
  truncated.data.pop_back();
  EXPECT_THAT(ErrorOf([&] { ToDepthMat(truncated); }), HasSubstr("data: 7 bytes: expected height × step"));
}

TEST(CameraInfoConversionTest, IntrinsicsRoundTrip) {
  const perception::Intrinsics K = perception::KinectIntrinsics();
  const CameraInfo info = CameraInfoFromIntrinsics(K, {Time{3, 4}, "camera_optical"});
  EXPECT_EQ(Validate(info), std::nullopt);
  EXPECT_EQ(info.k[0], K.fx);
  EXPECT_EQ(info.k[2], K.cx);
  EXPECT_EQ(info.p[6], K.cy);
  const perception::Intrinsics back = IntrinsicsFromCameraInfo(info);
  EXPECT_EQ(back.width, K.width);
  EXPECT_EQ(back.height, K.height);
  EXPECT_EQ(back.fx, K.fx);
  EXPECT_EQ(back.fy, K.fy);
  EXPECT_EQ(back.cx, K.cx);
  EXPECT_EQ(back.cy, K.cy);
  EXPECT_EQ(back.depth_scale, 0.001);
}

TEST(CameraInfoConversionTest, UncalibratedOrMalformedCameraInfoIsNamed) {
  CameraInfo info = CameraInfoFromIntrinsics(perception::KinectIntrinsics(), {});
  info.k[0] = 0.0;
  EXPECT_EQ(ErrorOf([&] { IntrinsicsFromCameraInfo(info); }), "k[0]: 0: expected fx > 0 (an uncalibrated camera)");
  info = CameraInfoFromIntrinsics(perception::KinectIntrinsics(), {});
  info.d.pop_back();
  EXPECT_EQ(ErrorOf([&] { IntrinsicsFromCameraInfo(info); }), "d: 4 coefficients: expected 5 for \"plumb_bob\"");
}

}  // namespace
}  // namespace gkplan::dds
