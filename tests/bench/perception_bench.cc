// SPDX-License-Identifier: Apache-2.0
// Per-frame cost of each perception stage on 640×480 frames: a synthetic
// cabinet at 1.5 m (markers, planes, rectangles, candidates, whole pipeline,
// and markers and pipeline on a stream with MarkerTracker) and the real Kinect
// laptop frame (markers, planes, rectangles, whole pipeline).
#include <benchmark/benchmark.h>

#include "core/scenarios/scenarios.h"
#include "perception/io.h"
#include "perception/pipeline.h"
#include "robot_bridge/simworld/camera.h"

namespace gp = gkplan::perception;

namespace {

struct Fixture {
  gkplan::Scenario scenario = gkplan::MakeScenario("cabinet", 3);
  gkplan::simworld::RgbdFrame frame;
  gp::GraspInput grasp;
  gp::PerceptionResult result;

  Fixture() {
    const Eigen::Vector3d target(0.0, 0.0, 0.75);
    const Eigen::Vector3d eye = target + Eigen::Vector3d(1.4, 0.4, 0.3);
    frame = gkplan::simworld::SyntheticCamera().Render(scenario, gkplan::simworld::LookAt(eye, target), 1);
    for (const auto& v : scenario.problem.vertices) {
      if (v.id == scenario.problem.goal.vertex) grasp.p_C = frame.X_WC.inverse() * v.pose.translation();
    }
    result = gp::RunPipeline(frame.color, frame.depth, frame.K, grasp);
  }
};

const Fixture& Scene() {
  static const Fixture f;
  return f;
}

struct KinectFrame {
  cv::Mat color;
  cv::Mat depth;
  gp::Intrinsics K;
  std::vector<gp::PlaneSegment> segments;
  KinectFrame() {
    const std::string base = std::string(GKPLAN_TEST_DATA) + "/pcl/kinect_laptop/frame_20121214T142255.814212";
    color = gp::LoadColor(base + "_rgb.tiff");
    depth = gp::LoadDepth(base + "_depth.tiff");
    K = gp::LoadIntrinsics(base + ".xml");
    segments = gp::SegmentPlanes(depth, K);
  }
};

const KinectFrame& Kinect() {
  static const KinectFrame f;
  return f;
}

void BM_RenderFrame(benchmark::State& state) {
  const auto& f = Scene();
  const gkplan::simworld::SyntheticCamera camera;
  for (auto _ : state) benchmark::DoNotOptimize(camera.Render(f.scenario, f.frame.X_WC, 2));
}

void BM_Markers(benchmark::State& state) {
  const auto& f = Scene();
  for (auto _ : state) benchmark::DoNotOptimize(gp::DetectMarkers(f.frame.color, {}, &f.frame.K, &f.frame.depth));
}

// A stream of frames of a still scene: regions of interest around the last
// frame's tags, a whole-frame search every `full_search_every` frames (the
// argument); the time is the average per frame.
void BM_MarkersTracked(benchmark::State& state) {
  const auto& f = Scene();
  gp::TrackingOptions tracking;
  tracking.full_search_every = static_cast<int>(state.range(0));
  gp::MarkerTracker tracker(tracking);
  for (auto _ : state) benchmark::DoNotOptimize(tracker.Detect(f.frame.color, {}, &f.frame.K, &f.frame.depth));
}

void BM_Planes(benchmark::State& state) {
  const auto& f = Scene();
  for (auto _ : state) benchmark::DoNotOptimize(gp::SegmentPlanes(f.frame.depth, f.frame.K));
}

// The RANSAC subsample against the planes' cost (the argument: points).
void BM_PlanesRansacPoints(benchmark::State& state) {
  const auto& f = Scene();
  gp::PlaneOptions options;
  options.ransac_points = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(gp::SegmentPlanes(f.frame.depth, f.frame.K, options));
}

void BM_KinectPlanesRansacPoints(benchmark::State& state) {
  const auto& k = Kinect();
  gp::PlaneOptions options;
  options.ransac_points = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(gp::SegmentPlanes(k.depth, k.K, options));
}

void BM_Rectangles(benchmark::State& state) {
  const auto& f = Scene();
  for (auto _ : state) benchmark::DoNotOptimize(gp::FitRectangles(f.result.segments, f.frame.K));
}

void BM_Candidates(benchmark::State& state) {
  const auto& f = Scene();
  std::vector<gkplan::Vertex> markers;
  for (const auto& m : f.result.markers) markers.push_back({"tag" + std::to_string(m.id), *m.X_CM, false});
  for (auto _ : state) {
    std::vector<gp::Axis> axes;
    for (std::size_t i = 0; i < f.result.rectangles.size(); ++i) {
      for (auto& a : gp::ProposeAxes(f.result.rectangles[i], static_cast<int>(i))) axes.push_back(a);
    }
    benchmark::DoNotOptimize(gp::BuildCandidates(markers, f.result.rectangles, axes, *f.grasp.p_C));
  }
}

void BM_Pipeline(benchmark::State& state) {
  const auto& f = Scene();
  for (auto _ : state) benchmark::DoNotOptimize(gp::RunPipeline(f.frame.color, f.frame.depth, f.frame.K, f.grasp));
}

void BM_PipelineTracked(benchmark::State& state) {
  const auto& f = Scene();
  gp::TrackingOptions tracking;
  tracking.full_search_every = static_cast<int>(state.range(0));
  gp::MarkerTracker tracker(tracking);
  for (auto _ : state) {
    benchmark::DoNotOptimize(gp::RunPipeline(f.frame.color, f.frame.depth, f.frame.K, f.grasp, {}, &tracker));
  }
}

void BM_KinectMarkers(benchmark::State& state) {
  const auto& k = Kinect();
  for (auto _ : state) benchmark::DoNotOptimize(gp::DetectMarkers(k.color, {}, &k.K, &k.depth));
}

void BM_KinectPipeline(benchmark::State& state) {
  const auto& k = Kinect();
  gp::GraspInput grasp;
  grasp.pixel = Eigen::Vector2d(250, 230);  // on the lid
  for (auto _ : state) benchmark::DoNotOptimize(gp::RunPipeline(k.color, k.depth, k.K, grasp));
}

void BM_KinectPlanes(benchmark::State& state) {
  const auto& k = Kinect();
  for (auto _ : state) benchmark::DoNotOptimize(gp::SegmentPlanes(k.depth, k.K));
}

void BM_KinectRectangles(benchmark::State& state) {
  const auto& k = Kinect();
  for (auto _ : state) benchmark::DoNotOptimize(gp::FitRectangles(k.segments, k.K));
}

}  // namespace

BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Markers)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MarkersTracked)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Planes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanesRansacPoints)->Arg(1000)->Arg(2000)->Arg(4000)->Arg(8000)->Arg(12000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KinectPlanesRansacPoints)->Arg(1000)->Arg(2000)->Arg(4000)->Arg(8000)->Arg(12000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Rectangles)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Candidates)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Pipeline)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PipelineTracked)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KinectMarkers)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KinectPlanes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KinectRectangles)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KinectPipeline)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
