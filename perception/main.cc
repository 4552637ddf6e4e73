// SPDX-License-Identifier: Apache-2.0
// gkplan-perception: `markers` prints AprilTag detections; `problem` runs the
// whole pipeline of docs/design.md §7 and writes a PlanRequest for `gkplan plan`.
#include <google/protobuf/struct.pb.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/planner.h"
#include "perception/io.h"
#include "perception/markers.h"
#include "perception/pipeline.h"
#include "proto/convert/convert.h"

namespace {

using gkplan::InvalidArgument;
namespace gp = gkplan::perception;
using google::protobuf::ListValue;
using google::protobuf::Struct;
using google::protobuf::Value;

/// "a,b[,c]" with exactly `n` finite numbers.
Eigen::VectorXd ParseList(const std::string& text, int n, const std::string& flag) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InvalidArgument(flag + ": \"" + text + "\" is not a list of numbers");
    }
  }
  if (static_cast<int>(values.size()) != n) {
    throw InvalidArgument(flag + ": \"" + text + "\" has " + std::to_string(values.size()) + " numbers, expected " +
                          std::to_string(n));
  }
  return Eigen::Map<Eigen::VectorXd>(values.data(), n);
}

/// X_WC from "x,y,z,qw,qx,qy,qz" [m]: the camera's pose in the world.
Eigen::Isometry3d ParseCameraPose(const std::string& text) {
  const Eigen::VectorXd v = ParseList(text, 7, "--camera-pose");
  Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
  const double norm = q.norm();
  // Hand-typed quaternions carry a few digits: accept them near unit length.
  if (std::abs(norm - 1.0) > 1e-3) {
    std::ostringstream msg;
    msg << "--camera-pose: quaternion (qw, qx, qy, qz) = (" << v[3] << ", " << v[4] << ", " << v[5] << ", " << v[6]
        << ") is not a unit quaternion (|q| = " << norm << ")";
    throw InvalidArgument(msg.str());
  }
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = q.normalized().toRotationMatrix();
  X_WC.translation() = v.head<3>();
  return X_WC;
}

Value Number(double x) {
  Value v;
  v.set_number_value(x);
  return v;
}

Value Vector(std::initializer_list<double> xs) {
  Value v;
  for (double x : xs) *v.mutable_list_value()->add_values() = Number(x);
  return v;
}

int RunMarkers(const std::string& color_path, const std::string& intrinsics_path, const std::string& depth_path,
               const gp::MarkerOptions& options) {
  const cv::Mat color = gp::LoadColor(color_path);
  std::optional<gp::Intrinsics> K;
  if (!intrinsics_path.empty()) K = gp::LoadIntrinsics(intrinsics_path);
  cv::Mat depth;
  if (!depth_path.empty()) {
    if (!K) throw InvalidArgument("--depth: needs --intrinsics");
    depth = gp::LoadDepth(depth_path);
    gp::CheckFrame(color, depth, *K);
  }
  const auto found = gp::DetectMarkers(color, options, K ? &*K : nullptr, depth.empty() ? nullptr : &depth);
  Struct root;
  Value list;
  list.mutable_list_value();
  for (const auto& m : found) {
    Value item;
    auto& f = *item.mutable_struct_value()->mutable_fields();
    f["id"] = Number(m.id);
    f["hamming"] = Number(m.hamming);
    f["center"] = Vector({m.center.x(), m.center.y()});
    Value corners;
    for (const auto& c : m.corners) *corners.mutable_list_value()->add_values() = Vector({c.x(), c.y()});
    f["corners"] = corners;
    if (m.X_CM) {
      const Eigen::Quaterniond q(m.X_CM->linear());
      Value pose;
      auto& pf = *pose.mutable_struct_value()->mutable_fields();
      pf["position"] = Vector({m.X_CM->translation().x(), m.X_CM->translation().y(), m.X_CM->translation().z()});
      pf["orientation"] = Vector({q.w(), q.x(), q.y(), q.z()});
      f["pose"] = pose;
      f["depthRefined"].set_bool_value(m.depth_refined);
    }
    *list.mutable_list_value()->add_values() = item;
  }
  (*root.mutable_fields())["family"].set_string_value(options.family);
  (*root.mutable_fields())["tagSize"] = Number(options.tag_size);
  (*root.mutable_fields())["markers"] = list;
  std::cout << gkplan::convert::ToJson(root) << "\n";
  return 0;
}

struct ProblemArgs {
  std::string color, depth, intrinsics, grasp, grasp_pixel, camera_pose, out, overlay, request_id = "perception";
  double displacement = 0.3;
};

int RunProblem(const ProblemArgs& a, const gp::PipelineOptions& base) {
  const cv::Mat color = gp::LoadColor(a.color);
  const cv::Mat depth = gp::LoadDepth(a.depth);
  const gp::Intrinsics K = gp::LoadIntrinsics(a.intrinsics);
  gp::GraspInput grasp;
  if (!a.grasp.empty()) grasp.p_C = ParseList(a.grasp, 3, "--grasp");
  if (!a.grasp_pixel.empty()) grasp.pixel = ParseList(a.grasp_pixel, 2, "--grasp-pixel");
  gp::PipelineOptions options = base;
  options.displacement = a.displacement;
  if (!a.camera_pose.empty()) options.X_WC = ParseCameraPose(a.camera_pose);
  const gp::PerceptionResult r = gp::RunPipeline(color, depth, K, grasp, options);
  for (const auto& w : r.warnings) std::cerr << "gkplan-perception: warning: " << w << "\n";
  std::cerr << "gkplan-perception: " << r.markers.size() << " markers, " << r.segments.size() << " planes, "
            << r.rectangles.size() << " rectangles, " << r.axes.size() << " axes, " << r.problem.candidates.size()
            << " candidates\n";
  if (!a.overlay.empty() && !cv::imwrite(a.overlay, gp::DrawOverlay(color, K, r))) {
    throw InvalidArgument("--overlay: cannot write " + a.overlay);
  }
  if (r.problem.candidates.empty()) {
    std::cerr << "gkplan-perception: no candidate mechanisms; " << a.out << " not written\n";
    return 1;
  }
  gkplan::ValidateProblem(r.problem);  // never hand `gkplan plan` something it would reject
  gkplan::v1::PlanRequest request;
  *request.mutable_problem() = gkplan::convert::ToProto(r.problem);
  request.set_request_id(a.request_id);
  std::ofstream out(a.out);
  if (!out) throw InvalidArgument("--out: cannot write " + a.out);
  out << gkplan::convert::ToJson(request) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gkplan-perception: RGB-D frames to GK-Graph vertices and candidate mechanisms"};
  app.require_subcommand(1);
  gp::PipelineOptions options;

  std::string color, intrinsics, depth;
  CLI::App* markers = app.add_subcommand("markers", "detect AprilTags and print them as JSON");
  markers->add_option("--color", color, "colour image (PNG, JPEG, TIFF)")->required();
  markers->add_option("--intrinsics", intrinsics, "intrinsics (JSON or PCL grabber XML); adds poses");
  markers->add_option("--depth", depth, "16-bit depth image registered to --color; refines poses");
  markers->add_option("--tag-size", options.markers.tag_size, "edge of the black square [m]")->check(CLI::PositiveNumber);
  markers->add_option("--family", options.markers.family, "tag family")->check(CLI::IsMember(gp::MarkerFamilies()));

  ProblemArgs pa;
  CLI::App* problem = app.add_subcommand("problem", "run the whole pipeline and write a PlanRequest JSON");
  problem->add_option("--color", pa.color, "colour image")->required();
  problem->add_option("--depth", pa.depth, "16-bit depth image, registered to --color")->required();
  problem->add_option("--intrinsics", pa.intrinsics, "intrinsics (JSON or PCL grabber XML)")->required();
  auto* g1 = problem->add_option("--grasp", pa.grasp, "grasp point X,Y,Z in the camera frame [m]");
  auto* g2 = problem->add_option("--grasp-pixel", pa.grasp_pixel, "grasp pixel U,V [px]; its depth gives the point");
  g1->excludes(g2);
  problem->add_option("--displacement", pa.displacement, "goal: move the grasp this far [m]")
      ->check(CLI::PositiveNumber);
  problem->add_option("--camera-pose", pa.camera_pose,
                      "camera pose in the world X,Y,Z,QW,QX,QY,QZ [m] (X_WC); default: the problem is in the camera frame");
  problem->add_option("--out", pa.out, "PlanRequest JSON to write")->required();
  problem->add_option("--overlay", pa.overlay, "PNG with tags, planes, rectangles and axes drawn");
  problem->add_option("--request-id", pa.request_id, "request id written into the PlanRequest");
  problem->add_option("--tag-size", options.markers.tag_size, "edge of the black square [m]")->check(CLI::PositiveNumber);
  problem->add_option("--family", options.markers.family, "tag family")->check(CLI::IsMember(gp::MarkerFamilies()));
  problem->add_option("--alpha", options.candidates.alpha, "min-cut distance weight [1/m]");
  problem->add_option("--beta", options.candidates.beta, "min-cut kinematic weight");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*markers) return RunMarkers(color, intrinsics, depth, options.markers);
    if (pa.grasp.empty() == pa.grasp_pixel.empty()) {
      throw InvalidArgument("problem: expected exactly one of --grasp X,Y,Z or --grasp-pixel U,V");
    }
    return RunProblem(pa, options);
  } catch (const InvalidArgument& e) {
    std::cerr << "gkplan-perception: " << e.what() << "\n";
    return 2;
  }
}
