// SPDX-License-Identifier: Apache-2.0
// Core planner benchmarks (docs/benchmarks.md, "Core planner"): planning
// latency of the drawer and the cabinet, the cost of one SIM call, scaling
// with candidates and actions, LAO* against value iteration on one MDP, and
// planning time against the work floor solution_size × actions × candidates ×
// one SIM call, the latched door with its hinge side unknown, and planning
// time per SIM call, all on one thread.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/bmdp/belief_mdp.h"
#include "core/util/allocator.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "core/solvers/search_graph.h"
#include "core/solvers/solvers.h"
#include "proto/convert/convert.h"

namespace {

using gkplan::Problem;
using Clock = std::chrono::steady_clock;

constexpr double kPi = 3.14159265358979323846;
constexpr int kLatencyRepetitions = 51;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// CPU time of this thread [ms]: the machine is shared, so wall time also
/// counts the time other processes hold the core.
double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

/// Median wall time [s] of one SIM call: every candidate of `problem` under
/// every action, from the start state.
double MeasureSimCall(const Problem& problem) {
  const gkplan::BeliefMdp mdp(problem);
  const std::size_t calls = mdp.num_candidates() * mdp.forces().size();
  std::vector<double> per_call;
  for (int sweep = 0; sweep < 200; ++sweep) {
    const auto t0 = Clock::now();
    for (const gkplan::GkGraph& graph : mdp.graphs()) {
      for (const Eigen::Vector3d& f : mdp.forces()) {
        benchmark::DoNotOptimize(mdp.simulator().Step(graph, mdp.start(), mdp.action_vertex(), f));
      }
    }
    per_call.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(calls));
  }
  return Median(per_call);
}

/// One SIM call on the cabinet [s], measured once per run so every work-floor
/// ratio of the run uses the same figure.
double CabinetSimCall() {
  static const double seconds = MeasureSimCall(gkplan::MakeScenario("cabinet", 0).problem);
  return seconds;
}

/// `mechanism` moved rigidly in W: every non-rigid joint's axis is rotated by
/// `angle` [rad] about `tilt` (a unit vector in W) through `pivot` (W), and its
/// point shifted by `offset` (W) [m]. Parallel edges keep sharing one world
/// axis, so the variant is a valid single-joint mechanism over the same
/// vertices.
gkplan::Mechanism MoveMechanism(const Problem& problem, gkplan::Mechanism mechanism, const Eigen::Vector3d& tilt,
                                double angle, const Eigen::Vector3d& pivot, const Eigen::Vector3d& offset) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, tilt).toRotationMatrix();
  for (gkplan::Edge& edge : mechanism.edges) {
    const auto from = std::find_if(problem.vertices.begin(), problem.vertices.end(),
                                   [&](const gkplan::Vertex& v) { return v.id == edge.from; });
    const Eigen::Isometry3d& X_WI = from->pose;
    for (gkplan::EdgeMode& mode : edge.modes) {
      gkplan::Joint& joint = mode.joint;
      if (joint.type == gkplan::JointType::kRigid) continue;
      const Eigen::Vector3d axis_W = R * (X_WI.linear() * joint.axis);
      const Eigen::Vector3d point_W = R * (X_WI * joint.point - pivot) + pivot + offset;
      joint.axis = (X_WI.linear().transpose() * axis_W).normalized();
      joint.point = X_WI.inverse() * point_W;
    }
  }
  return mechanism;
}

/// The world axis and a point on it of the first non-rigid joint of `m`.
bool FirstJointInWorld(const Problem& problem, const gkplan::Mechanism& m, Eigen::Vector3d* axis_W,
                       Eigen::Vector3d* point_W) {
  for (const gkplan::Edge& edge : m.edges) {
    for (const gkplan::EdgeMode& mode : edge.modes) {
      if (mode.joint.type == gkplan::JointType::kRigid) continue;
      for (const gkplan::Vertex& v : problem.vertices) {
        if (v.id != edge.from) continue;
        *axis_W = v.pose.linear() * mode.joint.axis;
        *point_W = v.pose * mode.joint.point;
        return true;
      }
    }
  }
  return false;
}

/// The cabinet with `candidates` candidates and `actions` sphere-sampled
/// forces. Up to 5 candidates are the scenario's own (hinge-left, -right,
/// -top, -bottom, slide, in that order); beyond that, plausible variants of
/// them: hinges tilted by 2°, 4°, 6°… in one of four directions about a point
/// on their axis and moved 5 mm per level across it, slides along normals
/// tilted the same way. The belief stays uniform.
Problem CabinetVariants(int candidates, int actions) {
  const Problem base = gkplan::MakeScenario("cabinet", 0).problem;
  Problem p = base;
  p.candidates.clear();
  const int num_base = static_cast<int>(base.candidates.size());
  for (int k = 0; k < candidates; ++k) {
    const gkplan::Mechanism& original = base.candidates[static_cast<std::size_t>(k % num_base)];
    if (k < num_base) {
      p.candidates.push_back(original);
      continue;
    }
    const int variant = k / num_base - 1;  // 0, 1, 2, …
    const int level = variant / 4 + 1;
    const int direction = variant % 4;
    Eigen::Vector3d axis_W, point_W;
    if (!FirstJointInWorld(base, original, &axis_W, &point_W)) std::abort();
    // Two directions perpendicular to the axis, and their opposites.
    const Eigen::Vector3d u = axis_W.unitOrthogonal();
    const Eigen::Vector3d w = axis_W.cross(u).normalized();
    const Eigen::Vector3d tilt = (direction % 2 == 0 ? u : w) * (direction < 2 ? 1.0 : -1.0);
    const Eigen::Vector3d shift = axis_W.cross(tilt).normalized() * (0.005 * level);
    gkplan::Mechanism m = MoveMechanism(base, original, tilt, 2.0 * level * kPi / 180.0, point_W, shift);
    m.name = original.name + "-v" + std::to_string(variant + 1);
    p.candidates.push_back(std::move(m));
  }
  p.belief.assign(p.candidates.size(), 1.0 / static_cast<double>(p.candidates.size()));
  p.actions.forces.clear();
  p.actions.sphere_samples = static_cast<std::uint32_t>(actions);
  return p;
}

/// Plans `problem` once per iteration and reports its statistics, the median
/// planning time (wall and thread CPU), and the ratio of the median CPU time
/// to the work floor solution_size × actions × candidates × one SIM call
/// (`x_floor`) and to the SIM calls the plan actually made (`x_sim`).
void RunPlan(benchmark::State& state, const Problem& problem) {
  gkplan::ValidateProblem(problem);
  const double sim_s = CabinetSimCall();
  gkplan::PlanStats stats;
  double cost = 0.0;
  bool optimal = true;
  std::vector<double> ms, cpu_ms;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const double c0 = ThreadCpuMs();
    const gkplan::PlanResult result = gkplan::Plan(problem);
    cpu_ms.push_back(ThreadCpuMs() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    stats = result.stats;
    cost = result.expected_cost;
    optimal = optimal && result.status == gkplan::PlanStatus::kOptimal;
    benchmark::DoNotOptimize(result);
  }
  const double candidates = static_cast<double>(problem.candidates.size());
  const double actions = static_cast<double>(gkplan::ResolveForces(problem.actions).size());
  const double floor_ms = static_cast<double>(stats.solution_size) * actions * candidates * sim_s * 1e3;
  const double median_cpu_ms = Median(cpu_ms);
  const double sim_work_ms = static_cast<double>(stats.sim_calls) * sim_s * 1e3;
  state.counters["candidates"] = candidates;
  state.counters["actions"] = actions;
  state.counters["expansions"] = static_cast<double>(stats.expansions);
  state.counters["sim_calls"] = static_cast<double>(stats.sim_calls);
  state.counters["states"] = static_cast<double>(stats.states_generated);
  state.counters["solution_size"] = static_cast<double>(stats.solution_size);
  state.counters["expected_cost"] = cost;
  state.counters["optimal"] = optimal ? 1.0 : 0.0;
  state.counters["plan_ms"] = Median(ms);
  state.counters["plan_cpu_ms"] = median_cpu_ms;
  state.counters["sim_us"] = sim_s * 1e6;
  state.counters["floor_ms"] = floor_ms;
  state.counters["x_floor"] = floor_ms > 0.0 ? median_cpu_ms / floor_ms : 0.0;
  state.counters["x_sim"] = sim_work_ms > 0.0 ? median_cpu_ms / sim_work_ms : 0.0;
}

/// 1. Planning latency of a bundled scenario (5 candidates, 20 actions, 0.3 m
/// goal, 0.05 m step). One plan per repetition, so the p50 aggregate is the
/// median single-plan latency.
void BM_Plan(benchmark::State& state, const char* scenario) {
  RunPlan(state, gkplan::MakeScenario(scenario, 0).problem);
}

double P50(const std::vector<double>& v) { return Median(v); }
double P90(const std::vector<double>& v) {
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  return s[static_cast<std::size_t>(std::lround(0.9 * static_cast<double>(s.size() - 1)))];
}

// One plan per repetition, reported as p50 and p90 over the repetitions.
void LatencySettings(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMillisecond)
      ->Iterations(1)
      ->Repetitions(kLatencyRepetitions)
      ->ComputeStatistics("p50", P50)
      ->ComputeStatistics("p90", P90)
      ->ReportAggregatesOnly(true);
}

BENCHMARK_CAPTURE(BM_Plan, drawer, "drawer")->Apply(LatencySettings);
BENCHMARK_CAPTURE(BM_Plan, cabinet, "cabinet")->Apply(LatencySettings);

/// 2. One SIM call: KinematicSimulator::Step on each of the cabinet's 5
/// candidates under each of its 20 actions, from the start state. The time
/// reported is per sweep of 100 calls; `per_sim` is one call.
void BM_SimCall(benchmark::State& state) {
  const gkplan::BeliefMdp mdp(gkplan::MakeScenario("cabinet", 0).problem);
  const double calls = static_cast<double>(mdp.num_candidates() * mdp.forces().size());
  for (auto _ : state) {
    for (const gkplan::GkGraph& graph : mdp.graphs()) {
      for (const Eigen::Vector3d& f : mdp.forces()) {
        benchmark::DoNotOptimize(mdp.simulator().Step(graph, mdp.start(), mdp.action_vertex(), f));
      }
    }
  }
  state.counters["calls"] = calls;
  state.counters["per_sim"] =
      benchmark::Counter(calls, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SimCall)->Unit(benchmark::kMicrosecond);

/// 3. Scaling: the cabinet with `range(0)` candidates and `range(1)` actions.
void BM_PlanScaling(benchmark::State& state) {
  RunPlan(state, CabinetVariants(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
}
/// Candidate curves at 20 and 200 actions, action curves at 5 and 64
/// candidates; 64 × 200 is the headline.
void ScalingArgs(benchmark::internal::Benchmark* b) {
  for (const int actions : {20, 200}) {
    for (const int candidates : {2, 4, 8, 16, 32, 64}) b->Args({candidates, actions});
  }
  for (const int candidates : {5, 64}) {
    for (const int actions : {20, 50, 100, 200}) {
      if (candidates == 64 && (actions == 20 || actions == 200)) continue;
      b->Args({candidates, actions});
    }
  }
}
BENCHMARK(BM_PlanScaling)
    ->ArgNames({"candidates", "actions"})
    ->Apply(ScalingArgs)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

/// The latched door (seed 0) with the hinge side unknown: the two hinge
/// candidates (latched-hinge-left, latched-hinge-right), uniform belief, 26
/// sphere-sampled directions as actions and a displacement goal of `goal`
/// [m] at the lever's end. The lever must turn past 0.5 rad before the door
/// swings.
Problem LatchedDoorTwoHinges(double goal) {
  Problem p = gkplan::MakeScenario("latched-door", 0).problem;
  p.candidates.resize(2);
  p.belief.assign(2, 0.5);
  p.goal.displacement = goal;
  p.actions.forces.clear();
  p.actions.sphere_samples = 26;
  return p;
}

/// 3b. The latched door's two hinges, 26 directions, goal `range(0)` mm.
void BM_PlanLatchedDoor(benchmark::State& state) {
  RunPlan(state, LatchedDoorTwoHinges(static_cast<double>(state.range(0)) * 1e-3));
}
BENCHMARK(BM_PlanLatchedDoor)->ArgName("goal_mm")->Arg(250)->Arg(300)->Unit(benchmark::kMillisecond)->MinTime(0.5);

/// The problem of a recorded study plan, tests/data/study/`name`.request.json
/// (`gkplan study --plan-requests`: the perceived problem, as the executive
/// sent it to the planner). Aborts when the file is missing or malformed.
Problem StudyProblem(const char* name) {
  const std::string file = std::string(GKPLAN_TEST_DATA) + "/study/" + name + ".request.json";
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "%s: cannot read\n", file.c_str());
    std::abort();
  }
  std::ostringstream text;
  text << in.rdbuf();
  gkplan::v1::PlanRequest request;
  gkplan::convert::ParseJson(text.str(), &request, file);
  return gkplan::convert::FromProto(request.problem());
}

/// 3b'. The latched door as the study plans it (docs/study.md, `gkplan study
/// --object latched-door --trials 10 --seed 1`): the eleven candidates
/// perception proposes (five latched, five plain, locked), 20 directions,
/// 0.3 m. `trial2_first` is the study's slowest first plan, `trial0_first`
/// its first trial, `trial5_replan1` its slowest replan (after a surprise:
/// the belief narrowed, the handle turned). `seed16_trial5_first` is the
/// slowest first plan of seeds 11–18 (docs/study.md, "Four more seeds"):
/// a wrong candidate on which the goal is barely reachable.
void BM_PlanLatchedDoorStudy(benchmark::State& state, const char* name) { RunPlan(state, StudyProblem(name)); }
BENCHMARK_CAPTURE(BM_PlanLatchedDoorStudy, trial0_first, "latched-door-0-gkplan-plan-0")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);
BENCHMARK_CAPTURE(BM_PlanLatchedDoorStudy, trial2_first, "latched-door-2-gkplan-plan-0")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);
BENCHMARK_CAPTURE(BM_PlanLatchedDoorStudy, trial5_replan1, "latched-door-5-gkplan-plan-1")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);
BENCHMARK_CAPTURE(BM_PlanLatchedDoorStudy, seed16_trial5_first, "latched-door-16-5-gkplan-plan-0")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

/// 3b''. The fridge as the study plans it: its slowest first plan (trial 5 of
/// `gkplan study --object fridge --trials 25 --seed 1`), five perceived axes
/// and `locked`, 20 directions, 0.404 m.
void BM_PlanFridgeStudy(benchmark::State& state) { RunPlan(state, StudyProblem("fridge-5-gkplan-plan-0")); }
BENCHMARK(BM_PlanFridgeStudy)->Unit(benchmark::kMillisecond)->MinTime(0.5);

/// 3c. Planning time per SIM call, search included: the cabinet's plan CPU
/// time over its SIM calls (`plan_us_per_sim`), against one SIM call from the
/// start state (`sim_us`, as BM_SimCall) measured in the same process.
void BM_PlanPerSimCall(benchmark::State& state) {
  const Problem problem = gkplan::MakeScenario("cabinet", 0).problem;
  const double sim_s = CabinetSimCall();
  std::vector<double> cpu_ms;
  gkplan::PlanStats stats;
  for (auto _ : state) {
    const double c0 = ThreadCpuMs();
    const gkplan::PlanResult result = gkplan::Plan(problem);
    cpu_ms.push_back(ThreadCpuMs() - c0);
    stats = result.stats;
    benchmark::DoNotOptimize(result);
  }
  const double per_sim_us = Median(cpu_ms) * 1e3 / static_cast<double>(std::max<std::uint64_t>(stats.sim_calls, 1));
  state.counters["sim_calls"] = static_cast<double>(stats.sim_calls);
  state.counters["plan_cpu_ms"] = Median(cpu_ms);
  state.counters["plan_us_per_sim"] = per_sim_us;
  state.counters["sim_us"] = sim_s * 1e6;
  state.counters["x_sim"] = per_sim_us / (sim_s * 1e6);
}
BENCHMARK(BM_PlanPerSimCall)->Unit(benchmark::kMillisecond)->MinTime(1.0);

/// The SIM calls the cabinet's plan makes, replayed: for every node LAO*
/// expands and every candidate in its mask, the 20 actions in the search's
/// order (so the first-sub-step cache hits as it does there). `per_sim` is
/// one call; against BM_SimCall's start-state call it shows how much dearer
/// the search's SIM calls are (the door open, so no action stops at a limit
/// in the first sub-step): the least x_sim a search without any other cost
/// could have.
void BM_SimCallInSearch(benchmark::State& state) {
  const gkplan::BeliefMdp mdp(gkplan::MakeScenario("cabinet", 0).problem);
  gkplan::SearchGraph graph(mdp);
  gkplan::SolveLaoStar(graph, gkplan::Termination());
  std::vector<std::pair<const gkplan::State*, std::size_t>> calls;
  for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
    const gkplan::SearchNode& node = graph.nodes()[n];
    if (!node.expanded) continue;
    for (std::size_t k = 0; k < mdp.num_candidates(); ++k) {
      if (node.mask & (gkplan::CandidateMask{1} << k)) calls.emplace_back(&graph.state(n), k);
    }
  }
  gkplan::State y;
  for (auto _ : state) {
    for (const auto& [x, k] : calls) {
      for (const Eigen::Vector3d& f : mdp.forces()) {
        mdp.simulator().StepInto(mdp.graphs()[k], *x, mdp.action_vertex(), f, &y);
        benchmark::DoNotOptimize(y.data());
      }
    }
  }
  const double n_calls = static_cast<double>(calls.size() * mdp.forces().size());
  state.counters["calls"] = n_calls;
  state.counters["per_sim"] =
      benchmark::Counter(n_calls, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SimCallInSearch)->Unit(benchmark::kMicrosecond);

/// 4. LAO* against value iteration on one belief MDP: value iteration
/// enumerates every reachable belief state of a SearchGraph, which then
/// forgets its expansions and is searched by LAO*, so both face the same
/// states. Times are for each solver on that shared graph.
void BM_LaoVsVi(benchmark::State& state, const char* scenario) {
  const gkplan::BeliefMdp mdp(gkplan::MakeScenario(scenario, 0).problem);
  gkplan::PlanResult vi, lao;
  std::vector<double> vi_ms, lao_ms;
  for (auto _ : state) {
    gkplan::SearchGraph graph(mdp);
    const auto t0 = Clock::now();
    vi = gkplan::SolveValueIteration(graph, gkplan::Termination());
    const auto t1 = Clock::now();
    graph.ForgetExpansions();
    const auto t2 = Clock::now();
    lao = gkplan::SolveLaoStar(graph, gkplan::Termination());
    const auto t3 = Clock::now();
    vi_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    lao_ms.push_back(std::chrono::duration<double, std::milli>(t3 - t2).count());
  }
  state.counters["vi_expansions"] = static_cast<double>(vi.stats.expansions);
  state.counters["lao_expansions"] = static_cast<double>(lao.stats.expansions);
  state.counters["lao_over_vi"] =
      static_cast<double>(lao.stats.expansions) / static_cast<double>(std::max<std::uint64_t>(vi.stats.expansions, 1));
  state.counters["vi_sim_calls"] = static_cast<double>(vi.stats.sim_calls);
  state.counters["lao_sim_calls"] = static_cast<double>(lao.stats.sim_calls);
  state.counters["vi_cost"] = vi.expected_cost;
  state.counters["lao_cost"] = lao.expected_cost;
  state.counters["vi_ms_p50"] = Median(vi_ms);
  state.counters["lao_ms_p50"] = Median(lao_ms);
}
BENCHMARK_CAPTURE(BM_LaoVsVi, drawer, "drawer")->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK_CAPTURE(BM_LaoVsVi, cabinet, "cabinet")->Unit(benchmark::kMillisecond)->MinTime(0.5);

}  // namespace

// As gkplan-server runs: freed planning memory is kept for the next plan.
int main(int argc, char** argv) {
  gkplan::KeepFreedMemoryForReuse();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
