// SPDX-License-Identifier: Apache-2.0
#include "perception/io.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/gkgraph/types.h"

namespace gkplan::perception {
namespace {

std::string TypeName(int type) {
  const int depth = CV_MAT_DEPTH(type);
  const char* names[] = {"8U", "8S", "16U", "16S", "32S", "32F", "64F", "16F"};
  std::ostringstream os;
  os << names[depth & 7] << "C" << CV_MAT_CN(type);
  return os.str();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument(path + ": cannot open file");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

cv::Mat Decode(const std::string& path, int flags) {
  // Read the bytes ourselves so that a missing file and an undecodable one get
  // different messages (imread returns an empty Mat for both).
  const std::string bytes = ReadFile(path);
  if (bytes.empty()) throw InvalidArgument(path + ": empty file, expected a PNG, JPEG or TIFF image");
  cv::Mat image;
  try {
    image = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1,
                                 const_cast<char*>(bytes.data())),
                         flags);
  } catch (const cv::Exception& e) {
    throw InvalidArgument(path + ": not a decodable image (" + e.what() + ")");
  }
  if (image.empty()) throw InvalidArgument(path + ": not a decodable image, expected PNG, JPEG or TIFF");
  return image;
}

double Positive(double value, const std::string& where) {
  if (!std::isfinite(value) || value <= 0.0) {
    std::ostringstream os;
    os << where << ": " << value << ", expected a positive number";
    throw InvalidArgument(os.str());
  }
  return value;
}

// An image size [px]: a whole number from 1 to 65536. Positive() alone let
// 1e-320 through as 0 and 1e300 into an undefined int conversion (found by
// tests/fuzz/fuzz_perception_frame).
int Pixels(double value, const std::string& where) {
  if (!std::isfinite(value) || value < 1.0 || value > 65536.0 || value != std::floor(value)) {
    std::ostringstream os;
    os << where << ": " << value << ", expected a whole number of pixels from 1 to 65536";
    throw InvalidArgument(os.str());
  }
  return static_cast<int>(value);
}

Intrinsics FromJson(const std::string& text, const std::string& path) {
  google::protobuf::Struct root;
  const auto status = google::protobuf::util::JsonStringToMessage(text, &root);
  if (!status.ok()) throw InvalidArgument(path + ": not a JSON object (" + std::string(status.message()) + ")");
  const auto& f = root.fields();
  auto number = [&](const std::string& name, const std::string& alt, std::optional<double> fallback) {
    auto it = f.find(name);
    if (it == f.end() && !alt.empty()) it = f.find(alt);
    if (it == f.end()) {
      if (fallback) return *fallback;
      throw InvalidArgument(path + ": missing field \"" + name + "\" (expected fx, fy, cx, cy [px], optional depthScale [m/unit], width, height [px])");
    }
    if (it->second.kind_case() != google::protobuf::Value::kNumberValue) {
      throw InvalidArgument(path + ": field \"" + name + "\" is not a number");
    }
    return it->second.number_value();
  };
  Intrinsics K;
  K.fx = Positive(number("fx", "", std::nullopt), path + ": fx");
  K.fy = Positive(number("fy", "", std::nullopt), path + ": fy");
  K.cx = number("cx", "", std::nullopt);
  K.cy = number("cy", "", std::nullopt);
  K.depth_scale = Positive(number("depthScale", "depth_scale", 0.001), path + ": depthScale");
  K.width = Pixels(number("width", "", 640.0), path + ": width");
  K.height = Pixels(number("height", "", 480.0), path + ": height");
  return K;
}

/// The first element named `name` in `tree`, searched depth-first.
const boost::property_tree::ptree* FindBlock(const boost::property_tree::ptree& tree, const std::string& name) {
  for (const auto& [key, child] : tree) {
    if (key == name) return &child;
  }
  for (const auto& [key, child] : tree) {
    if (key == "<xmlattr>" || key == "<xmlcomment>") continue;
    if (const auto* found = FindBlock(child, name)) return found;
  }
  return nullptr;
}

// PCL's grabber writes an <rgb> and a <depth> element side by side (two
// top-level elements, which Boost.PropertyTree's XML reader accepts).
Intrinsics FromPclXml(const std::string& text, const std::string& path) {
  namespace pt = boost::property_tree;
  pt::ptree tree;
  try {
    std::istringstream in(text);
    pt::read_xml(in, tree, pt::xml_parser::trim_whitespace);
  } catch (const pt::xml_parser_error& e) {
    throw InvalidArgument(path + ": line " + std::to_string(e.line()) + ": not well-formed XML (" + e.message() +
                          "), expected PCL grabber intrinsics");
  }
  const pt::ptree* body = FindBlock(tree, "depth");
  if (body == nullptr) body = FindBlock(tree, "rgb");
  if (body == nullptr) {
    throw InvalidArgument(path + ": XML without a <depth> or <rgb> block (expected PCL grabber intrinsics)");
  }
  auto number = [&](const std::string& tag, std::optional<double> fallback) {
    const auto child = body->get_child_optional(tag);
    if (!child) {
      if (fallback) return *fallback;
      throw InvalidArgument(path + ": missing <" + tag + ">");
    }
    const std::string s = child->data();
    try {
      std::size_t used = 0;
      const double v = std::stod(s, &used);
      if (used != s.size()) throw std::invalid_argument(s);
      return v;
    } catch (const std::exception&) {
      throw InvalidArgument(path + ": <" + tag + "> is not a number (\"" + s + "\")");
    }
  };
  Intrinsics K;
  K.fx = Positive(number("focal_length_x", std::nullopt), path + ": focal_length_x");
  K.fy = Positive(number("focal_length_y", std::nullopt), path + ": focal_length_y");
  K.cx = number("principal_point_x", std::nullopt);
  K.cy = number("principal_point_y", std::nullopt);
  K.depth_scale = Positive(number("z_multiplication_factor", 0.001), path + ": z_multiplication_factor");
  return K;
}

}  // namespace

cv::Mat LoadColor(const std::string& path) {
  cv::Mat image = Decode(path, cv::IMREAD_COLOR);
  if (image.type() != CV_8UC3) {
    throw InvalidArgument(path + ": colour image of type " + TypeName(image.type()) + ", expected 8-bit");
  }
  return image;
}

cv::Mat LoadDepth(const std::string& path) {
  cv::Mat image = Decode(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (image.type() != CV_16UC1) {
    throw InvalidArgument(path + ": depth image of type " + TypeName(image.type()) +
                          ", expected 16UC1 (16-bit single channel, depth units, 0 = no reading)");
  }
  return image;
}

Intrinsics LoadIntrinsics(const std::string& path) {
  const std::string text = ReadFile(path);
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) throw InvalidArgument(path + ": empty intrinsics file");
  if (text[first] == '<') return FromPclXml(text, path);
  if (text[first] == '{') return FromJson(text, path);
  throw InvalidArgument(path + ": neither JSON ({\"fx\": ...}) nor PCL grabber XML (<depth>...)");
}

void CheckFrame(const cv::Mat& color, const cv::Mat& depth, const Intrinsics& K) {
  auto size = [](const cv::Mat& m) {
    std::ostringstream os;
    os << m.cols << "x" << m.rows;
    return os.str();
  };
  std::ostringstream expected;
  expected << K.width << "x" << K.height;
  if (color.empty()) throw InvalidArgument("color: empty image");
  if (color.type() != CV_8UC3 && color.type() != CV_8UC1) {
    throw InvalidArgument("color: type " + TypeName(color.type()) + ", expected 8UC3 or 8UC1");
  }
  if (depth.empty()) throw InvalidArgument("depth: empty image");
  if (depth.type() != CV_16UC1) {
    throw InvalidArgument("depth: type " + TypeName(depth.type()) + ", expected 16UC1");
  }
  if (color.size() != depth.size()) {
    throw InvalidArgument("depth: size " + size(depth) + " differs from color " + size(color) +
                          ", expected a registered frame of the same size");
  }
  if (color.cols != K.width || color.rows != K.height) {
    throw InvalidArgument("color: size " + size(color) + ", expected " + expected.str() +
                          " as the intrinsics say");
  }
}

}  // namespace gkplan::perception
