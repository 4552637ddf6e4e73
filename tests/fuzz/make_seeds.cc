// SPDX-License-Identifier: Apache-2.0
// Writes the seed corpora of tests/fuzz/corpus from real inputs:
//   fuzz_make_seeds RECORDED_DIR DATA_DIR CORPUS_DIR
// - plan_request, update_belief, simulate: every recorded request of
//   RECORDED_DIR (tests/integration/recorded), sorted by the rpc its
//   response names, as the JSON file and as the binary wire format;
// - world: the world of every bundled scenario (seed 0), JSON and binary;
// - perception_frame: small crops (so one execution stays fast) of the real
//   images of DATA_DIR (tests/data: the AprilTag JPEG, the Kinect RGB and
//   depth TIFFs) re-encoded as JPEG, PNG and TIFF, the Kinect intrinsics XML,
//   a JSON intrinsics file, and the first 40 points of the PCL plane PCD,
//   each behind the loader's selector byte (fuzz_perception_frame.cc).
#include <google/protobuf/struct.pb.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/scenarios/scenarios.h"
#include "core/scenarios/world.h"
#include "proto/convert/convert.h"
#include "proto/convert/world.h"

namespace fs = std::filesystem;
using namespace gkplan;

namespace {

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void Write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  std::cout << path.string() << " (" << bytes.size() << " bytes)\n";
}

template <typename Message>
void WriteRequest(const fs::path& dir, const std::string& stem, const std::string& json) {
  Message msg;
  convert::ParseJson(json, &msg, stem);
  Write(dir / (stem + ".json"), json);
  Write(dir / (stem + ".bin"), msg.SerializeAsString());
}

std::string Encode(const cv::Mat& image, const std::string& ext) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(ext, image, bytes)) throw std::runtime_error("cannot encode " + ext);
  return std::string(bytes.begin(), bytes.end());
}

/// Appends the bytes of `v` (native byte order, as fuzz::ByteReader reads them).
template <typename T>
void Put(std::string& out, T v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
/// A dds::Header as fuzz_dds_sample reads it: sec, nanosec, frame_id.
std::string DdsHeader(const std::string& frame) {
  std::string out;
  Put<std::int32_t>(out, 1700000000);
  Put<std::uint32_t>(out, 5000);
  Put<std::uint8_t>(out, static_cast<std::uint8_t>(frame.size()));
  return out + frame;
}

/// The loader selector byte of fuzz_perception_frame followed by `bytes`.
std::string Frame(char selector, const std::string& bytes) { return std::string(1, selector) + bytes; }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: fuzz_make_seeds RECORDED_DIR DATA_DIR CORPUS_DIR\n";
    return 2;
  }
  const fs::path recorded = argv[1], data = argv[2], corpus = argv[3];
  std::vector<fs::path> requests;
  for (const auto& entry : fs::directory_iterator(recorded)) {
    const std::string name = entry.path().filename().string();
    if (name.size() > 13 && name.ends_with(".request.json")) requests.push_back(entry.path());
  }
  std::sort(requests.begin(), requests.end());
  for (const auto& path : requests) {
    const std::string file = path.filename().string();
    const std::string stem = file.substr(0, file.size() - 13);
    google::protobuf::Struct response;
    convert::ParseJson(Read(path.parent_path() / (stem + ".response.json")), &response, stem);
    const std::string rpc = response.fields().at("rpc").string_value();
    const std::string json = Read(path);
    if (rpc == "Plan") WriteRequest<v1::PlanRequest>(corpus / "plan_request", stem, json);
    if (rpc == "UpdateBelief") WriteRequest<v1::UpdateBeliefRequest>(corpus / "update_belief", stem, json);
    if (rpc == "Simulate") WriteRequest<v1::SimulateRequest>(corpus / "simulate", stem, json);
  }
  for (const std::string& name : ScenarioNames()) {
    const v1::World world = convert::WorldToProto(MakeWorld(MakeScenario(name)));
    Write(corpus / "world" / (name + ".json"), convert::ToJson(world));
    Write(corpus / "world" / (name + ".bin"), world.SerializeAsString());
  }

  const fs::path frames = corpus / "perception_frame";
  const cv::Mat tag = cv::imread((data / "apriltag/34085369442_304b6bafd9_c.jpg").string(), cv::IMREAD_COLOR);
  const fs::path kinect = data / "pcl/kinect_laptop";
  const cv::Mat rgb = cv::imread((kinect / "frame_20121214T142255.814212_rgb.tiff").string(), cv::IMREAD_COLOR);
  const cv::Mat depth = cv::imread((kinect / "frame_20121214T142255.814212_depth.tiff").string(), cv::IMREAD_ANYDEPTH);
  if (tag.empty() || rgb.empty() || depth.empty()) {
    std::cerr << "fuzz_make_seeds: cannot read the images of " << data.string() << "\n";
    return 1;
  }
  const cv::Mat tag_crop = tag(cv::Rect(tag.cols / 2 - 24, tag.rows / 2 - 16, 48, 32)).clone();
  const cv::Mat rgb_crop = rgb(cv::Rect(rgb.cols / 2 - 16, rgb.rows / 2 - 12, 32, 24)).clone();
  const cv::Mat depth_crop = depth(cv::Rect(depth.cols / 2 - 16, depth.rows / 2 - 12, 32, 24)).clone();
  Write(frames / "color-tag.jpg", Frame(0, Encode(tag_crop, ".jpg")));
  Write(frames / "color-tag.png", Frame(0, Encode(tag_crop, ".png")));
  Write(frames / "color-kinect.tiff", Frame(0, Encode(rgb_crop, ".tiff")));
  Write(frames / "depth-kinect.tiff", Frame(1, Encode(depth_crop, ".tiff")));
  Write(frames / "depth-kinect.png", Frame(1, Encode(depth_crop, ".png")));
  Write(frames / "intrinsics-kinect.xml", Frame(2, Read(kinect / "frame_20121214T142255.814212.xml")));
  Write(frames / "intrinsics.json",
        Frame(2, "{\"fx\": 525, \"fy\": 525, \"cx\": 319.5, \"cy\": 239.5, \"depthScale\": 0.001, "
                 "\"width\": 640, \"height\": 480}\n"));
  std::istringstream pcd(Read(data / "pcl/sac_plane_test.pcd"));
  std::ostringstream head;
  std::string line;
  int points = 0;
  while (std::getline(pcd, line) && points < 40) {
    if (line.rfind("WIDTH", 0) == 0) line = "WIDTH 40";
    if (line.rfind("POINTS", 0) == 0) line = "POINTS 40";
    const bool body = !line.empty() && (std::isdigit(static_cast<unsigned char>(line[0])) != 0 || line[0] == '-');
    if (body) ++points;
    head << line << "\n";
  }
  Write(frames / "plane-40.pcd", Frame(3, head.str()));

  // fuzz_dds_sample: a selector byte (0 CandidateSet, 1 Image, 2 CameraInfo,
  // 3 Observation) and the fields in the order the target reads them.
  const fs::path samples = corpus / "dds_sample";
  for (const std::string& name : {std::string("cabinet"), std::string("maybe-locked-cabinet")}) {
    std::string set = Frame(0, DdsHeader("base"));
    Put<std::uint64_t>(set, 3);
    Put<std::uint8_t>(set, 1);  // names and prior from the problem
    Put<std::uint8_t>(set, 0);
    Write(samples / ("candidates-" + name + ".bin"), set + convert::ToProto(MakeScenario(name).problem).SerializeAsString());
  }
  const cv::Mat small = rgb_crop(cv::Rect(0, 0, 4, 4)).clone();
  std::string colour = Frame(1, DdsHeader("camera"));
  Put<std::uint8_t>(colour, 4);
  Put<std::uint8_t>(colour, 4);
  Put<std::uint8_t>(colour, 0);  // bgr8
  Put<std::uint8_t>(colour, 0);
  Put<std::uint16_t>(colour, 0x8000);  // step = width x bytes per pixel
  Write(samples / "image-bgr8.bin", colour + std::string(reinterpret_cast<const char*>(small.data), 48));
  const cv::Mat small_depth = depth_crop(cv::Rect(0, 0, 4, 4)).clone();
  std::string depth16 = Frame(1, DdsHeader("camera"));
  Put<std::uint8_t>(depth16, 4);
  Put<std::uint8_t>(depth16, 4);
  Put<std::uint8_t>(depth16, 5);  // 16UC1
  Put<std::uint8_t>(depth16, 0);
  Put<std::uint16_t>(depth16, 8);
  Write(samples / "image-16UC1.bin", depth16 + std::string(reinterpret_cast<const char*>(small_depth.data), 32));
  std::string info = Frame(2, DdsHeader("camera"));
  Put<std::uint16_t>(info, 480);
  Put<std::uint16_t>(info, 640);
  Put<std::uint8_t>(info, 9);
  info += "plumb_bob";
  Put<std::uint8_t>(info, 5);
  for (int k = 0; k < 5; ++k) Put<double>(info, 0.0);
  for (const double v : {525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0}) Put<double>(info, v);
  for (const double v : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) Put<double>(info, v);
  for (const double v : {525.0, 0.0, 319.5, 0.0, 0.0, 525.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0}) Put<double>(info, v);
  Write(samples / "camera-info.bin", info);
  std::string obs = Frame(3, DdsHeader("base"));
  Put<std::uint8_t>(obs, 2);
  for (int k = 0; k < 2; ++k) {
    const std::string id = "tag" + std::to_string(k);
    Put<std::uint8_t>(obs, static_cast<std::uint8_t>(id.size()));
    obs += id;
    Put<std::int32_t>(obs, k);
    for (const double v : {0.6, 0.1 * k, 0.4, 0.5, 0.5, 0.5, 0.5}) Put<double>(obs, v);
    for (int d = 0; d < 6; ++d) Put<float>(obs, 1e-4f);
    Put<std::uint8_t>(obs, 1);
  }
  Write(samples / "observation.bin", obs);
  return 0;
}
