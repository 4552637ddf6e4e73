// SPDX-License-Identifier: Apache-2.0
// `gkplan bench-server --server ADDR --concurrency N --duration S --request FILE`:
// N closed-loop clients send the same request for S seconds; prints the
// throughput, latency percentiles and errors by status code. Without
// --server the same load runs in-process, the baseline of the service's
// overhead. Calls are not retried, so every error counts.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "client/remote.h"

namespace gkplan::client {
namespace {

struct BenchArgs {
  std::string request;
  std::string rpc = "plan";
  unsigned concurrency = 1;
  double duration_s = 10.0;
  double warmup_s = 1.0;
};

using Clock = std::chrono::steady_clock;

/// One request, sent again and again.
class Load {
 public:
  Load(const std::string& rpc, const std::string& file) : rpc_(rpc) {
    if (rpc_ == "plan") ReadMessage(file, &plan_);
    if (rpc_ == "update-belief") ReadMessage(file, &update_);
    if (rpc_ == "simulate") ReadMessage(file, &simulate_);
  }
  grpc::Status Send(PlannerBackend& backend) const {
    if (rpc_ == "update-belief") {
      v1::UpdateBeliefResponse response;
      return backend.UpdateBelief(update_, &response);
    }
    if (rpc_ == "simulate") {
      v1::SimulateResponse response;
      return backend.Simulate(simulate_, &response);
    }
    v1::PlanResponse response;
    return backend.Plan(plan_, &response);
  }

 private:
  std::string rpc_;
  v1::PlanRequest plan_;
  v1::UpdateBeliefRequest update_;
  v1::SimulateRequest simulate_;
};

/// Latency [ms] at quantile q of sorted samples (nearest rank).
double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

}  // namespace

void RegisterBenchServerCommand(CLI::App& app, CliContext& ctx) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* command = app.add_subcommand(
      "bench-server", "Load generator: N clients send one request for S seconds (no --server = "
                      "in-process baseline)");
  command->add_option("--request", args->request, "Request JSON file")->required();
  command->add_option("--rpc", args->rpc, "plan, update-belief or simulate")
      ->check(CLI::IsMember({"plan", "update-belief", "simulate"}))
      ->capture_default_str();
  command->add_option("--concurrency", args->concurrency, "Concurrent clients")
      ->check(CLI::Range(1u, 4096u))
      ->capture_default_str();
  command->add_option("--duration", args->duration_s, "Measured time [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--warmup", args->warmup_s, "Unmeasured load before it [s]")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  AddBackendOptions(command, ctx);
  command->callback([&ctx, args] {
    const Load load(args->rpc, args->request);
    std::unique_ptr<PlannerBackend> backend;
    if (ctx.backend.servers.empty()) {
      backend = MakeInProcessBackend(ctx.backend);
    } else {
      ClientOptions options = ClientOptionsFrom(ctx.backend);
      options.max_attempts = 1;
      options.cancel = nullptr;
      backend = MakeRemoteBackend(std::move(options));
    }

    const auto to_duration = [](double s) {
      return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
    };
    const Clock::time_point begin = Clock::now() + to_duration(args->warmup_s);
    const Clock::time_point end = begin + to_duration(args->duration_s);
    std::mutex mu;
    std::vector<double> latencies_ms;
    std::map<std::string, std::uint64_t> errors;
    {
      std::vector<std::jthread> clients;
      for (unsigned i = 0; i < args->concurrency; ++i) {
        clients.emplace_back([&] {
          std::vector<double> mine;
          std::map<std::string, std::uint64_t> my_errors;
          for (;;) {
            const Clock::time_point start = Clock::now();
            if (start >= end || ctx.cancel.load()) break;
            const grpc::Status status = load.Send(*backend);
            const Clock::time_point stop = Clock::now();
            if (start < begin) continue;
            if (status.ok()) {
              mine.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
            } else {
              ++my_errors[StatusCodeName(status.error_code())];
            }
          }
          std::lock_guard lock(mu);
          latencies_ms.insert(latencies_ms.end(), mine.begin(), mine.end());
          for (const auto& [code, n] : my_errors) errors[code] += n;
        });
      }
    }
    std::sort(latencies_ms.begin(), latencies_ms.end());
    std::uint64_t failed = 0;
    for (const auto& [code, n] : errors) failed += n;
    std::printf("target=%s rpc=%s concurrency=%u duration_s=%.2f\n",
                ctx.backend.servers.empty() ? "in-process" : ctx.backend.servers.front().c_str(),
                args->rpc.c_str(), args->concurrency, args->duration_s);
    std::printf("ok=%zu errors=%llu throughput_rps=%.1f\n", latencies_ms.size(),
                static_cast<unsigned long long>(failed),
                static_cast<double>(latencies_ms.size()) / args->duration_s);
    std::printf("latency_ms p50=%.3f p90=%.3f p99=%.3f max=%.3f\n", Quantile(latencies_ms, 0.50),
                Quantile(latencies_ms, 0.90), Quantile(latencies_ms, 0.99),
                latencies_ms.empty() ? 0.0 : latencies_ms.back());
    for (const auto& [code, n] : errors) {
      std::printf("error %s=%llu\n", code.c_str(), static_cast<unsigned long long>(n));
    }
    std::fflush(stdout);
  });
}

}  // namespace gkplan::client
