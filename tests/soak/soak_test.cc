// SPDX-License-Identifier: Apache-2.0
// 64 closed-loop clients (`gkplan bench-server`) against one gkplan-server for
// GKPLAN_SOAK_SECONDS: no error but the RESOURCE_EXHAUSTED the limits promise,
// and the server's resident memory flat over the second half (under 10 %, or
// one step that stopped; see below). Latency is
// printed per interval (p99 first and last) for docs/reliability.md, not
// asserted: speed is measured, never tested against the clock.
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/integration/server_process.h"

namespace gkplan::testing {
namespace {

struct Interval {
  long ok = 0, errors = 0, resource_exhausted = 0, rss_kib = 0;
  double p99_ms = 0.0;
};

std::vector<Interval> ParseIntervals(const std::string& output) {
  static const std::regex line(
      R"(interval=\d+ end_s=\S+ ok=(\d+) errors=(\d+) resource_exhausted=(\d+) p50_ms=\S+ p99_ms=(\S+) server_rss_kib=(\d+))");
  std::vector<Interval> intervals;
  std::istringstream in(output);
  std::string text;
  while (std::getline(in, text)) {
    std::smatch m;
    if (!std::regex_search(text, m, line)) continue;
    intervals.push_back({std::stol(m[1]), std::stol(m[2]), std::stol(m[3]), std::stol(m[5]), std::stod(m[4])});
  }
  return intervals;
}

TEST(Soak, SixtyFourClientsGetNoErrorsAndTheServerMemoryStaysFlat) {
  constexpr int kSeconds = GKPLAN_SOAK_SECONDS;   // [s] measured load
  constexpr int kIntervals = 6;                   // report lines
  ServerProcess server;
  const std::string every = std::to_string(static_cast<double>(kSeconds) / kIntervals);
  const ProcessResult bench = RunProcess(
      {GKPLAN_CLI_BIN, "bench-server", "--server", server.address(), "--request", GKPLAN_SOAK_REQUEST,
       "--concurrency", "64", "--duration", std::to_string(kSeconds), "--warmup", "2", "--report-every", every,
       "--server-pid", std::to_string(server.pid())});
  std::printf("%s", bench.output.c_str());
  ASSERT_EQ(bench.exit_code, 0) << bench.output;
  const std::vector<Interval> intervals = ParseIntervals(bench.output);
  ASSERT_EQ(intervals.size(), static_cast<std::size_t>(kIntervals)) << bench.output;
  long ok = 0;
  for (const Interval& i : intervals) {
    EXPECT_EQ(i.errors, i.resource_exhausted) << "an error other than RESOURCE_EXHAUSTED";
    ok += i.ok;
  }
  EXPECT_GT(ok, 0);
  const Interval& first = intervals.front();
  const Interval& last = intervals.back();
  std::printf("soak: %ld requests answered in %d s; p99 %.2f ms first interval, %.2f ms last; server RSS %ld KiB "
              "after the first interval, %ld KiB at the end\n",
              ok, kSeconds, first.p99_ms, last.p99_ms, first.rss_kib, last.rss_kib);
  // Flat memory is judged over the second half: in the first seconds the
  // allocator's arenas and gRPC's per-thread caches still grow to their
  // working size (a 2 MiB step at ~25 MiB is over 10 % there; the 10-minute
  // soak, docs/reliability.md, shows such steps early and then a flat line).
  // On a loaded machine such a step can still land in the second half (10 %
  // + 20 KiB once at load 10, 9 % in the last interval once): a leak grows
  // in every interval, a step in one, so growth past 10 % passes only if all
  // of it but 2 % an interval came in one interval, and stayed under 25 %.
  const std::size_t half = kIntervals / 2 - 1;
  const Interval& middle = intervals[half];
  ASSERT_GT(middle.rss_kib, 0);
  const double mid = static_cast<double>(middle.rss_kib);
  const double end = static_cast<double>(last.rss_kib);
  int growing = 0;  // intervals of the second half that grew by over 2 %
  std::ostringstream trace;
  trace << middle.rss_kib;
  for (std::size_t k = half + 1; k < intervals.size(); ++k) {
    if (static_cast<double>(intervals[k].rss_kib - intervals[k - 1].rss_kib) > 0.02 * mid) ++growing;
    trace << " -> " << intervals[k].rss_kib;
  }
  const bool flat = end < 1.10 * mid;
  const bool one_step = end < 1.25 * mid && growing <= 1;
  EXPECT_TRUE(flat || one_step) << "the server's memory grew by more than 10 % over the second half, in more than "
                                   "one step: "
                                << trace.str() << " KiB";
  EXPECT_EQ(server.Stop(), 0);
}

// `--paired` (docs/benchmarks.md, "The service's own cost"): every pair is
// one in-process call and one through the server, so both halves run the
// same request, and only answered pairs count.
TEST(Soak, PairedBenchTimesEachCallInProcessAndThroughTheServer) {
  ServerProcess server;
  const ProcessResult bench =
      RunProcess({GKPLAN_CLI_BIN, "bench-server", "--paired", "--server", server.address(), "--request",
                  GKPLAN_SOAK_REQUEST, "--duration", "2", "--warmup", "0.2"});
  ASSERT_EQ(bench.exit_code, 0) << bench.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(bench.output, m, std::regex(R"(pairs=(\d+))"))) << bench.output;
  EXPECT_GT(std::stol(m[1]), 0) << bench.output;
  ASSERT_TRUE(std::regex_search(bench.output, m, std::regex(R"(in_process_ms p50=(\S+) p90=(\S+))")))
      << bench.output;
  EXPECT_GT(std::stod(m[1]), 0.0);
  EXPECT_LE(std::stod(m[1]), std::stod(m[2]));
  ASSERT_TRUE(std::regex_search(bench.output, m, std::regex(R"(server_ms p50=(\S+) p90=(\S+))"))) << bench.output;
  EXPECT_GT(std::stod(m[1]), 0.0);
  ASSERT_TRUE(std::regex_search(bench.output, m, std::regex(R"(overhead_ms p10=(\S+) p50=(\S+) p90=(\S+))")))
      << bench.output;
  EXPECT_LE(std::stod(m[1]), std::stod(m[2]));
  EXPECT_LE(std::stod(m[2]), std::stod(m[3]));
  EXPECT_EQ(bench.output.find("error "), std::string::npos) << bench.output;
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_NE(server.log().find("rpc=Plan"), std::string::npos) << "the server answered the pairs' second halves";
}

TEST(Soak, PairedBenchWithoutAServerIsRefused) {
  const ProcessResult bench =
      RunProcess({GKPLAN_CLI_BIN, "bench-server", "--paired", "--request", GKPLAN_SOAK_REQUEST, "--duration", "1"});
  EXPECT_NE(bench.exit_code, 0);
  EXPECT_NE(bench.output.find("--paired"), std::string::npos) << bench.output;
  EXPECT_NE(bench.output.find("needs --server"), std::string::npos) << bench.output;
}

}  // namespace
}  // namespace gkplan::testing
