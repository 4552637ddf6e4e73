// SPDX-License-Identifier: Apache-2.0
// gkplan-perception: `markers` prints AprilTag detections; `scene` writes the
// pipeline's intermediate results (docs/perception.md); `problem` runs the
// whole pipeline of docs/design.md §7 and writes a PlanRequest for `gkplan plan`;
// `node` runs it on camera frames over DDS (perception/node.h).
#include <google/protobuf/struct.pb.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/planner.h"
#include "perception/io.h"
#include "perception/markers.h"
#include "perception/node.h"
#include "perception/pipeline.h"
#include "perception/scene_json.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/participant.h"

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

/// Accepts a finite number > 0 (CLI::PositiveNumber's message prints DBL_MAX in full).
const CLI::Validator kPositive(
    [](std::string& text) -> std::string {
      try {
        std::size_t used = 0;
        const double v = std::stod(text, &used);
        if (used == text.size() && std::isfinite(v) && v > 0.0) return {};
      } catch (const std::exception&) {
      }
      return "\"" + text + "\" is not a positive number";
    },
    "POSITIVE");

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

/// Runs `f`; an InvalidArgument it throws is rethrown with `flag` in front,
/// so the message names the flag as well as the file or value.
template <typename F>
auto ForFlag(const std::string& flag, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(flag + ": " + e.what());
  }
}

int RunMarkers(const std::string& color_path, const std::string& intrinsics_path, const std::string& depth_path,
               const gp::MarkerOptions& options) {
  const cv::Mat color = ForFlag("--color", [&] { return gp::LoadColor(color_path); });
  std::optional<gp::Intrinsics> K;
  if (!intrinsics_path.empty()) K = ForFlag("--intrinsics", [&] { return gp::LoadIntrinsics(intrinsics_path); });
  cv::Mat depth;
  if (!depth_path.empty()) {
    if (!K) throw InvalidArgument("--depth: needs --intrinsics");
    depth = ForFlag("--depth", [&] { return gp::LoadDepth(depth_path); });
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

struct FrameArgs {
  std::string color, depth, intrinsics, grasp, grasp_pixel;
};

struct Frame {
  cv::Mat color, depth;
  gp::Intrinsics K;
  gp::GraspInput grasp;  ///< p_C set when --grasp or --grasp-pixel was given
};

/// Loads the frame; a --grasp-pixel becomes its point here, so errors name the flag.
Frame LoadFrame(const FrameArgs& a) {
  Frame f;
  f.color = ForFlag("--color", [&] { return gp::LoadColor(a.color); });
  f.depth = ForFlag("--depth", [&] { return gp::LoadDepth(a.depth); });
  f.K = ForFlag("--intrinsics", [&] { return gp::LoadIntrinsics(a.intrinsics); });
  gp::CheckFrame(f.color, f.depth, f.K);
  if (!a.grasp.empty()) f.grasp.p_C = ParseList(a.grasp, 3, "--grasp");
  if (!a.grasp_pixel.empty()) {
    const Eigen::Vector2d pixel = ParseList(a.grasp_pixel, 2, "--grasp-pixel");
    f.grasp.p_C = ForFlag("--grasp-pixel", [&] { return gp::GraspFromPixel(pixel, f.depth, f.K); });
  }
  return f;
}

void WriteOverlay(const std::string& path, const cv::Mat& image) {
  if (path.empty()) return;
  bool written = false;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw InvalidArgument("--overlay: cannot write " + path + " (" + e.what() + ")");
  }
  if (!written) throw InvalidArgument("--overlay: cannot write " + path);
}

void Summarise(const gp::Scene& s) {
  std::cerr << "gkplan-perception: " << s.markers.size() << " markers, " << s.segments.size() << " planes, "
            << s.rectangles.size() << " rectangles, " << s.axes.size() << " axes";
}

struct SceneArgs {
  FrameArgs frame;
  std::string out, overlay;
};

int RunScene(const SceneArgs& a, const gp::PipelineOptions& options) {
  const Frame f = LoadFrame(a.frame);
  std::string json;
  if (f.grasp.p_C) {
    const gp::PerceptionResult r = gp::RunPipeline(f.color, f.depth, f.K, f.grasp, options);
    Summarise(r);
    std::cerr << ", " << r.problem.candidates.size() << " candidates\n";
    for (const auto& w : r.warnings) std::cerr << "gkplan-perception: warning: " << w << "\n";
    WriteOverlay(a.overlay, gp::DrawOverlay(f.color, f.K, r));
    json = gp::SceneToJson(r);
  } else {
    const gp::Scene s = gp::PerceiveScene(f.color, f.depth, f.K, options);
    Summarise(s);
    std::cerr << "\n";
    WriteOverlay(a.overlay, gp::DrawOverlay(f.color, f.K, s));
    json = gp::SceneToJson(s);
  }
  std::ofstream out(a.out);
  if (!out) throw InvalidArgument("--out: cannot write " + a.out);
  out << json << "\n";
  if (!out) throw InvalidArgument("--out: cannot write " + a.out);
  return 0;
}

struct ProblemArgs {
  FrameArgs frame;
  std::string camera_pose, out, overlay, request_id = "perception";
  double displacement = 0.3;
};

int RunProblem(const ProblemArgs& a, const gp::PipelineOptions& base) {
  if (a.frame.grasp.empty() == a.frame.grasp_pixel.empty()) {
    throw InvalidArgument("problem: expected exactly one of --grasp X,Y,Z or --grasp-pixel U,V");
  }
  const Frame f = LoadFrame(a.frame);
  gp::PipelineOptions options = base;
  options.displacement = a.displacement;
  if (!a.camera_pose.empty()) options.X_WC = ParseCameraPose(a.camera_pose);
  const gp::PerceptionResult r = gp::RunPipeline(f.color, f.depth, f.K, f.grasp, options);
  for (const auto& w : r.warnings) std::cerr << "gkplan-perception: warning: " << w << "\n";
  Summarise(r);
  std::cerr << ", " << r.problem.candidates.size() << " candidates\n";
  WriteOverlay(a.overlay, gp::DrawOverlay(f.color, f.K, r));
  if (r.problem.candidates.empty()) {
    std::cerr << "gkplan-perception: no candidate mechanisms; " << a.out
              << " not written (`gkplan-perception scene` shows what was found)\n";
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

struct NodeArgs {
  std::string camera_pose, grasp, dds_config, frame_id = "base";
  std::uint32_t domain = gkplan::dds::DefaultDomainId();
  double displacement = 0.3;
  int stable_frames = 3;
  double stable_position = 0.005, stable_angle_deg = 2.0;
  /// A camera stream: a whole-frame tag search every 10th frame, the tracked
  /// tags' regions in between (docs/perception.md "Speed options").
  int full_search_every = 10;
};

std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop.store(true); }

int RunNodeCommand(const NodeArgs& a, const gp::PipelineOptions& base) {
  gp::NodeRunOptions run;
  run.domain_id = a.domain;
  run.config_file = a.dds_config;
  run.frame_id = a.frame_id;
  if (!a.camera_pose.empty()) run.camera_pose = ParseCameraPose(a.camera_pose);
  run.node.pipeline = base;
  run.node.pipeline.displacement = a.displacement;
  run.node.grasp_W = ParseList(a.grasp, 3, "--grasp");
  run.node.stable_frames = a.stable_frames;
  run.node.stable_position = a.stable_position;
  run.node.stable_angle = a.stable_angle_deg * M_PI / 180.0;
  run.node.pipeline.tracking.full_search_every = a.full_search_every;
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  try {
    gp::RunNode(run, g_stop, std::cerr);
  } catch (const gkplan::dds::DdsError& e) {
    std::cerr << "gkplan-perception: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "gkplan-perception: node stopped" << std::endl;
  return 0;
}

/// The options `scene` and `problem` share.
void AddFrameOptions(CLI::App* app, FrameArgs& a, gp::PipelineOptions& options) {
  app->add_option("--color", a.color, "colour image (PNG, JPEG, TIFF)")->required();
  app->add_option("--depth", a.depth, "16-bit depth image, registered to --color")->required();
  app->add_option("--intrinsics", a.intrinsics, "intrinsics (JSON or PCL grabber XML)")->required();
  auto* g1 = app->add_option("--grasp", a.grasp, "grasp point X,Y,Z in the camera frame [m]");
  auto* g2 = app->add_option("--grasp-pixel", a.grasp_pixel, "grasp pixel U,V [px]; its depth gives the point");
  g1->excludes(g2);
  app->add_option("--tag-size", options.markers.tag_size, "edge of the black square [m]")->check(kPositive);
  app->add_option("--family", options.markers.family, "tag family")->check(CLI::IsMember(gp::MarkerFamilies()));
  app->add_option("--alpha", options.candidates.alpha, "min-cut distance weight [1/m]");
  app->add_option("--beta", options.candidates.beta, "min-cut kinematic weight");
}

/// The candidate options `problem` and `node` share: latches and the locked prior.
void AddCandidateOptions(CLI::App* app, gp::PipelineOptions& options) {
  app->add_option("--locked-prior", options.locked_prior,
                  "prior of the all-rigid 'locked' candidate added to every set; 0 = none")
      ->check(CLI::Range(0.0, 0.999999));
  app->add_flag("!--no-latch", options.latch.enabled, "never propose latched candidates (lever at the grasp)");
  app->add_option("--latch-release", options.latch.release,
                  "latched candidates: lever angle past which the latch frees the door [rad]")
      ->check(kPositive);
  app->add_option("--lever-travel", options.latch.lever_travel, "latched candidates: the lever's travel [rad]")
      ->check(CLI::Range(1e-6, M_PI));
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
  markers->add_option("--tag-size", options.markers.tag_size, "edge of the black square [m]")->check(kPositive);
  markers->add_option("--family", options.markers.family, "tag family")->check(CLI::IsMember(gp::MarkerFamilies()));

  SceneArgs sa;
  CLI::App* scene = app.add_subcommand(
      "scene", "write the markers, planes, rectangles and axes found (camera frame, JSON; docs/perception.md)");
  AddFrameOptions(scene, sa.frame, options);
  scene->add_option("--out", sa.out, "scene JSON to write")->required();
  scene->add_option("--overlay", sa.overlay, "PNG with tags, planes, rectangles and axes drawn");

  ProblemArgs pa;
  CLI::App* problem = app.add_subcommand("problem", "run the whole pipeline and write a PlanRequest JSON");
  AddFrameOptions(problem, pa.frame, options);
  problem->add_option("--displacement", pa.displacement, "goal: move the grasp this far [m]")
      ->check(kPositive);
  problem->add_option("--camera-pose", pa.camera_pose,
                      "camera pose in the world X,Y,Z,QW,QX,QY,QZ [m] (X_WC); default: the problem is in the camera frame");
  problem->add_option("--out", pa.out, "PlanRequest JSON to write")->required();
  problem->add_option("--overlay", pa.overlay, "PNG with tags, planes, rectangles and axes drawn");
  problem->add_option("--request-id", pa.request_id, "request id written into the PlanRequest");
  AddCandidateOptions(problem, options);

  NodeArgs na;
  CLI::App* node = app.add_subcommand(
      "node", "run the pipeline on the camera topics over DDS; publish observations and candidate sets");
  node->add_option("--grasp", na.grasp, "grasp point X,Y,Z in the world (base) frame [m]")->required();
  node->add_option("--displacement", na.displacement, "goal: move the grasp this far [m]")->check(kPositive);
  node->add_option("--camera-pose", na.camera_pose,
                   "camera pose in the world X,Y,Z,QW,QX,QY,QZ [m] (X_WC); default: rt/gkplan/camera/pose");
  node->add_option("--frame-id", na.frame_id, "name of the world frame with --camera-pose");
  node->add_option("--stable-frames", na.stable_frames, "frames the markers must hold still before candidates")
      ->check(CLI::Range(1, 1000));
  node->add_option("--stable-position", na.stable_position, "stable: each marker within this of its pose [m]")
      ->check(kPositive);
  node->add_option("--stable-angle", na.stable_angle_deg, "stable: each marker within this of its pose [deg]")
      ->check(kPositive);
  node->add_option("--full-search-every", na.full_search_every,
                   "search the whole frame for tags every N-th frame, the tracked tags' regions between "
                   "(1 = every frame whole)")
      ->check(CLI::Range(1, 1000));
  node->add_option("--domain", na.domain, "DDS domain id (default: $ROS_DOMAIN_ID or 0)")
      ->check(CLI::Range(0u, gkplan::dds::kMaxDomainId));
  node->add_option("--dds-config", na.dds_config, "Cyclone DDS XML configuration (default: $CYCLONEDDS_URI)");
  node->add_option("--tag-size", options.markers.tag_size, "edge of the black square [m]")->check(kPositive);
  node->add_option("--family", options.markers.family, "tag family")->check(CLI::IsMember(gp::MarkerFamilies()));
  node->add_option("--alpha", options.candidates.alpha, "min-cut distance weight [1/m]");
  node->add_option("--beta", options.candidates.beta, "min-cut kinematic weight");
  AddCandidateOptions(node, options);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message, which names the flag; bad flags are bad input (2).
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (*markers) return RunMarkers(color, intrinsics, depth, options.markers);
    if (*scene) return RunScene(sa, options);
    if (*node) return RunNodeCommand(na, options);
    return RunProblem(pa, options);
  } catch (const InvalidArgument& e) {
    std::cerr << "gkplan-perception: " << e.what() << "\n";
    return 2;
  }
}
