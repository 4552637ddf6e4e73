// SPDX-License-Identifier: Apache-2.0
// The service's own cost on the cabinet Plan, piece by piece, on one thread:
// what gkplan-server and its client do besides planning. The planning itself
// (convert::HandlePlan, which the server and the in-process CLI both call)
// is the reference; the wire format's encode and decode of the request and
// of the ~30 kB policy are what a call through the server adds on the two
// ends, apart from gRPC's transport and thread wake-ups (those are measured
// end to end by `gkplan bench-server --paired`, docs/benchmarks.md).
#include <benchmark/benchmark.h>
#include <google/protobuf/arena.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "proto/convert/convert.h"

namespace gkplan {
namespace {

/// The recorded cabinet request of the integration tests and its answer.
struct Cabinet {
  v1::PlanRequest request;
  v1::PlanResponse response;
  std::string request_wire;
  std::string response_wire;

  Cabinet() {
    const std::string path = std::string(GKPLAN_SOURCE_DIR) + "/tests/integration/recorded/cabinet-lao.request.json";
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::stringstream text;
    text << in.rdbuf();
    convert::ParseJson(text.str(), &request, path);
    if (!convert::HandlePlan(request, Termination(), &response).ok()) throw std::runtime_error("cabinet plan failed");
    request.SerializeToString(&request_wire);
    response.SerializeToString(&response_wire);
  }
};

const Cabinet& TheCabinet() {
  static const Cabinet cabinet;
  return cabinet;
}

void BM_HandlePlan(benchmark::State& state) {
  const Cabinet& cabinet = TheCabinet();
  for (auto _ : state) {
    v1::PlanResponse response;
    benchmark::DoNotOptimize(convert::HandlePlan(cabinet.request, Termination(), &response));
  }
}
BENCHMARK(BM_HandlePlan)->Unit(benchmark::kMicrosecond);

void BM_EncodeRequest(benchmark::State& state) {
  const Cabinet& cabinet = TheCabinet();
  std::string wire;
  for (auto _ : state) {
    cabinet.request.SerializeToString(&wire);
    benchmark::DoNotOptimize(wire.data());
  }
  state.counters["bytes"] = static_cast<double>(cabinet.request_wire.size());
}
BENCHMARK(BM_EncodeRequest)->Unit(benchmark::kMicrosecond);

void BM_DecodeRequest(benchmark::State& state) {
  const Cabinet& cabinet = TheCabinet();
  for (auto _ : state) {
    v1::PlanRequest request;
    benchmark::DoNotOptimize(request.ParseFromString(cabinet.request_wire));
  }
  state.counters["bytes"] = static_cast<double>(cabinet.request_wire.size());
}
BENCHMARK(BM_DecodeRequest)->Unit(benchmark::kMicrosecond);

void BM_EncodeResponse(benchmark::State& state) {
  const Cabinet& cabinet = TheCabinet();
  std::string wire;
  for (auto _ : state) {
    cabinet.response.SerializeToString(&wire);
    benchmark::DoNotOptimize(wire.data());
  }
  state.counters["bytes"] = static_cast<double>(cabinet.response_wire.size());
}
BENCHMARK(BM_EncodeResponse)->Unit(benchmark::kMicrosecond);

void BM_DecodeResponse(benchmark::State& state) {
  const Cabinet& cabinet = TheCabinet();
  for (auto _ : state) {
    v1::PlanResponse response;
    benchmark::DoNotOptimize(response.ParseFromString(cabinet.response_wire));
  }
  state.counters["bytes"] = static_cast<double>(cabinet.response_wire.size());
}
BENCHMARK(BM_DecodeResponse)->Unit(benchmark::kMicrosecond);

void BM_DecodeResponseOnArena(benchmark::State& state) {
  const Cabinet& cabinet = TheCabinet();
  for (auto _ : state) {
    google::protobuf::Arena arena;
    auto* response = google::protobuf::Arena::CreateMessage<v1::PlanResponse>(&arena);
    benchmark::DoNotOptimize(response->ParseFromString(cabinet.response_wire));
  }
}
BENCHMARK(BM_DecodeResponseOnArena)->Unit(benchmark::kMicrosecond);

void BM_HandlePlanOnArena(benchmark::State& state) {
  const Cabinet& cabinet = TheCabinet();
  for (auto _ : state) {
    google::protobuf::Arena arena;
    auto* response = google::protobuf::Arena::CreateMessage<v1::PlanResponse>(&arena);
    benchmark::DoNotOptimize(convert::HandlePlan(cabinet.request, Termination(), response));
  }
}
BENCHMARK(BM_HandlePlanOnArena)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace gkplan

BENCHMARK_MAIN();
