// SPDX-License-Identifier: Apache-2.0
// `gkplan bench-server --server ADDR --concurrency N --duration S --request FILE`:
// N closed-loop clients send the same request for S seconds; prints the
// throughput, latency percentiles and errors by status code. Without
// --server the same load runs in-process, the baseline of the service's
// overhead. Calls are not retried, so every error counts. For soak runs,
// --report-every S adds one line per S seconds of the measured time
// (requests, errors, p50/p99 of the calls that ended in it) and, with
// --server-pid, the server's resident memory sampled at its end.
// --paired (with --server) measures the service's own cost: each client
// sends the request in-process and to the server in turn (the order
// alternating) and reports the p50 of the per-pair differences, so a load
// that varies slowly on a shared machine slows both halves of a pair alike.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "client/remote.h"
#include "client/resident.h"

namespace gkplan::client {
namespace {

struct BenchArgs {
  std::string request;
  std::string rpc = "plan";
  unsigned concurrency = 1;
  double duration_s = 10.0;
  double warmup_s = 1.0;
  double report_every_s = 0.0;
  int server_pid = 0;
  bool paired = false;
  bool callback_api = false;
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

/// `s` seconds as a Clock duration.
Clock::duration ToDuration(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

/// Latency [ms] at quantile q of sorted samples (nearest rank).
double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

/// One finished call: when it ended [s after the measured start] and its
/// latency [ms], or the status code name of its error.
struct Sample {
  double end_s;
  double latency_ms;
  const char* error;  ///< nullptr when OK
};

/// --paired: `concurrency` clients, each alternating one in-process call and
/// one call to the server (which goes first alternates too).
void RunPaired(const Load& load, const BenchArgs& args, CliContext& ctx) {
  const std::unique_ptr<PlannerBackend> local = MakeInProcessBackend(ctx.backend);
  ClientOptions options = ClientOptionsFrom(ctx.backend);
  options.max_attempts = 1;
  options.cancel = nullptr;
  options.blocking_calls = !args.callback_api;
  const std::unique_ptr<PlannerBackend> remote = MakeRemoteBackend(std::move(options));
  const Clock::time_point begin = Clock::now() + ToDuration(args.warmup_s);
  const Clock::time_point end = begin + ToDuration(args.duration_s);
  std::mutex mu;
  std::vector<double> local_ms, remote_ms, overhead_ms;
  std::map<std::string, std::uint64_t> errors;
  {
    std::vector<std::jthread> clients;
    for (unsigned i = 0; i < args.concurrency; ++i) {
      clients.emplace_back([&, i] {
        std::vector<double> my_local, my_remote, my_overhead;
        std::map<std::string, std::uint64_t> my_errors;
        const auto timed = [&](PlannerBackend& backend, double* ms) {
          const Clock::time_point start = Clock::now();
          const grpc::Status status = load.Send(backend);
          *ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
          if (!status.ok()) ++my_errors[StatusCodeName(status.error_code())];
          return status.ok();
        };
        for (std::uint64_t n = i;; ++n) {
          const Clock::time_point start = Clock::now();
          if (start >= end || ctx.cancel.load()) break;
          double a = 0.0, b = 0.0;
          bool ok = false;
          if (n % 2 == 0) {
            ok = timed(*local, &a) & timed(*remote, &b);
          } else {
            ok = timed(*remote, &b) & timed(*local, &a);
          }
          if (start < begin || !ok) continue;
          my_local.push_back(a);
          my_remote.push_back(b);
          my_overhead.push_back(b - a);
        }
        std::lock_guard lock(mu);
        local_ms.insert(local_ms.end(), my_local.begin(), my_local.end());
        remote_ms.insert(remote_ms.end(), my_remote.begin(), my_remote.end());
        overhead_ms.insert(overhead_ms.end(), my_overhead.begin(), my_overhead.end());
        for (const auto& [code, n] : my_errors) errors[code] += n;
      });
    }
  }
  for (auto* v : {&local_ms, &remote_ms, &overhead_ms}) std::sort(v->begin(), v->end());
  std::printf("target=%s rpc=%s concurrency=%u duration_s=%.2f paired api=%s\n", ctx.backend.servers.front().c_str(),
              args.rpc.c_str(), args.concurrency, args.duration_s, args.callback_api ? "callback" : "blocking");
  std::printf("pairs=%zu\n", overhead_ms.size());
  std::printf("in_process_ms p50=%.3f p90=%.3f\n", Quantile(local_ms, 0.50), Quantile(local_ms, 0.90));
  std::printf("server_ms p50=%.3f p90=%.3f\n", Quantile(remote_ms, 0.50), Quantile(remote_ms, 0.90));
  std::printf("overhead_ms p10=%.3f p50=%.3f p90=%.3f\n", Quantile(overhead_ms, 0.10), Quantile(overhead_ms, 0.50),
              Quantile(overhead_ms, 0.90));
  for (const auto& [code, n] : errors) {
    std::printf("error %s=%llu\n", code.c_str(), static_cast<unsigned long long>(n));
  }
  std::fflush(stdout);
}

}  // namespace

long ResidentKib(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      long kib = 0;
      in >> kib;
      return kib;
    }
    in.ignore(1 << 16, '\n');
  }
  return 0;
}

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
  command->add_option("--report-every", args->report_every_s,
                      "Print one line per this many seconds of the measured time [s]; 0 = none")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command->add_option("--server-pid", args->server_pid,
                      "With --report-every: also print this process's resident memory (/proc/PID/status VmRSS)")
      ->check(CLI::PositiveNumber);
  command->add_flag("--paired", args->paired,
                    "With --server: each call also runs in-process, in turn; prints the p50 of the "
                    "per-pair latency differences (the service's own cost)");
  command->add_flag("--callback-api", args->callback_api,
                    "With --server: send on gRPC's callback API instead of the blocking one (to measure "
                    "the hand-off it adds)");
  AddBackendOptions(command, ctx);
  command->callback([&ctx, args] {
    const Load load(args->rpc, args->request);
    if (args->paired) {
      if (ctx.backend.servers.empty()) throw CLI::ValidationError("--paired", "needs --server ADDR");
      RunPaired(load, *args, ctx);
      return;
    }
    std::unique_ptr<PlannerBackend> backend;
    if (ctx.backend.servers.empty()) {
      backend = MakeInProcessBackend(ctx.backend);
    } else {
      ClientOptions options = ClientOptionsFrom(ctx.backend);
      options.max_attempts = 1;
      options.cancel = nullptr;
      options.blocking_calls = !args->callback_api;
      backend = MakeRemoteBackend(std::move(options));
    }

    const Clock::time_point begin = Clock::now() + ToDuration(args->warmup_s);
    const Clock::time_point end = begin + ToDuration(args->duration_s);
    std::mutex mu;
    std::vector<double> latencies_ms;
    std::map<std::string, std::uint64_t> errors;
    std::vector<Sample> samples;
    std::vector<long> rss_kib;  // sampled at the end of each report interval
    const bool report = args->report_every_s > 0.0;
    {
      std::jthread monitor;
      if (report && args->server_pid > 0) {
        monitor = std::jthread([&, pid = args->server_pid](std::stop_token stop) {
          for (std::size_t k = 1;; ++k) {
            const Clock::time_point at = begin + ToDuration(args->report_every_s * static_cast<double>(k));
            if (at > end + std::chrono::milliseconds(1)) break;
            while (Clock::now() < at) {
              if (stop.stop_requested() && at > end) return;
              std::this_thread::sleep_for(std::chrono::milliseconds(50));
            }
            const long kib = ResidentKib(pid);
            std::lock_guard lock(mu);
            rss_kib.push_back(kib);
          }
        });
      }
      std::vector<std::jthread> clients;
      for (unsigned i = 0; i < args->concurrency; ++i) {
        clients.emplace_back([&] {
          std::vector<double> mine;
          std::vector<Sample> my_samples;
          std::map<std::string, std::uint64_t> my_errors;
          for (;;) {
            const Clock::time_point start = Clock::now();
            if (start >= end || ctx.cancel.load()) break;
            const grpc::Status status = load.Send(*backend);
            const Clock::time_point stop = Clock::now();
            if (start < begin) continue;
            if (report) {
              my_samples.push_back({std::chrono::duration<double>(stop - begin).count(),
                                    std::chrono::duration<double, std::milli>(stop - start).count(),
                                    status.ok() ? nullptr : StatusCodeName(status.error_code())});
            }
            if (status.ok()) {
              mine.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
            } else {
              ++my_errors[StatusCodeName(status.error_code())];
            }
          }
          std::lock_guard lock(mu);
          latencies_ms.insert(latencies_ms.end(), mine.begin(), mine.end());
          samples.insert(samples.end(), my_samples.begin(), my_samples.end());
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
    if (report) {
      // Calls that ended after the measured time (the last ones in flight) count in the last interval.
      const auto intervals = static_cast<std::size_t>(std::ceil(args->duration_s / args->report_every_s - 1e-9));
      std::vector<std::vector<double>> ok_ms(intervals);
      std::vector<std::uint64_t> failed_in(intervals, 0), exhausted_in(intervals, 0);
      for (const Sample& sample : samples) {
        const auto k = std::min(intervals - 1, static_cast<std::size_t>(std::max(0.0, sample.end_s) / args->report_every_s));
        if (sample.error == nullptr) {
          ok_ms[k].push_back(sample.latency_ms);
        } else {
          ++failed_in[k];
          if (std::string(sample.error) == "RESOURCE_EXHAUSTED") ++exhausted_in[k];
        }
      }
      for (std::size_t k = 0; k < intervals; ++k) {
        std::sort(ok_ms[k].begin(), ok_ms[k].end());
        std::printf("interval=%zu end_s=%.1f ok=%zu errors=%llu resource_exhausted=%llu p50_ms=%.3f p99_ms=%.3f",
                    k + 1, std::min(args->duration_s, args->report_every_s * static_cast<double>(k + 1)),
                    ok_ms[k].size(), static_cast<unsigned long long>(failed_in[k]),
                    static_cast<unsigned long long>(exhausted_in[k]), Quantile(ok_ms[k], 0.50), Quantile(ok_ms[k], 0.99));
        if (k < rss_kib.size()) std::printf(" server_rss_kib=%ld", rss_kib[k]);
        std::printf("\n");
      }
    }
    std::fflush(stdout);
  });
}

}  // namespace gkplan::client
