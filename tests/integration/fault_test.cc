// SPDX-License-Identifier: Apache-2.0
// Faults against the real gkplan-server (docs/reliability.md): a storm of
// random malformed requests, clients that cancel or die mid-request,
// deadlines that expire while planning, SIGTERM under load. After each the
// server must answer a valid request exactly as before, with no worker lost
// and its memory where it was.
#include <google/protobuf/stubs/logging.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "client/remote.h"
#include "client/resident.h"
#include "proto/convert/convert.h"
#include "tests/fuzz/mutator.h"
#include "tests/integration/server_process.h"
#include "tests/integration/test_requests.h"

extern char** environ;

namespace gkplan::testing {
namespace {

using Clock = std::chrono::steady_clock;
using client::ClientOptions;
using client::PlannerClient;
using client::ResidentKib;
using google::protobuf::util::MessageDifferencer;

ClientOptions Options(const ServerProcess& server, std::chrono::milliseconds timeout = {}) {
  ClientOptions options;
  options.servers = {server.address()};
  options.max_attempts = 1;
  options.timeout = timeout;
  return options;
}

/// A valid request and the server's first answer to it, to compare later
/// answers with (planning_ms cleared).
struct Probe {
  v1::PlanRequest request = [] {
    v1::PlanRequest r = SmallPlan("drawer");
    r.mutable_problem()->mutable_options()->set_max_expansions(40);
    return r;
  }();
  v1::PlanResponse first;

  void Take(PlannerClient& client) {
    ASSERT_TRUE(client.Plan(request, &first).ok());
    ClearTiming(&first);
  }
  void ExpectSame(PlannerClient& client) const {
    v1::PlanResponse again;
    const grpc::Status status = client.Plan(request, &again);
    ASSERT_TRUE(status.ok()) << status.error_message();
    ClearTiming(&again);
    EXPECT_TRUE(MessageDifferencer::Equals(first, again)) << "the answer to the probe changed";
  }
};

/// The recorded requests (tests/integration/recorded) of each rpc, as JSON
/// text and as binary, to mutate.
struct Seeds {
  std::map<std::string, std::vector<fuzz::Bytes>> by_rpc;  ///< "Plan", "UpdateBelief", "Simulate"
};

template <typename Message>
fuzz::Bytes Binary(const std::string& json) {
  Message msg;
  convert::ParseJson(json, &msg, "seed");
  const std::string bytes = msg.SerializeAsString();
  return fuzz::Bytes(bytes.begin(), bytes.end());
}

Seeds LoadSeeds() {
  Seeds seeds;
  for (const auto& entry : std::filesystem::directory_iterator(GKPLAN_RECORDED_DIR)) {
    const std::string path = entry.path().string();
    if (!path.ends_with(".request.json")) continue;
    const std::string json = ReadFile(path);
    google::protobuf::Struct response;
    convert::ParseJson(ReadFile(path.substr(0, path.size() - 13) + ".response.json"), &response, path);
    const std::string rpc = response.fields().at("rpc").string_value();
    auto& list = seeds.by_rpc[rpc];
    list.emplace_back(json.begin(), json.end());
    if (rpc == "Plan") list.push_back(Binary<v1::PlanRequest>(json));
    if (rpc == "UpdateBelief") list.push_back(Binary<v1::UpdateBeliefRequest>(json));
    if (rpc == "Simulate") list.push_back(Binary<v1::SimulateRequest>(json));
  }
  return seeds;
}

/// Field-level damage to a decoded request, through protobuf reflection: a
/// random field somewhere in the message gets a hostile value (NaN, ±inf,
/// huge or negative numbers, an empty or unknown id, an unset enum), is
/// cleared, or has a repeated element removed or repeated many times (huge
/// counts, deep or cyclic graphs, beliefs that no longer sum to 1, conditions
/// on unknown edges). Every result is a message the server must answer.
class FieldMutator {
 public:
  explicit FieldMutator(std::uint64_t seed) : rng_(seed) {}

  void Mutate(google::protobuf::Message* msg) {
    const int rounds = 1 + static_cast<int>(rng_() % 3);
    for (int r = 0; r < rounds; ++r) MutateSomewhere(msg, 0);
  }

 private:
  using Reflection = google::protobuf::Reflection;
  using Field = google::protobuf::FieldDescriptor;

  void MutateSomewhere(google::protobuf::Message* msg, int depth) {
    const auto* descriptor = msg->GetDescriptor();
    const Reflection* reflection = msg->GetReflection();
    if (descriptor->field_count() == 0) return;
    const Field* field = descriptor->field(static_cast<int>(rng_() % descriptor->field_count()));
    // Descend into a present sub-message most of the time.
    if (field->cpp_type() == Field::CPPTYPE_MESSAGE && depth < 8 && rng_() % 4 != 0) {
      if (field->is_repeated()) {
        const int n = reflection->FieldSize(*msg, field);
        if (n > 0) return MutateSomewhere(reflection->MutableRepeatedMessage(msg, field, static_cast<int>(rng_() % n)), depth + 1);
      } else if (reflection->HasField(*msg, field)) {
        return MutateSomewhere(reflection->MutableMessage(msg, field), depth + 1);
      }
    }
    Damage(msg, field);
  }

  double HostileDouble() {
    static const double kValues[] = {std::nan(""), INFINITY, -INFINITY, 1e308, -1e308, 0.0, -0.0, 1e-320, -1.0, 2.0, 0.5};
    return kValues[rng_() % std::size(kValues)];
  }

  void Damage(google::protobuf::Message* msg, const Field* field) {
    const Reflection* r = msg->GetReflection();
    if (field->is_repeated()) {
      const int n = r->FieldSize(*msg, field);
      switch (rng_() % 3) {
        case 0:
          if (n > 0) r->RemoveLast(msg, field);
          return;
        case 1:  // many copies of the last element
          if (n > 0 && field->cpp_type() == Field::CPPTYPE_MESSAGE) {
            const int copies = 1 + static_cast<int>(rng_() % 100);
            for (int k = 0; k < copies; ++k) r->AddMessage(msg, field)->CopyFrom(r->GetRepeatedMessage(*msg, field, n - 1));
          } else if (field->cpp_type() == Field::CPPTYPE_DOUBLE) {
            r->AddDouble(msg, field, HostileDouble());
          }
          return;
        default:
          if (n > 0 && field->cpp_type() == Field::CPPTYPE_DOUBLE) {
            r->SetRepeatedDouble(msg, field, static_cast<int>(rng_() % n), HostileDouble());
          } else if (n > 0 && field->cpp_type() == Field::CPPTYPE_STRING) {
            r->SetRepeatedString(msg, field, static_cast<int>(rng_() % n), HostileString());
          }
          return;
      }
    }
    if (rng_() % 6 == 0) {
      r->ClearField(msg, field);
      return;
    }
    switch (field->cpp_type()) {
      case Field::CPPTYPE_DOUBLE: r->SetDouble(msg, field, HostileDouble()); break;
      case Field::CPPTYPE_FLOAT: r->SetFloat(msg, field, static_cast<float>(HostileDouble())); break;
      case Field::CPPTYPE_UINT32: r->SetUInt32(msg, field, HostileU32()); break;
      case Field::CPPTYPE_INT32: r->SetInt32(msg, field, static_cast<std::int32_t>(HostileU32())); break;
      case Field::CPPTYPE_UINT64: r->SetUInt64(msg, field, HostileU32() * (rng_() % 2 == 0 ? 1ull : 0x100000001ull)); break;
      case Field::CPPTYPE_INT64: r->SetInt64(msg, field, -static_cast<std::int64_t>(HostileU32())); break;
      case Field::CPPTYPE_BOOL: r->SetBool(msg, field, !r->GetBool(*msg, field)); break;
      case Field::CPPTYPE_ENUM: r->SetEnumValue(msg, field, static_cast<int>(rng_() % 6) - 1); break;
      case Field::CPPTYPE_STRING: r->SetString(msg, field, HostileString()); break;
      case Field::CPPTYPE_MESSAGE: r->ClearField(msg, field); break;
    }
  }

  std::uint32_t HostileU32() {
    static const std::uint32_t kValues[] = {0, 1, 2, 7, 63, 64, 65, 512, 513, 100000, 0x7fffffff, 0xffffffff};
    return kValues[rng_() % std::size(kValues)];
  }
  std::string HostileString() {
    static const std::string kValues[] = {"", "tag0", "tag1", "hinge", "no-such-edge", "e0", std::string(300, 'x')};
    return kValues[rng_() % std::size(kValues)];
  }

  std::mt19937_64 rng_;
};

bool Decode(const fuzz::Bytes& bytes, google::protobuf::Message* msg) {
  if (!bytes.empty() && bytes.front() == '{') {
    return google::protobuf::util::JsonStringToMessage(std::string(bytes.begin(), bytes.end()), msg).ok();
  }
  return msg->ParseFromArray(bytes.data(), static_cast<int>(bytes.size()));
}

/// What the storm saw.
struct StormCounts {
  std::mutex mu;
  std::map<std::string, std::uint64_t> codes;           ///< status code name -> calls
  std::map<std::string, std::string> unexpected;         ///< code -> first message
  std::uint64_t sent = 0;
  std::uint64_t undecodable = 0;  ///< mutations that are no message at all (never sent)
};

/// Sends `count` mutated requests from `threads` clients.
void Storm(const ServerProcess& server, const Seeds& seeds, std::uint64_t count, unsigned threads,
           std::uint64_t seed, StormCounts& counts) {
  std::atomic<std::uint64_t> next{0};
  std::vector<std::jthread> clients;
  for (unsigned t = 0; t < threads; ++t) {
    clients.emplace_back([&, t] {
      PlannerClient client(Options(server, std::chrono::seconds(30)));
      fuzz::Mutator mutator(seed * 1000 + t, 1 << 16);
      std::mt19937_64 rng(seed * 7919 + t);
      const std::vector<std::string> rpcs = {"Plan", "UpdateBelief", "Simulate"};
      std::map<std::string, std::uint64_t> codes;
      std::map<std::string, std::string> unexpected;
      std::uint64_t undecodable = 0;
      FieldMutator fields(seed * 31 + t);
      google::protobuf::LogSilencer quiet;  // undecodable byte mutations are expected
      while (next.load() < count) {
        const std::string& rpc = rpcs[rng() % rpcs.size()];
        const auto& list = seeds.by_rpc.at(rpc);
        const fuzz::Bytes& seed_bytes = list[rng() % list.size()];
        const fuzz::Bytes input = rng() % 2 == 0 ? mutator.Mutate(seed_bytes, list[rng() % list.size()]) : seed_bytes;
        grpc::Status status;
        bool sent = false;
        // Byte-level damage first (what a broken encoder sends); what no longer
        // decodes is not a request and is counted, not sent; then field-level
        // damage, so every request sent is malformed in some way.
        if (rpc == "Plan") {
          v1::PlanRequest request;
          if ((sent = Decode(input, &request) && next.fetch_add(1) < count)) {
            fields.Mutate(&request);
            // Most plans get a budget the server allows (a valid one then plans
            // for milliseconds); the rest keep whatever the mutation left.
            auto* options = request.mutable_problem()->mutable_options();
            if (rng() % 10 != 0) options->set_max_expansions(1 + options->max_expansions() % 40);
            v1::PlanResponse response;
            status = client.Plan(request, &response);
          }
        } else if (rpc == "UpdateBelief") {
          v1::UpdateBeliefRequest request;
          if ((sent = Decode(input, &request) && next.fetch_add(1) < count)) {
            fields.Mutate(&request);
            v1::UpdateBeliefResponse response;
            status = client.UpdateBelief(request, &response);
          }
        } else {
          v1::SimulateRequest request;
          if ((sent = Decode(input, &request) && next.fetch_add(1) < count)) {
            fields.Mutate(&request);
            v1::SimulateResponse response;
            status = client.Simulate(request, &response);
          }
        }
        if (!sent) {
          ++undecodable;
          continue;
        }
        const std::string code = convert::StatusCodeName(status.error_code());
        ++codes[code];
        const bool documented = status.ok() || status.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
                                status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED ||
                                status.error_code() == grpc::StatusCode::UNIMPLEMENTED;
        if (!documented || (!status.ok() && status.error_message().empty())) {
          unexpected.emplace(code, status.error_message());
        }
      }
      std::lock_guard lock(counts.mu);
      for (const auto& [code, n] : codes) counts.codes[code] += n;
      for (const auto& [code, message] : unexpected) counts.unexpected.emplace(code, message);
      for (const auto& [code, n] : codes) counts.sent += n;
      counts.undecodable += undecodable;
    });
  }
}

/// Malformed requests of the storm: GKPLAN_STORM_REQUESTS from the
/// environment when set (the sanitizer presets send fewer: their server is
/// 3-10 times slower), else the build's GKPLAN_STORM_REQUESTS (100 000).
std::uint64_t StormRequests() {
  const char* env = std::getenv("GKPLAN_STORM_REQUESTS");
  if (env == nullptr || *env == '\0') return GKPLAN_STORM_REQUESTS;
  const std::uint64_t n = std::strtoull(env, nullptr, 10);
  return n >= 100 ? n : 100;
}

// Every malformed request gets a documented status with a message, and
// 100 000 of them change nothing: the probe's answer is the same and the
// server's resident memory stops growing once it reached its working size
// (at most 4 MiB more over the second half of the storm).
TEST(Fault, HundredThousandMalformedRequestsChangeNothing) {
  const std::uint64_t total = StormRequests();
  // --max-expansions 40: a mutated Plan that stays valid plans for milliseconds.
  ServerProcess server({"--max-expansions", "40"});
  const Seeds seeds = LoadSeeds();
  ASSERT_EQ(seeds.by_rpc.size(), 3u);
  PlannerClient client(Options(server));
  Probe probe;
  probe.Take(client);

  // Three parts: the first tenth (the allocator and gRPC reach their working
  // size), up to half, the second half; RSS after each.
  const std::uint64_t ends[] = {total / 10, total / 2, total};
  std::vector<StormCounts> parts(3);
  long rss[3] = {0, 0, 0};
  std::uint64_t done = 0;
  for (int k = 0; k < 3; ++k) {
    Storm(server, seeds, ends[k] - done, 4, static_cast<std::uint64_t>(k + 1), parts[k]);
    done = ends[k];
    rss[k] = ResidentKib(server.pid());
    probe.ExpectSame(client);
  }

  std::uint64_t sent = 0, undecodable = 0;
  std::map<std::string, std::uint64_t> all;
  for (const StormCounts& part : parts) {
    sent += part.sent;
    undecodable += part.undecodable;
    for (const auto& [code, n] : part.codes) all[code] += n;
    for (const auto& [code, message] : part.unexpected) {
      ADD_FAILURE() << "undocumented answer " << code << ": \"" << message << "\"";
    }
  }
  std::printf("storm: %llu requests sent (%llu mutations undecodable, not sent); server RSS %ld KiB after the "
              "first tenth, %ld KiB at half, %ld KiB at the end\n",
              static_cast<unsigned long long>(sent), static_cast<unsigned long long>(undecodable), rss[0], rss[1],
              rss[2]);
  for (const auto& [code, n] : all) std::printf("storm: %s %llu\n", code.c_str(), static_cast<unsigned long long>(n));
  EXPECT_EQ(sent, total);
  EXPECT_GT(all["INVALID_ARGUMENT"], total / 100) << "the mutations hardly ever reached validation";
  EXPECT_GT(all["OK"], total / 1000) << "the mutations hardly ever left a valid request";
  // RSS plateaus: in a 100 000-request run on the release build it stood at
  // 27 896 KiB after 51 500 requests and 27 964 KiB after 78 700 (+68 KiB,
  // under 3 bytes a request; docs/reliability.md). What grows in the first
  // half is the allocator's and gRPC's working set, the high-water mark of the
  // largest requests (a mutation copies a mechanism up to 100 times); a leak
  // grows with every request. So the second half, 50 000 requests, may add at
  // most 4 MiB (a leak of 84 bytes a request would exceed it); LeakSanitizer
  // (preset asan) checks for unreachable memory at exit.
  // Not under a sanitizer: ASan's quarantine and TSan's shadow memory grow
  // RSS with every allocation by design.
#if !defined(__SANITIZE_ADDRESS__) && !defined(GKPLAN_TSAN)  // the tsan preset hides __SANITIZE_THREAD__ (cmake/Sanitizers.cmake)
  EXPECT_LT(rss[2] - rss[1], 4 * 1024) << "the server's memory kept growing in the storm's second half";
#endif
  // Under LeakSanitizer (preset asan) a leak makes the server's exit code 23.
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_EQ(server.log().find("status=INTERNAL"), std::string::npos);
}

/// Starts `argv` as a child process with stdout and stderr to /dev/null.
pid_t Spawn(const std::vector<std::string>& argv) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// Clients that cancel mid-request, clients killed mid-request (SIGKILL of a
// `gkplan plan` process), deadlines from 5 ms to 300 ms expiring while hard
// searches run: every answer is one the API documents, and afterwards both
// workers are free (two requests at once are served with --max-queue 0) and
// answer the probe as before. Then SIGTERM under load exits 0 and every
// in-flight call ends with an answer.
TEST(Fault, CancelsKilledClientsAndDeadlinesLeakNoWorkerAndSigtermDrains) {
  // The drain, the deadlines and the wait before SIGTERM scale together
  // (GKPLAN_TEST_TIME_SCALE): under ThreadSanitizer at load 5-8 four calls
  // had not all reached the server 300 ms after they were sent (2026-12-18:
  // each was dropped unstarted, CANCELLED), so SIGTERM met none in flight.
  const std::string drain_ms = std::to_string(Scaled(std::chrono::milliseconds(3000)).count());
  ServerProcess server({"--workers", "2", "--max-queue", "4", "--default-budget-ms", "600000", "--drain-ms", drain_ms});
  PlannerClient client(Options(server));
  Probe probe;
  probe.Take(client);
  TempDir dir;
  const std::string hard_file = dir.File("hard.json");
  WriteFile(hard_file, convert::ToJson(HardPlan()));

  std::mutex mu;
  std::map<std::string, std::uint64_t> codes;
  std::vector<std::string> unexpected;
  const auto until = Clock::now() + std::chrono::seconds(8);
  {
    std::vector<std::jthread> clients;
    for (unsigned t = 0; t < 6; ++t) {
      clients.emplace_back([&, t] {
        std::mt19937_64 rng(t + 1);
        while (Clock::now() < until) {
          grpc::Status status;
          v1::PlanResponse response;
          std::string kind;
          switch (rng() % 3) {
            case 0: {  // a deadline that expires while planning
              kind = "deadline";
              PlannerClient c(Options(server, std::chrono::milliseconds(5 + rng() % 296)));
              status = c.Plan(HardPlan(), &response);
              if (status.ok() && response.status() != v1::BUDGET_EXHAUSTED) {
                std::lock_guard lock(mu);
                unexpected.push_back("deadline: plan status " + v1::PlanStatus_Name(response.status()));
              }
              break;
            }
            case 1: {  // the client cancels mid-request
              kind = "cancel";
              std::atomic<bool> cancel{false};
              ClientOptions options = Options(server);
              options.cancel = &cancel;
              PlannerClient c(options);
              std::jthread canceller([&cancel, ms = 1 + rng() % 100] {
                std::this_thread::sleep_for(std::chrono::milliseconds(ms));
                cancel = true;
              });
              status = c.Plan(HardPlan(), &response);
              break;
            }
            default: {  // a client process killed mid-request
              kind = "killed";
              const pid_t pid = Spawn({GKPLAN_CLI_BIN, "plan", "--request", hard_file, "--server", server.address()});
              std::this_thread::sleep_for(std::chrono::milliseconds(50 + rng() % 200));
              if (pid > 0) {
                kill(pid, SIGKILL);
                waitpid(pid, nullptr, 0);
              }
              status = grpc::Status(grpc::StatusCode::ABORTED, "killed");
              break;
            }
          }
          const auto code = status.error_code();
          const bool documented = kind == "killed" || status.ok() || code == grpc::StatusCode::CANCELLED ||
                                  code == grpc::StatusCode::DEADLINE_EXCEEDED ||
                                  code == grpc::StatusCode::RESOURCE_EXHAUSTED;
          std::lock_guard lock(mu);
          ++codes[kind + " " + convert::StatusCodeName(code)];
          if (!documented) unexpected.push_back(kind + ": " + convert::StatusCodeName(code) + " " + status.error_message());
        }
      });
    }
  }
  for (const auto& [what, n] : codes) std::printf("faults: %s %llu\n", what.c_str(), static_cast<unsigned long long>(n));
  for (const auto& u : unexpected) ADD_FAILURE() << u;

  // Both workers free: two probes at once, with no queue, are both served
  // (a killed client's search is cancelled within --cancel-poll-ms; allow a
  // few seconds for the last ones to notice).
  bool both = false;
  for (int attempt = 0; attempt < 100 && !both; ++attempt) {
    std::atomic<int> ok{0};
    {
      std::jthread a([&] { v1::PlanResponse r; ok += client.Plan(probe.request, &r).ok() ? 1 : 0; });
      std::jthread b([&] { v1::PlanResponse r; ok += client.Plan(probe.request, &r).ok() ? 1 : 0; });
    }
    both = ok == 2;
    if (!both) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(both) << "a worker stayed busy after its client went away";
  probe.ExpectSame(client);

  // SIGTERM with hard searches in flight: the two with a deadline shorter
  // than --drain-ms end by it (OK with BUDGET_EXHAUSTED, or DEADLINE_EXCEEDED);
  // the two without one are cut when the drain ends: gRPC cancels them as
  // UNAVAILABLE ("Cancelling all calls"), the code PlannerClient retries on
  // another replica. The server exits 0 either way.
  std::vector<grpc::Status> in_flight(4);
  std::vector<v1::PlanResponse> answers(4);
  {
    std::vector<std::jthread> clients;
    for (std::size_t k = 0; k < in_flight.size(); ++k) {
      clients.emplace_back([&, k] {
        PlannerClient c(Options(server, k < 2 ? Scaled(std::chrono::milliseconds(1500)) : std::chrono::milliseconds(0)));
        in_flight[k] = c.Plan(HardPlan(), &answers[k]);
      });
    }
    std::this_thread::sleep_for(Scaled(std::chrono::milliseconds(300)));
    EXPECT_EQ(server.Stop(), 0);
  }
  for (std::size_t k = 0; k < 2; ++k) {
    // Ended by their own deadline, not by the drain: their best policy, or
    // DEADLINE_EXCEEDED when the answer missed it on a loaded machine (both
    // documented, docs/server.md); RESOURCE_EXHAUSTED when refused at once.
    const auto code = in_flight[k].error_code();
    EXPECT_TRUE(code == grpc::StatusCode::OK || code == grpc::StatusCode::DEADLINE_EXCEEDED ||
                code == grpc::StatusCode::RESOURCE_EXHAUSTED)
        << convert::StatusCodeName(code) << " " << in_flight[k].error_message();
    if (in_flight[k].ok()) {
      EXPECT_EQ(answers[k].status(), v1::BUDGET_EXHAUSTED);
    }
  }
  for (std::size_t k = 2; k < 4; ++k) {
    const auto code = in_flight[k].error_code();
    EXPECT_TRUE(code == grpc::StatusCode::UNAVAILABLE || code == grpc::StatusCode::RESOURCE_EXHAUSTED)
        << convert::StatusCodeName(code) << " " << in_flight[k].error_message();
  }
  EXPECT_EQ(server.log().find("status=INTERNAL"), std::string::npos);
}

}  // namespace
}  // namespace gkplan::testing
