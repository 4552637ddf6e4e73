// SPDX-License-Identifier: Apache-2.0
#include "core/scenarios/world.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "core/gkgraph/gkgraph.h"
#include "core/util/format.h"

namespace gkplan {
namespace {

constexpr const char* kTagFamily = "tag36h11";
constexpr int kTag36h11Codes = 587;
constexpr int kMaxImageSide = 8192;           // [px]
constexpr double kMaxStepsPerCommand = 1e5;   // max_settle_time / time_step
constexpr double kMaxHandStepRatio = 0.5;
constexpr double kCameraDistance = 1.367;  // [m] MakeWorld: nearest camera, |(1.3, -0.3, 0.3)| from its aim
constexpr double kCameraStep = 0.1;  // [m] MakeWorld: how far each further camera candidate backs off
constexpr int kCameraSteps = 15;     // MakeWorld: distances tried     // time_step × sqrt(stiffness / mass): explicit spring stays stable

void CheckPositive(double value, const std::string& path) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw InvalidArgument(Format("{}: must be a finite number > 0 (got {})", path, value));
  }
}

void CheckNonNegative(double value, const std::string& path) {
  if (!std::isfinite(value) || value < 0.0) {
    throw InvalidArgument(Format("{}: must be a finite number >= 0 (got {})", path, value));
  }
}

void CheckProbability(double value, const std::string& path) {
  if (!(value >= 0.0 && value <= 1.0)) {
    throw InvalidArgument(Format("{}: {} (expected a number in [0, 1])", path, value));
  }
}

void CheckVertex(const VertexTable& table, const std::string& id, const std::string& path) {
  if (table.Find(id) < 0) throw InvalidArgument(Format("{}: \"{}\" is not a vertex", path, id));
}

void ValidateCamera(const CameraSpec& c) {
  if (c.width <= 0 || c.width > kMaxImageSide) {
    throw InvalidArgument(Format("camera.intrinsics.width: {} (expected 1..{} px)", c.width, kMaxImageSide));
  }
  if (c.height <= 0 || c.height > kMaxImageSide) {
    throw InvalidArgument(Format("camera.intrinsics.height: {} (expected 1..{} px)", c.height, kMaxImageSide));
  }
  CheckPositive(c.fx, "camera.intrinsics.fx");
  CheckPositive(c.fy, "camera.intrinsics.fy");
  if (!std::isfinite(c.cx)) throw InvalidArgument(Format("camera.intrinsics.cx: not finite ({})", c.cx));
  if (!std::isfinite(c.cy)) throw InvalidArgument(Format("camera.intrinsics.cy: not finite ({})", c.cy));
  CheckPositive(c.depth_scale, "camera.intrinsics.depth_scale");
  if (!c.X_WC.matrix().allFinite()) throw InvalidArgument("camera.pose: not finite");
  CheckPositive(c.frame_rate, "camera.frame_rate");
  const DepthNoiseSpec& n = c.noise;
  CheckNonNegative(n.sigma0, "camera.noise.sigma0");
  CheckNonNegative(n.sigma2, "camera.noise.sigma2");
  CheckNonNegative(n.z0, "camera.noise.z0");
  CheckProbability(n.dropout, "camera.noise.dropout");
  CheckProbability(n.min_cos, "camera.noise.min_cos");
  CheckNonNegative(n.min_range, "camera.noise.min_range");
  CheckPositive(n.max_range, "camera.noise.max_range");
  if (n.max_range <= n.min_range) {
    throw InvalidArgument(Format("camera.noise.max_range: {} (expected more than min_range = {})", n.max_range,
                                 n.min_range));
  }
  CheckNonNegative(n.color_sigma, "camera.noise.color_sigma");
}

void ValidatePhysics(const PhysicsSpec& p) {
  CheckNonNegative(p.prismatic.damping, "physics.prismatic.damping");
  CheckNonNegative(p.prismatic.friction, "physics.prismatic.friction");
  CheckNonNegative(p.revolute.damping, "physics.revolute.damping");
  CheckNonNegative(p.revolute.friction, "physics.revolute.friction");
  CheckPositive(p.time_step, "physics.time_step");
  CheckPositive(p.hand_stiffness, "physics.hand_stiffness");
  CheckNonNegative(p.hand_damping, "physics.hand_damping");
  CheckPositive(p.settle_speed, "physics.settle_speed");
  CheckPositive(p.max_settle_time, "physics.max_settle_time");
  if (p.max_settle_time < p.time_step) {
    throw InvalidArgument(Format("physics.max_settle_time: {} s (expected at least one time_step, {} s)",
                                 p.max_settle_time, p.time_step));
  }
  CheckPositive(p.body_mass, "physics.body_mass");
  if (p.max_settle_time / p.time_step > kMaxStepsPerCommand) {
    throw InvalidArgument(Format("physics.time_step: {} s (expected max_settle_time / time_step <= {} steps per "
                                 "command; max_settle_time = {} s)",
                                 p.time_step, kMaxStepsPerCommand, p.max_settle_time));
  }
  const double ratio = p.time_step * std::sqrt(p.hand_stiffness / p.body_mass);
  if (ratio > kMaxHandStepRatio) {
    throw InvalidArgument(Format("physics.time_step: {} s is too long for the hand (time_step x sqrt(hand_stiffness / "
                                 "body_mass) = {}; expected <= {})",
                                 p.time_step, ratio, kMaxHandStepRatio));
  }
  if (!p.gravity.allFinite()) throw InvalidArgument("physics.gravity: not finite");
  CheckNonNegative(p.grasp_break_force, "physics.grasp_break_force");
}

void ValidateGoal(const Goal& goal, const VertexTable& table) {
  if (goal.vertex.empty()) throw InvalidArgument("goal.vertex: empty (expected a vertex id)");
  CheckVertex(table, goal.vertex, "goal.vertex");
  if (goal.kind == Goal::Kind::kDisplacement) {
    CheckPositive(goal.displacement, "goal.displacement");
  } else {
    if (!goal.target.matrix().allFinite()) throw InvalidArgument("goal.target: not finite");
    CheckPositive(goal.position_tolerance, "goal.position_tolerance");
    CheckPositive(goal.orientation_tolerance, "goal.orientation_tolerance");
  }
}

/// X_WC of a camera at `eye` looking at `target`, image up along W +z.
Eigen::Isometry3d LookAtTarget(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

}  // namespace

void ValidateWorld(const WorldSpec& world) {
  const VertexTable table(world.vertices);
  const GkGraph graph(table, world.truth, "truth");
  if (world.grasp_vertex.empty()) throw InvalidArgument("grasp_vertex: empty (expected a vertex id)");
  CheckVertex(table, world.grasp_vertex, "grasp_vertex");
  if (table.vertices()[static_cast<std::size_t>(table.Find(world.grasp_vertex))].fixed) {
    throw InvalidArgument(
        Format("grasp_vertex: \"{}\" is a fixed vertex (expected one the hand can move)", world.grasp_vertex));
  }
  for (std::size_t b = 0; b < world.boxes.size(); ++b) {
    const SceneBox& box = world.boxes[b];
    const std::string path = Format("boxes[{}]", b);
    if (!box.X_WB.matrix().allFinite()) throw InvalidArgument(Format("{}.pose: not finite", path));
    for (int k = 0; k < 3; ++k) {
      if (!(box.size[k] > 0.0) || !std::isfinite(box.size[k])) {
        throw InvalidArgument(Format("{}.size: ({}, {}, {}) (expected three extents > 0 m)", path, box.size.x(),
                                     box.size.y(), box.size.z()));
      }
    }
    if (!box.attached_to.empty()) CheckVertex(table, box.attached_to, path + ".attached_to");
  }
  for (std::size_t m = 0; m < world.markers.size(); ++m) {
    const SceneMarker& marker = world.markers[m];
    const std::string path = Format("markers[{}]", m);
    if (marker.family != kTagFamily) {
      throw InvalidArgument(Format("{}.family: \"{}\" (expected \"{}\")", path, marker.family, kTagFamily));
    }
    if (marker.tag_id < 0 || marker.tag_id >= kTag36h11Codes) {
      throw InvalidArgument(
          Format("{}.tag_id: {} (expected 0..{} for {})", path, marker.tag_id, kTag36h11Codes - 1, kTagFamily));
    }
    CheckPositive(marker.size, path + ".size");
    CheckVertex(table, marker.vertex, path + ".vertex");
  }
  ValidateCamera(world.camera);
  ValidateGoal(world.goal, table);
  ValidatePhysics(world.physics);
}

CameraView ViewOf(const WorldSpec& world, const Eigen::Isometry3d& X_WC) {
  const CameraSpec& c = world.camera;
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  auto project = [&](const Eigen::Vector3d& p_W, Eigen::Vector2d& uv) {
    const Eigen::Vector3d p_C = X_CW * p_W;
    if (p_C.z() <= 0.1) return false;
    uv = {c.fx * p_C.x() / p_C.z() + c.cx, c.fy * p_C.y() / p_C.z() + c.cy};
    return true;
  };
  auto inside = [&](const Eigen::Vector2d& uv) {
    return uv.x() >= kViewMargin && uv.y() >= kViewMargin && uv.x() <= c.width - 1 - kViewMargin &&
           uv.y() <= c.height - 1 - kViewMargin;
  };
  const VertexTable table(world.vertices);
  const int g = table.Find(world.grasp_vertex);
  CameraView view;
  Eigen::Vector2d uv;
  view.grasp_in_view =
      g >= 0 && project(world.vertices[static_cast<std::size_t>(g)].pose.translation(), uv) && inside(uv);
  view.min_tag_pixels = std::numeric_limits<double>::infinity();
  for (const SceneMarker& m : world.markers) {
    const int k = table.Find(m.vertex);
    if (k < 0) continue;
    const Vertex& v = world.vertices[static_cast<std::size_t>(k)];
    // Facing the camera, and the white-bordered square (10/8 of the black one) inside the image.
    const Eigen::Vector3d n_C = X_CW.linear() * v.pose.linear().col(2);
    const Eigen::Vector3d p_C = X_CW * v.pose.translation();
    if (p_C.z() <= 0.1 || n_C.dot(-p_C.normalized()) < 0.3) continue;
    const double h = 0.5 * m.size * 10.0 / 8.0;
    const double b = 0.5 * m.size;
    bool in = true;
    for (double sx : {-h, h}) {
      for (double sy : {-h, h}) in = in && project(v.pose * Eigen::Vector3d(sx, sy, 0.0), uv) && inside(uv);
    }
    if (!in) continue;
    // The black square's shortest projected side [px].
    const std::array<Eigen::Vector3d, 4> corners{Eigen::Vector3d(-b, -b, 0), Eigen::Vector3d(b, -b, 0),
                                                 Eigen::Vector3d(b, b, 0), Eigen::Vector3d(-b, b, 0)};
    std::array<Eigen::Vector2d, 4> q;
    for (int i = 0; i < 4; ++i) project(v.pose * corners[static_cast<std::size_t>(i)], q[static_cast<std::size_t>(i)]);
    double side = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < 4; ++i) side = std::min(side, (q[(i + 1) % 4] - q[i]).norm());
    view.min_tag_pixels = std::min(view.min_tag_pixels, side);
    (v.fixed ? view.fixed_in_view : view.moving_in_view) += 1;
  }
  return view;
}

namespace {

/// Whether `view` satisfies MakeWorld's constraints.
bool Acceptable(const CameraView& view) {
  return view.grasp_in_view && view.fixed_in_view >= 1 && view.min_tag_pixels >= kMinTagPixels;
}

/// The camera of MakeWorld: from in front (+x), a little to the robot's left
/// and above, as the perception tests look at a panel. The aims: the middle
/// of the moving vertices first, then the midpoint of the grasp and each
/// fixed marker, nearest first, then the middle of the box around the grasp,
/// a fixed and a moving marker; the distance: kCameraDistance, then farther
/// in kCameraStep steps. The first distance at which some aim is Acceptable
/// wins, with the aim whose view holds most tags (the first on a tie);
/// views that also show a marker of the moving part are searched first (all
/// distances), the others only when none does. No acceptable pose at all (a world without fixed markers, say): the first
/// aim at kCameraDistance.
Eigen::Isometry3d PlaceCamera(const WorldSpec& world) {
  const Eigen::Vector3d offset = Eigen::Vector3d(1.3, -0.3, 0.3).normalized();
  std::vector<Eigen::Vector3d> targets;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  int moving = 0;
  for (const Vertex& v : world.vertices) {
    if (v.fixed) continue;
    centroid += v.pose.translation();
    ++moving;
  }
  if (moving > 0) centroid /= moving;
  targets.push_back(centroid);
  const VertexTable table(world.vertices);
  const int g = table.Find(world.grasp_vertex);
  if (g >= 0) {
    const Eigen::Vector3d grasp = world.vertices[static_cast<std::size_t>(g)].pose.translation();
    std::vector<std::pair<double, Eigen::Vector3d>> fixed;
    for (const SceneMarker& m : world.markers) {
      const int k = table.Find(m.vertex);
      if (k < 0 || !world.vertices[static_cast<std::size_t>(k)].fixed) continue;
      const Eigen::Vector3d p = world.vertices[static_cast<std::size_t>(k)].pose.translation();
      fixed.push_back({(p - grasp).norm(), p});
    }
    std::stable_sort(fixed.begin(), fixed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& f : fixed) targets.push_back(0.5 * (grasp + f.second));
    // Then the middle of the box around the grasp, a fixed marker and a
    // moving marker (both nearest the grasp first): a view that shows the
    // three when the moving markers lie away from the grasp and the frame.
    std::vector<std::pair<double, Eigen::Vector3d>> movers;
    for (const SceneMarker& m : world.markers) {
      const int k = table.Find(m.vertex);
      if (k < 0 || world.vertices[static_cast<std::size_t>(k)].fixed) continue;
      const Eigen::Vector3d p = world.vertices[static_cast<std::size_t>(k)].pose.translation();
      movers.push_back({(p - grasp).norm(), p});
    }
    std::stable_sort(movers.begin(), movers.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& f : fixed) {
      for (const auto& m : movers) {
        const Eigen::Vector3d lo = grasp.cwiseMin(f.second).cwiseMin(m.second);
        const Eigen::Vector3d hi = grasp.cwiseMax(f.second).cwiseMax(m.second);
        targets.push_back(0.5 * (lo + hi));
      }
    }
  }
  // A view that shows no marker of the moving part leaves perception
  // nothing to hang the grasp on (no candidate): such views are taken only
  // when no distance gives one that shows a moving marker too (or the world
  // has none).
  const bool any_moving_marker = std::any_of(world.markers.begin(), world.markers.end(), [&](const SceneMarker& m) {
    const int k = table.Find(m.vertex);
    return k >= 0 && !world.vertices[static_cast<std::size_t>(k)].fixed;
  });
  for (const int min_moving : {any_moving_marker ? 1 : 0, 0}) {
    for (int step = 0; step < kCameraSteps; ++step) {
      const double distance = kCameraDistance + step * kCameraStep;
      int best_count = -1;
      Eigen::Isometry3d best = Eigen::Isometry3d::Identity();
      for (const Eigen::Vector3d& target : targets) {
        const Eigen::Isometry3d X = LookAtTarget(target + distance * offset, target);
        const CameraView view = ViewOf(world, X);
        if (!Acceptable(view) || view.moving_in_view < min_moving) continue;
        if (view.fixed_in_view + view.moving_in_view > best_count) {
          best_count = view.fixed_in_view + view.moving_in_view;
          best = X;
        }
      }
      if (best_count >= 0) return best;
    }
  }
  return LookAtTarget(targets.front() + kCameraDistance * offset, targets.front());
}

}  // namespace

WorldSpec MakeWorld(const Scenario& scenario) {
  WorldSpec world;
  world.name = scenario.name;
  world.description = scenario.description;
  world.vertices = scenario.problem.vertices;
  world.truth = scenario.problem.candidates.at(scenario.truth);
  world.boxes = scenario.boxes;
  world.markers = scenario.markers;
  world.grasp_vertex =
      scenario.problem.actions.vertex.empty() ? scenario.problem.goal.vertex : scenario.problem.actions.vertex;
  world.goal = scenario.problem.goal;
  world.camera.X_WC = PlaceCamera(world);
  world.camera.noise_seed = 1;
  return world;
}

Problem TruthProblem(const WorldSpec& world) {
  Problem problem;
  problem.vertices = world.vertices;
  problem.candidates = {world.truth};
  problem.belief = {1.0};
  problem.goal = world.goal;
  problem.actions.vertex = world.grasp_vertex;
  return problem;
}

}  // namespace gkplan
