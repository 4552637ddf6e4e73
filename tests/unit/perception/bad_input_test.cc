// SPDX-License-Identifier: Apache-2.0
// Bad and empty inputs: each fails with a message that names the input and
// what was expected, or gives an empty result — never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "perception/io.h"
#include "perception/markers.h"
#include "perception/pipeline.h"
#include "perception/planes.h"
#include "tests/unit/error_of.h"

namespace gkplan::perception {
namespace {

using ::gkplan::testing::ErrorOf;

std::string WriteFile(const std::string& name, const std::string& bytes) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(BadInput, MissingImageFileNamesThePath) {
  EXPECT_EQ(ErrorOf([] { LoadColor("/nonexistent/x.png"); }), "/nonexistent/x.png: cannot open file");
}

TEST(BadInput, GarbageBytesAreNotAnImage) {
  const std::string path = WriteFile("garbage.png", "this is not a PNG at all \x01\x02\x03");
  EXPECT_EQ(ErrorOf([&] { LoadColor(path); }), path + ": not a decodable image, expected PNG, JPEG or TIFF");
}

TEST(BadInput, EmptyFileIsNotAnImage) {
  const std::string path = WriteFile("empty.png", "");
  EXPECT_EQ(ErrorOf([&] { LoadDepth(path); }), path + ": empty file, expected a PNG, JPEG or TIFF image");
}

TEST(BadInput, EightBitDepthIsRejectedWithItsType) {
  const std::string path = ::testing::TempDir() + "/depth8.png";
  cv::imwrite(path, cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_EQ(ErrorOf([&] { LoadDepth(path); }),
            path + ": depth image of type 8UC3, expected 16UC1 (16-bit single channel, depth units, 0 = no reading)");
}

TEST(BadInput, IntrinsicsWithoutFyNameTheField) {
  const std::string path = WriteFile("k_nofy.json", R"({"fx": 525, "cx": 320, "cy": 240})");
  EXPECT_EQ(ErrorOf([&] { LoadIntrinsics(path); }),
            path + ": missing field \"fy\" (expected fx, fy, cx, cy [px], optional depthScale [m/unit], width, height [px])");
}

TEST(BadInput, NegativeFocalLengthIsRejected) {
  const std::string path = WriteFile("k_neg.json", R"({"fx": -1, "fy": 525, "cx": 320, "cy": 240})");
  EXPECT_EQ(ErrorOf([&] { LoadIntrinsics(path); }), path + ": fx: -1, expected a positive number");
}

TEST(BadInput, IntrinsicsThatAreNeitherJsonNorXml) {
  const std::string path = WriteFile("k_garbage.txt", "fx=525");
  EXPECT_EQ(ErrorOf([&] { LoadIntrinsics(path); }),
            path + ": neither JSON ({\"fx\": ...}) nor PCL grabber XML (<depth>...)");
}

TEST(BadInput, GrabberXmlWithoutFocalLength) {
  const std::string path = WriteFile("k_bad.xml", "<depth><focal_length_y>525</focal_length_y></depth>");
  EXPECT_EQ(ErrorOf([&] { LoadIntrinsics(path); }), path + ": missing <focal_length_x>");
}

TEST(BadInput, GrabberXmlWithANonNumericTag) {
  const std::string path = WriteFile(
      "k_nan.xml", "<depth><focal_length_x>525</focal_length_x><focal_length_y>5x</focal_length_y></depth>");
  EXPECT_EQ(ErrorOf([&] { LoadIntrinsics(path); }), path + ": <focal_length_y> is not a number (\"5x\")");
}

TEST(BadInput, GrabberXmlWithoutDepthOrRgbBlock) {
  const std::string path = WriteFile("k_noblock.xml", "<camera><focal_length_x>525</focal_length_x></camera>");
  EXPECT_EQ(ErrorOf([&] { LoadIntrinsics(path); }),
            path + ": XML without a <depth> or <rgb> block (expected PCL grabber intrinsics)");
}

TEST(BadInput, GrabberXmlThatIsNotWellFormedNamesTheLine) {
  const std::string path = WriteFile("k_broken.xml", "<depth>\n<focal_length_x>525</focal_length_x>\n<focal_length_y 525");
  const std::string message = ErrorOf([&] { LoadIntrinsics(path); });
  EXPECT_EQ(message, path + ": line 3: not well-formed XML (expected =), expected PCL grabber intrinsics");
}

TEST(BadInput, GrabberXmlWithZeroFocalLength) {
  const std::string path = WriteFile(
      "k_zero.xml", "<depth><focal_length_x>0</focal_length_x><focal_length_y>525</focal_length_y></depth>");
  EXPECT_EQ(ErrorOf([&] { LoadIntrinsics(path); }), path + ": focal_length_x: 0, expected a positive number");
}

TEST(BadInput, GrabberXmlWithoutDepthBlockUsesRgbAndTheDefaultScale) {
  const std::string path = WriteFile("k_rgb.xml",
                                     "<?xml version=\"1.0\"?>\n<rgb>\n <focal_length_x> 520.5 </focal_length_x>\n"
                                     " <focal_length_y>521</focal_length_y>\n <principal_point_x>318</principal_point_x>\n"
                                     " <principal_point_y>241.5</principal_point_y>\n</rgb>\n");
  const Intrinsics K = LoadIntrinsics(path);
  EXPECT_EQ(K.fx, 520.5);
  EXPECT_EQ(K.fy, 521.0);
  EXPECT_EQ(K.cx, 318.0);
  EXPECT_EQ(K.cy, 241.5);
  EXPECT_EQ(K.depth_scale, 0.001);
}

TEST(BadInput, GrabberXmlPrefersTheDepthBlock) {
  const std::string path = WriteFile(
      "k_both.xml",
      "<rgb><focal_length_x>1</focal_length_x><focal_length_y>1</focal_length_y><principal_point_x>1"
      "</principal_point_x><principal_point_y>1</principal_point_y></rgb>"
      "<depth><focal_length_x>570</focal_length_x><focal_length_y>571</focal_length_y><principal_point_x>320"
      "</principal_point_x><principal_point_y>240</principal_point_y>"
      "<z_multiplication_factor>0.0001</z_multiplication_factor></depth>");
  const Intrinsics K = LoadIntrinsics(path);
  EXPECT_EQ(K.fx, 570.0);
  EXPECT_EQ(K.fy, 571.0);
  EXPECT_EQ(K.depth_scale, 0.0001);
}

TEST(BadInput, JsonIntrinsicsLoad) {
  const std::string path = WriteFile("k.json", R"({"fx": 500, "fy": 501, "cx": 319.5, "cy": 239.5, "depthScale": 0.0001})");
  const Intrinsics K = LoadIntrinsics(path);
  EXPECT_EQ(K.fx, 500.0);
  EXPECT_EQ(K.fy, 501.0);
  EXPECT_EQ(K.depth_scale, 0.0001);
  EXPECT_EQ(K.width, 640);
}

TEST(BadInput, DepthOfAnotherSizeIsRejected) {
  const cv::Mat color(480, 640, CV_8UC3, cv::Scalar::all(128));
  const cv::Mat depth(240, 320, CV_16UC1, cv::Scalar(1000));
  EXPECT_EQ(ErrorOf([&] { CheckFrame(color, depth, Intrinsics{}); }),
            "depth: size 320x240 differs from color 640x480, expected a registered frame of the same size");
}

TEST(BadInput, FrameOfAnotherSizeThanTheIntrinsics) {
  const cv::Mat color(240, 320, CV_8UC3, cv::Scalar::all(128));
  const cv::Mat depth(240, 320, CV_16UC1, cv::Scalar(1000));
  EXPECT_EQ(ErrorOf([&] { CheckFrame(color, depth, Intrinsics{}); }),
            "color: size 320x240, expected 640x480 as the intrinsics say");
}

TEST(BadInput, EmptyImageHasNoMarkersToDetect) {
  EXPECT_EQ(ErrorOf([] { DetectMarkers(cv::Mat(), MarkerOptions{}); }),
            "image: empty, expected an 8-bit grey or colour image");
}

TEST(BadInput, UnknownFamilyListsTheKnownOnes) {
  MarkerOptions o;
  o.family = "tag99h1";
  EXPECT_EQ(ErrorOf([&] { DetectMarkers(cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)), o); }),
            "family: unknown tag family \"tag99h1\", expected one of tag36h11 tag25h9 tag16h5 tagCircle21h7 "
            "tagStandard41h12");
}

TEST(BadInput, NonPositiveTagSize) {
  MarkerOptions o;
  o.tag_size = 0.0;
  EXPECT_EQ(ErrorOf([&] { DetectMarkers(cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)), o); }),
            "tag_size: 0 m, expected > 0");
}

TEST(BadInput, GarbagePcdIsRejected) {
  const std::string path = WriteFile("garbage.pcd", "not a point cloud");
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(path); }), path + ": not a readable PCD file with x, y, z fields");
}

// A PCD header whose sizes PCL would allocate before reading a point (fuzz finding:
// SIZE 18446744073709551615 ended in std::bad_alloc) is rejected by its numbers.
std::string PcdHeader(const std::string& size, const std::string& count, const std::string& points,
                      const std::string& data) {
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE " + size + "\nTYPE F F F\nCOUNT " + count +
         "\nWIDTH " + points + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + points + "\nDATA " + data +
         "\n0 0 1\n0 1 1\n";
}

TEST(BadInput, PcdWithAHugeValueSizeIsRejectedBeforeAnyAllocation) {
  const std::string path = WriteFile("huge-size.pcd", PcdHeader("4 18446744073709551615 4", "1 1 1", "2", "ascii"));
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(path); }),
            path + ": line 4: SIZE \"18446744073709551615\": expected 1, 2, 4 or 8 bytes per value");
  const std::string three = WriteFile("size-3.pcd", PcdHeader("4 3 4", "1 1 1", "2", "ascii"));
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(three); }), three + ": line 4: SIZE \"3\": expected 1, 2, 4 or 8 bytes per value");
}

TEST(BadInput, PcdWithAHugeCountIsRejected) {
  const std::string path = WriteFile("huge-count.pcd", PcdHeader("4 4 4", "1 99999999 1", "2", "ascii"));
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(path); }),
            path + ": line 6: COUNT \"99999999\": expected 1 to 65536 values per field");
}

TEST(BadInput, PcdDeclaringMorePointsThanTheFileHoldsIsRejected) {
  const std::string ascii = WriteFile("many-ascii.pcd", PcdHeader("4 4 4", "1 1 1", "4000000000", "ascii"));
  const auto bytes = std::to_string(std::filesystem::file_size(ascii));
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(ascii); }),
            ascii + ": POINTS 4000000000 of 12 bytes each (DATA ascii): more than the file's " + bytes + " bytes can hold");
  const std::string binary = WriteFile("many-binary.pcd", PcdHeader("4 4 4", "1 1 1", "100", "binary"));
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(binary); }),
            binary + ": POINTS 100 of 12 bytes each (DATA binary): more than the file's " +
                std::to_string(std::filesystem::file_size(binary)) + " bytes can hold");
  const std::string sizes = WriteFile("sizes.pcd", PcdHeader("4 4", "1 1 1", "2", "ascii"));
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(sizes); }), sizes + ": SIZE has 2 values, expected one per FIELDS entry (3)");
}

TEST(BadInput, PcdWithoutTypesOrWithAnUnknownDataFormatIsRejected) {
  std::string header = PcdHeader("4 4 4", "1 1 1", "2", "ascii");
  const std::string no_type = WriteFile("no-type.pcd", header.replace(header.find("TYPE F F F"), 10, "TYPE F F"));
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(no_type); }), no_type + ": TYPE has 2 values, expected one per FIELDS entry (3)");
  const std::string data_f = WriteFile("data-f.pcd", PcdHeader("4 4 4", "1 1 1", "2", "F F F"));
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(data_f); }),
            data_f + ": line 11: DATA \"F\": expected ascii, binary or binary_compressed");
  const std::string no_z = WriteFile("no-z.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nDATA ascii\n0 0\n");
  EXPECT_EQ(ErrorOf([&] { LoadPcdPoints(no_z); }), no_z + ": not a readable PCD file with x, y, z fields");
}

TEST(BadInput, AnEmptyPcdHasNoPoints) {
  const std::string path = WriteFile("empty.pcd", PcdHeader("4 4 4", "1 1 1", "0", "ascii"));
  EXPECT_TRUE(LoadPcdPoints(path).empty());
}

TEST(BadInput, AWellFormedSmallPcdStillLoads) {
  const std::string path = WriteFile("two.pcd", PcdHeader("4 4 4", "1 1 1", "2", "ascii"));
  const auto points = LoadPcdPoints(path);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_FLOAT_EQ(points[1].y(), 1.0f);
  EXPECT_FLOAT_EQ(points[1].z(), 1.0f);
}

TEST(EmptyInput, BlankFrameGivesNoMarkersNoPlanesNoCandidates) {
  const cv::Mat color(480, 640, CV_8UC3, cv::Scalar::all(128));
  const cv::Mat depth = cv::Mat::zeros(480, 640, CV_16UC1);
  GraspInput g;
  g.p_C = Eigen::Vector3d(0, 0, 1);
  const PerceptionResult r = RunPipeline(color, depth, Intrinsics{}, g);
  EXPECT_TRUE(r.markers.empty());
  EXPECT_TRUE(r.segments.empty());
  EXPECT_TRUE(r.problem.candidates.empty());
  ASSERT_EQ(r.problem.vertices.size(), 1u);
  EXPECT_EQ(r.problem.vertices[0].id, "grasp");
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_EQ(r.warnings[0], "no markers found: no vertices to build mechanisms on");
  EXPECT_EQ(r.warnings[1], "no rectangles found: no axes to propose");
}

TEST(EmptyInput, GraspPixelWithoutDepth) {
  const cv::Mat color(480, 640, CV_8UC3, cv::Scalar::all(128));
  const cv::Mat depth = cv::Mat::zeros(480, 640, CV_16UC1);
  GraspInput g;
  g.pixel = Eigen::Vector2d(100, 100);
  EXPECT_EQ(ErrorOf([&] { RunPipeline(color, depth, Intrinsics{}, g); }),
            "grasp pixel (100, 100): no valid depth within 2 px, expected a pixel on a surface");
}

TEST(EmptyInput, GraspNeedsExactlyOneOfPointAndPixel) {
  const cv::Mat color(480, 640, CV_8UC3, cv::Scalar::all(128));
  const cv::Mat depth = cv::Mat::zeros(480, 640, CV_16UC1);
  EXPECT_EQ(ErrorOf([&] { RunPipeline(color, depth, Intrinsics{}, GraspInput{}); }),
            "grasp: expected exactly one of a point (X,Y,Z) or a pixel (U,V)");
}

}  // namespace
}  // namespace gkplan::perception
