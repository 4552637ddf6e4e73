// SPDX-License-Identifier: Apache-2.0
// gkplan-server as a process, over gRPC on loopback: the standard services,
// concurrency, deadlines, cancellation, limits, draining on SIGTERM.
#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <thread>

#include "client/remote.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "proto/convert/convert.h"
#include "proto/convert/policy_check.h"
#include "tests/integration/server_process.h"
#include "tests/integration/test_requests.h"

namespace gkplan::testing {
namespace {

using Clock = std::chrono::steady_clock;
using client::ClientOptions;
using client::PlannerClient;
using google::protobuf::util::MessageDifferencer;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

ClientOptions Options(const ServerProcess& server) {
  ClientOptions options;
  options.servers = {server.address()};
  options.max_attempts = 1;
  return options;
}

/// Sends `request` again every 10 ms until the server answers OK (it refuses
/// with RESOURCE_EXHAUSTED while its one worker is busy); up to `limit`.
/// @returns how long that took [ms], or a negative value when it never did.
double MsUntilServed(PlannerClient& client, const v1::PlanRequest& request,
                     v1::PlanResponse* response, std::chrono::milliseconds limit) {
  const auto start = Clock::now();
  while (Clock::now() - start < limit) {
    if (client.Plan(request, response).ok()) return MsSince(start);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return -1.0;
}

/// Sends `request` until the server takes it: while a probe of WaitUntilBusy
/// holds the one worker, it is refused with RESOURCE_EXHAUSTED.
grpc::Status SendUntilTaken(PlannerClient& client, const v1::PlanRequest& request,
                            v1::PlanResponse* response) {
  for (;;) {
    const grpc::Status status = client.Plan(request, response);
    if (status.error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED) return status;
  }
}

/// Waits until `client`'s small requests are refused because the server's only
/// worker is taken (--workers 1 --max-queue 0) by another client.
bool WaitUntilBusy(PlannerClient& client, std::chrono::milliseconds limit) {
  const v1::PlanRequest probe = SmallPlan("maybe-locked-cabinet");
  const auto start = Clock::now();
  while (Clock::now() - start < limit) {
    v1::PlanResponse response;
    if (client.Plan(probe, &response).error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

void ExpectSameAsInProcess(const v1::PlanRequest& request, const v1::PlanResponse& got) {
  Exchange expected{"", std::make_unique<v1::PlanRequest>(request), {}, {}};
  AnswerInProcess(expected);
  ASSERT_TRUE(expected.status.ok()) << expected.status.error_message();
  v1::PlanResponse copy = got;
  ClearTiming(&copy);
  EXPECT_TRUE(MessageDifferencer::Equals(*expected.response, copy));
  EXPECT_EQ(convert::CheckPolicy(request.problem(), got), "");
}

TEST(Service, HealthReportsServing) {
  ServerProcess server;
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto health = grpc::health::v1::Health::NewStub(channel);
  for (const std::string service : {"", "gkplan.v1.Planner"}) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status status = health->Check(&context, request, &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
  }
  EXPECT_EQ(server.Stop(), 0);
}

TEST(Service, ReflectionListsThePlanner) {
  ServerProcess server;
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto reflection = grpc::reflection::v1alpha::ServerReflection::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  auto stream = reflection->ServerReflectionInfo(&context);
  grpc::reflection::v1alpha::ServerReflectionRequest list;
  list.set_list_services("");
  ASSERT_TRUE(stream->Write(list));
  grpc::reflection::v1alpha::ServerReflectionResponse listed;
  ASSERT_TRUE(stream->Read(&listed));
  std::vector<std::string> names;
  for (const auto& service : listed.list_services_response().service()) {
    names.push_back(service.name());
  }
  EXPECT_NE(std::find(names.begin(), names.end(), "gkplan.v1.Planner"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "grpc.health.v1.Health"), names.end());

  // Tooling can fetch the contract itself, e.g. to build requests from it.
  grpc::reflection::v1alpha::ServerReflectionRequest symbol;
  symbol.set_file_containing_symbol("gkplan.v1.Planner");
  ASSERT_TRUE(stream->Write(symbol));
  grpc::reflection::v1alpha::ServerReflectionResponse file;
  ASSERT_TRUE(stream->Read(&file));
  ASSERT_GT(file.file_descriptor_response().file_descriptor_proto_size(), 0);
  google::protobuf::FileDescriptorProto descriptor;
  ASSERT_TRUE(descriptor.ParseFromString(file.file_descriptor_response().file_descriptor_proto(0)));
  EXPECT_EQ(descriptor.package(), "gkplan.v1");
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(server.Stop(), 0);
}

TEST(Service, SixteenConcurrentClientsGetTheInProcessAnswers) {
  std::vector<Exchange> mix;
  const auto add = [&mix](std::string label, std::unique_ptr<google::protobuf::Message> request) {
    mix.push_back({std::move(label), std::move(request), {}, {}});
  };
  add("drawer LAO*", std::make_unique<v1::PlanRequest>(SmallPlan("drawer")));
  add("drawer VI", std::make_unique<v1::PlanRequest>(SmallPlan("drawer", v1::VALUE_ITERATION)));
  add("maybe-locked LAO*", std::make_unique<v1::PlanRequest>(SmallPlan("maybe-locked-cabinet")));
  add("locked (infeasible)", std::make_unique<v1::PlanRequest>(SmallPlan("locked-cabinet")));
  add("simulate cabinet", std::make_unique<v1::SimulateRequest>(SimulateOn("cabinet", 1, 3)));
  add("simulate fridge", std::make_unique<v1::SimulateRequest>(SimulateOn("fridge", 0, 7)));
  add("update-belief drawer",
      std::make_unique<v1::UpdateBeliefRequest>(UpdateBeliefOn("drawer", 0, 5)));
  {
    auto bad = std::make_unique<v1::PlanRequest>(SmallPlan("drawer"));
    bad->mutable_problem()->mutable_candidates(0)->mutable_edges(0)->mutable_modes(0)
        ->mutable_joint()->mutable_axis()->set_x(2.0);
    add("non-unit axis", std::move(bad));
  }
  for (auto& exchange : mix) AnswerInProcess(exchange);

  ServerProcess server;
  constexpr int kThreads = 16;
  // 50 requests a thread (800 in all); a sanitizer build, whose server is
  // TimeScale() times slower, sends fewer, but every thread still cycles
  // through the whole mix at least once.
  const int requests_per_thread =
      std::max(static_cast<int>(mix.size()), static_cast<int>(std::lround(50.0 / TimeScale())));
  std::atomic<int> mismatches{0};
  {
    std::vector<std::jthread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        ClientOptions options = Options(server);
        options.timeout = std::chrono::seconds(120);
        PlannerClient client(options);
        for (int i = 0; i < requests_per_thread; ++i) {
          const Exchange& expected = mix[static_cast<std::size_t>(t + i) % mix.size()];
          std::unique_ptr<google::protobuf::Message> got(expected.response->New());
          grpc::Status status;
          if (const auto* plan = dynamic_cast<const v1::PlanRequest*>(expected.request.get())) {
            status = client.Plan(*plan, static_cast<v1::PlanResponse*>(got.get()));
          } else if (const auto* update =
                         dynamic_cast<const v1::UpdateBeliefRequest*>(expected.request.get())) {
            status = client.UpdateBelief(*update, static_cast<v1::UpdateBeliefResponse*>(got.get()));
          } else {
            status = client.Simulate(*dynamic_cast<const v1::SimulateRequest*>(expected.request.get()),
                                     static_cast<v1::SimulateResponse*>(got.get()));
          }
          ClearTiming(got.get());
          if (const auto* plan = dynamic_cast<const v1::PlanRequest*>(expected.request.get());
              plan != nullptr && status.ok()) {
            EXPECT_EQ(convert::CheckPolicy(plan->problem(), static_cast<const v1::PlanResponse&>(*got)), "")
                << expected.label;
          }
          const bool same = status.error_code() == expected.status.error_code() &&
                            status.error_message() == expected.status.error_message() &&
                            (!status.ok() || MessageDifferencer::Equals(*expected.response, *got));
          if (!same) {
            ++mismatches;
            ADD_FAILURE() << expected.label << ": got " << status.error_code() << " "
                          << status.error_message();
          }
        }
      });
    }
  }
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_EQ(server.Stop(), 0);
}

/// The latched door of HardPlan solved by value iteration, which enumerates
/// the whole reachable belief space first: no max_expansions, and far more
/// work than any deadline of these tests allows.
v1::PlanRequest UnfinishableValueIteration() {
  v1::PlanRequest request = HardPlan();
  request.set_request_id("unfinishable");
  request.mutable_problem()->mutable_options()->set_solver(v1::VALUE_ITERATION);
  return request;
}

void ExpectBestPolicySoFar(const v1::PlanResponse& response, const std::string& who) {
  EXPECT_EQ(response.status(), v1::BUDGET_EXHAUSTED) << who;
  ASSERT_GT(response.policy().nodes_size(), 0) << who;
  EXPECT_EQ(response.policy().nodes(0).id(), 0u) << who;
  EXPECT_GT(response.stats().expansions(), 0u) << who;
}

// The contract: when the request deadline runs out the answer is the best
// policy so far with BUDGET_EXHAUSTED, from the server (which stops the
// search a margin before the client's deadline so that the answer arrives in
// time) as from the in-process CLI. Regression: the server used to stop at
// the deadline itself and answer DEADLINE_EXCEEDED.
TEST(Service, DeadlineAnswersBudgetExhaustedLikeTheInProcessCli) {
  // Under a sanitizer building and sending the policy takes longer than the
  // default 50 ms margin leaves; the margin scales with the deadline.
  const std::string margin_ms = std::to_string(Scaled(std::chrono::milliseconds(50)).count());
  ServerProcess server({"--workers", "1", "--default-budget-ms", "600000", "--answer-margin-ms", margin_ms});
  const v1::PlanRequest request = UnfinishableValueIteration();
  ClientOptions options = Options(server);
  // 300 ms in a release build; the search stops 10 % before it, which under
  // a sanitizer is too little time to answer, hence the scale.
  options.timeout = Scaled(std::chrono::milliseconds(300));
  const std::string timeout_s = std::to_string(static_cast<double>(options.timeout.count()) / 1000.0);
  PlannerClient client(options);
  v1::PlanResponse response;
  const grpc::Status status = client.Plan(request, &response);
  ASSERT_TRUE(status.ok()) << client::StatusCodeName(status.error_code()) << ": "
                           << status.error_message();
  EXPECT_EQ(response.request_id(), "unfinishable");
  ExpectBestPolicySoFar(response, "server");

  TempDir dir;
  WriteFile(dir.File("request.json"), convert::ToJson(request));
  const auto cli_plan = [&](const std::vector<std::string>& extra, const std::string& out) {
    std::vector<std::string> command = {GKPLAN_CLI_BIN, "plan", "--request", dir.File("request.json"),
                                        "--timeout", timeout_s, "--out", dir.File(out)};
    command.insert(command.end(), extra.begin(), extra.end());
    const ProcessResult result = RunProcess(command);
    EXPECT_EQ(result.exit_code, 0) << out << ": " << result.output;
    v1::PlanResponse answer;
    if (result.exit_code == 0) convert::ParseJson(ReadFile(dir.File(out)), &answer, out);
    return answer;
  };
  ExpectBestPolicySoFar(cli_plan({}, "in-process.json"), "gkplan plan --timeout " + timeout_s);
  ExpectBestPolicySoFar(cli_plan({"--server", server.address()}, "remote.json"),
                        "gkplan plan --server --timeout " + timeout_s);
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_NE(server.log().find("rpc=Plan id=unfinishable"), std::string::npos) << server.log();
  EXPECT_EQ(server.log().find("DEADLINE_EXCEEDED"), std::string::npos) << server.log();
}

TEST(Service, TwentyMillisecondDeadlineStopsAHardSearch) {
  ServerProcess server({"--workers", "1", "--max-queue", "0", "--default-budget-ms", "600000"});
  ClientOptions options = Options(server);
  options.timeout = std::chrono::milliseconds(20);
  PlannerClient hurried(options);
  v1::PlanResponse response;
  const auto start = Clock::now();
  const grpc::Status status = hurried.Plan(HardPlan(), &response);
  const double ms = MsSince(start);
  // The search stops 2 ms (10 %) before the deadline. Its answer normally
  // arrives in time; on a loaded machine it may not, and then gRPC reports
  // DEADLINE_EXCEEDED. Either way the client is not kept waiting.
  if (status.ok()) {
    ExpectBestPolicySoFar(response, "server");
  } else {
    EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  }
  EXPECT_LT(ms, 250.0 * TimeScale());

  // The only worker is free again long before the search could have ended
  // (minutes), and the next answer is the ordinary one.
  PlannerClient patient(Options(server));
  const v1::PlanRequest next = SmallPlan("drawer");
  const double wait_ms = MsUntilServed(patient, next, &response, std::chrono::seconds(5));
  EXPECT_GE(wait_ms, 0.0) << "the worker stayed busy after the deadline";
  ExpectSameAsInProcess(next, response);
  std::printf("deadline: client saw %s after %.1f ms; next request served after %.1f ms\n",
              client::StatusCodeName(status.error_code()), ms, wait_ms);
  EXPECT_EQ(server.Stop(), 0);
}

// Only a deadline that has truly passed is DEADLINE_EXCEEDED: here the
// request waits in the queue behind a search that needs minutes.
TEST(Service, DeadlinePassedWhileQueuedIsDeadlineExceeded) {
  ServerProcess server({"--workers", "1", "--max-queue", "1", "--default-budget-ms", "600000"});
  std::atomic<bool> cancel{false};
  ClientOptions hard_options = Options(server);
  hard_options.cancel = &cancel;
  PlannerClient hard_client(hard_options);
  auto hard = std::async(std::launch::async, [&] {
    v1::PlanResponse response;
    return hard_client.Plan(HardPlan(), &response);
  });
  // A small request is served in milliseconds while the worker is free; once
  // the hard search holds it, the small one queues until its deadline passes.
  ClientOptions probe_options = Options(server);
  // Scaled: under a sanitizer 200 ms can run out before the server has the
  // call, which then never queues.
  probe_options.timeout = Scaled(std::chrono::milliseconds(200));
  PlannerClient probe(probe_options);
  v1::PlanRequest small = SmallPlan("drawer");
  small.set_request_id("queued");
  grpc::Status status;
  const auto start = Clock::now();
  while (Clock::now() - start < std::chrono::seconds(30)) {
    v1::PlanResponse response;
    status = probe.Plan(small, &response);
    if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) break;
  }
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  cancel = true;
  EXPECT_EQ(hard.get().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_NE(server.log().find("rpc=Plan id=queued"), std::string::npos) << server.log();
  EXPECT_NE(server.log().find("status=DEADLINE_EXCEEDED ms="), std::string::npos) << server.log();
  EXPECT_NE(server.log().find("message=\"deadline passed while queued\""), std::string::npos)
      << server.log();
}

TEST(Service, CancellationFreesTheWorker) {
  ServerProcess server({"--workers", "1", "--max-queue", "0", "--default-budget-ms", "600000"});
  std::atomic<bool> cancel{false};
  ClientOptions options = Options(server);
  options.cancel = &cancel;
  PlannerClient cancelling(options);
  auto hard = std::async(std::launch::async, [&] {
    v1::PlanResponse response;
    return SendUntilTaken(cancelling, HardPlan(), &response);
  });
  PlannerClient probe(Options(server));
  ASSERT_TRUE(WaitUntilBusy(probe, std::chrono::seconds(30)));
  const auto cancelled_at = Clock::now();
  cancel = true;
  EXPECT_EQ(hard.get().error_code(), grpc::StatusCode::CANCELLED);

  v1::PlanResponse response;
  const v1::PlanRequest next = SmallPlan("drawer");
  const double wait_ms = MsUntilServed(probe, next, &response, std::chrono::seconds(5));
  EXPECT_GE(wait_ms, 0.0) << "the worker stayed busy after the cancellation";
  std::printf("cancel: worker free %.1f ms after the client cancelled\n", MsSince(cancelled_at));
  ExpectSameAsInProcess(next, response);
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_NE(server.log().find("rpc=Plan id=hard"), std::string::npos);
  EXPECT_NE(server.log().find("status=CANCELLED"), std::string::npos);
}

TEST(Service, BusyServerRefusesAtOnceWithResourceExhausted) {
  ServerProcess server({"--workers", "1", "--max-queue", "0", "--default-budget-ms", "600000"});
  std::atomic<bool> cancel{false};
  ClientOptions options = Options(server);
  options.cancel = &cancel;
  PlannerClient busy(options);
  auto hard = std::async(std::launch::async, [&] {
    v1::PlanResponse response;
    return SendUntilTaken(busy, HardPlan(), &response);
  });
  PlannerClient probe(Options(server));
  ASSERT_TRUE(WaitUntilBusy(probe, std::chrono::seconds(30)));
  v1::PlanResponse response;
  const auto start = Clock::now();
  const grpc::Status status = probe.Plan(SmallPlan("drawer"), &response);
  EXPECT_LT(MsSince(start), 250.0);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("--max-queue = 0"), std::string::npos)
      << status.error_message();
  cancel = true;
  hard.get();
  EXPECT_EQ(server.Stop(), 0);
}

TEST(Service, RequestsOverALimitAreRefusedNamingTheLimit) {
  const v1::PlanRequest cabinet = SmallPlan("cabinet");
  int edges = 0;
  for (const auto& candidate : cabinet.problem().candidates()) edges += candidate.edges_size();
  ServerProcess server({"--max-vertices", "8", "--max-actions", "10", "--max-expansions", "50",
                        "--max-message-bytes", "20000", "--max-edges",
                        std::to_string(2 * edges - 1)});
  PlannerClient client(Options(server));
  v1::PlanResponse response;
  const auto expect_refused = [&](const v1::PlanRequest& request, const std::string& message) {
    const grpc::Status status = client.Plan(request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << message;
    EXPECT_EQ(status.error_message(), message);
  };
  expect_refused(SmallPlan("fridge"),
                 "problem.vertices: 9 vertices exceed the server limit --max-vertices = 8");
  v1::PlanRequest doubled = cabinet;
  for (const auto& candidate : cabinet.problem().candidates()) {
    *doubled.mutable_problem()->add_candidates() = candidate;
  }
  expect_refused(doubled, "problem.candidates: " + std::to_string(2 * edges) +
                              " edges in total exceed the server limit --max-edges = " +
                              std::to_string(2 * edges - 1));
  expect_refused(SmallPlan("cabinet", v1::LAO_STAR, 20),
                 "problem.actions.sphere_samples: 20 actions exceed the server limit "
                 "--max-actions = 10");
  v1::PlanRequest greedy = cabinet;
  greedy.mutable_problem()->mutable_options()->set_max_expansions(51);
  expect_refused(greedy,
                 "problem.options.max_expansions: 51 expansions exceed the server limit "
                 "--max-expansions = 50");
  v1::PlanRequest large = cabinet;
  large.set_request_id(std::string(30000, 'x'));
  const grpc::Status too_large = client.Plan(large, &response);
  EXPECT_EQ(too_large.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(too_large.error_message().find("20000"), std::string::npos)
      << too_large.error_message();

  // None of it changes how the next request is answered.
  const v1::PlanRequest next = SmallPlan("maybe-locked-cabinet");
  ASSERT_TRUE(client.Plan(next, &response).ok());
  ExpectSameAsInProcess(next, response);
  EXPECT_EQ(server.Stop(), 0);
}

TEST(Service, SixtyFiveCandidatesExceedTheDefaultLimit) {
  const v1::PlanRequest drawer = SmallPlan("drawer");
  v1::PlanRequest many = drawer;
  many.mutable_problem()->clear_candidates();
  for (int i = 0; i < 65; ++i) {
    *many.mutable_problem()->add_candidates() = drawer.problem().candidates(i % 5);
  }
  ServerProcess server;
  PlannerClient client(Options(server));
  v1::PlanResponse response;
  const grpc::Status status = client.Plan(many, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(status.error_message(),
            "problem.candidates: 65 candidates exceed the server limit --max-candidates = 64");
  EXPECT_EQ(server.Stop(), 0);
}

TEST(Service, SigtermDrainsInFlightRequestsThenExitsZero) {
  ServerProcess server({"--workers", "1", "--max-queue", "0"});
  PlannerClient client(Options(server));
  const v1::PlanRequest capped = CappedPlan(3000);
  auto in_flight = std::async(std::launch::async, [&] {
    v1::PlanResponse response;
    const grpc::Status status = SendUntilTaken(client, capped, &response);
    return std::make_pair(status, response);
  });
  PlannerClient probe(Options(server));
  ASSERT_TRUE(WaitUntilBusy(probe, std::chrono::seconds(30)));
  EXPECT_EQ(server.Stop(), 0);
  const auto [status, response] = in_flight.get();
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.status(), v1::BUDGET_EXHAUSTED);
  EXPECT_EQ(convert::CheckPolicy(capped.problem(), response), "");
  const std::string log = server.log();
  EXPECT_NE(log.find("rpc=Plan id=capped peer=ipv4:127.0.0.1:"), std::string::npos) << log;
  EXPECT_NE(log.find("status=OK"), std::string::npos) << log;
  EXPECT_NE(log.find("expansions=" + std::to_string(response.stats().expansions()) +
                     " solution=" + std::to_string(response.stats().solution_size())),
            std::string::npos)
      << log;
}

// A call still running when --drain-ms ends is cut by gRPC's
// Server::Shutdown deadline (grpc_server_cancel_all_calls): the client sees
// UNAVAILABLE, the code PlannerClient retries on another replica
// (docs/server.md), and the server still exits 0 and logs the call.
TEST(Service, SigtermCutsACallStillRunningWhenTheDrainEndsWithUnavailable) {
  ServerProcess server({"--workers", "1", "--max-queue", "0", "--default-budget-ms", "600000", "--drain-ms", "500"});
  PlannerClient client(Options(server));
  auto in_flight = std::async(std::launch::async, [&] {
    v1::PlanResponse response;
    return SendUntilTaken(client, HardPlan(), &response);
  });
  PlannerClient probe(Options(server));
  ASSERT_TRUE(WaitUntilBusy(probe, std::chrono::seconds(30)));
  const auto signalled = Clock::now();
  EXPECT_EQ(server.Stop(), 0);
  const grpc::Status status = in_flight.get();
  std::printf("drain: the running call ended %.0f ms after SIGTERM: %s \"%s\"\n", MsSince(signalled),
              convert::StatusCodeName(status.error_code()), status.error_message().c_str());
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  EXPECT_NE(server.log().find("rpc=Plan id=hard"), std::string::npos) << server.log();
}

TEST(Service, ClientFailsOverFromADeadServer) {
  ServerProcess server;
  ClientOptions options;
  options.servers = {"127.0.0.1:" + std::to_string(UnusedPort()), server.address()};
  options.initial_backoff = std::chrono::milliseconds(10);
  PlannerClient client(options);
  const v1::PlanRequest request = SmallPlan("drawer");
  v1::PlanResponse response;
  const grpc::Status status = client.Plan(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ExpectSameAsInProcess(request, response);
  EXPECT_EQ(server.Stop(), 0);

  // With every server gone the client gives up after its attempts.
  const auto start = Clock::now();
  EXPECT_EQ(client.Plan(request, &response).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_LT(MsSince(start), 30000.0);
}

}  // namespace
}  // namespace gkplan::testing
