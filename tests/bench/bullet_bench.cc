// SPDX-License-Identifier: Apache-2.0
// The two SIM backends side by side (docs/benchmarks.md, "SIM backends"): the
// cost of one call on every bundled scenario, and how far their successor
// states differ for small steps. The agreement table is printed before the
// timings.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>
#include <vector>

#include "bullet/mechanism_world.h"
#include "core/scenarios/scenarios.h"
#include "core/sim/simulator.h"

namespace {

using gkplan::GkGraph;
using gkplan::Scenario;
using gkplan::State;
using gkplan::VertexTable;

constexpr double kSmallStep = 0.02;  // [m]

struct Calls {
  Scenario scenario;
  VertexTable table;
  std::vector<GkGraph> graphs;
  std::vector<Eigen::Vector3d> forces = gkplan::SphereForces(20);
  int vertex = -1;
  explicit Calls(const std::string& name) : scenario(gkplan::MakeScenario(name, 0)), table(scenario.problem.vertices) {
    for (const gkplan::Mechanism& m : scenario.problem.candidates) graphs.emplace_back(table, m, "c");
    vertex = table.Find(scenario.problem.goal.vertex);
  }
};

/// One SIM call: every candidate under every action from the start state.
void BM_SimCall(benchmark::State& state, const std::string& name, bool bullet, double step) {
  const Calls calls(name);
  const auto sim = bullet ? gkplan::bullet::MakeBulletSimulator(step) : gkplan::MakeKinematicSimulator(step);
  State y;
  std::int64_t n = 0;
  for (auto _ : state) {
    for (const GkGraph& graph : calls.graphs) {
      for (const Eigen::Vector3d& f : calls.forces) {
        sim->StepInto(graph, calls.table.start_state(), calls.vertex, f, &y);
        benchmark::DoNotOptimize(y.data());
        ++n;
      }
    }
  }
  // Seconds per SIM call (printed with an SI prefix: u = µs, m = ms).
  state.counters["per_sim"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

/// Max and mean vertex position difference [mm] between the backends, over
/// every candidate × action × vertex of the scenarios for `seeds`; the true
/// candidates and the action vertex alone too.
void PrintAgreement() {
  const auto kinematic = gkplan::MakeKinematicSimulator(kSmallStep);
  const auto bullet = gkplan::bullet::MakeBulletSimulator(kSmallStep);
  std::printf("SIM backends, step %.2f m, 20 actions, seeds 0-4: vertex position difference [mm]\n", kSmallStep);
  std::printf("%-22s %9s %9s %11s %11s %11s %11s\n", "scenario", "all max", "all mean", "truth max", "truth mean",
              "action max", "action mean");
  for (const std::string& name : gkplan::ScenarioNames()) {
    double all_max = 0, all_sum = 0, truth_max = 0, truth_sum = 0, act_max = 0, act_sum = 0;
    long all_n = 0, truth_n = 0, act_n = 0;
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      const Scenario s = gkplan::MakeScenario(name, seed);
      const VertexTable table(s.problem.vertices);
      const int vertex = table.Find(s.problem.goal.vertex);
      for (std::size_t c = 0; c < s.problem.candidates.size(); ++c) {
        const GkGraph graph(table, s.problem.candidates[c], "c");
        for (const Eigen::Vector3d& f : gkplan::SphereForces(20)) {
          const State a = kinematic->Step(graph, table.start_state(), vertex, f);
          const State b = bullet->Step(graph, table.start_state(), vertex, f);
          for (std::size_t v = 0; v < a.size(); ++v) {
            const double d = 1e3 * (a[v].translation() - b[v].translation()).norm();
            all_max = std::max(all_max, d);
            all_sum += d;
            ++all_n;
            if (c == s.truth) {
              truth_max = std::max(truth_max, d);
              truth_sum += d;
              ++truth_n;
            }
            if (static_cast<int>(v) == vertex) {
              act_max = std::max(act_max, d);
              act_sum += d;
              ++act_n;
            }
          }
        }
      }
    }
    std::printf("%-22s %9.2f %9.3f %11.2f %11.3f %11.2f %11.3f\n", name.c_str(), all_max, all_sum / all_n, truth_max,
                truth_sum / truth_n, act_max, act_sum / act_n);
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  PrintAgreement();
  for (const std::string& name : gkplan::ScenarioNames()) {
    for (const bool bullet : {false, true}) {
      for (const double step : {kSmallStep, 0.05}) {
        const std::string label = std::string("BM_SimCall/") + (bullet ? "bullet/" : "kinematic/") + name +
                                  "/step:" + (step == kSmallStep ? "0.02" : "0.05");
        benchmark::RegisterBenchmark(label.c_str(), BM_SimCall, name, bullet, step)->Unit(benchmark::kMillisecond);
      }
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
