// SPDX-License-Identifier: Apache-2.0
// Scale-out on loopback with real processes: gkplan-server replicas with
// their health ports, behind real nginx (deploy/nginx/) or balanced by
// PlannerClient itself; 2,000 Plan requests from 32 client threads while a
// replica is killed, restarted or sent SIGTERM.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <future>
#include <memory>

#include "client/remote.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "proto/convert/policy_check.h"
#include "tests/deploy/cluster.h"
#include "tests/integration/server_process.h"
#include "tests/integration/test_requests.h"

namespace gkplan::testing {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kRequests = 2000;
constexpr int kClients = 32;
constexpr int kReplicas = 3;
/// What every replica must serve of the 2,000 for "a share": nginx and the
/// client both go round robin, so each gets about a third (667).
constexpr int kMinShare = 100;

std::string Describe(const std::map<std::string, std::pair<int, std::string>>& failures) {
  std::string text;
  for (const auto& [code, what] : failures) {
    text += code + " x" + std::to_string(what.first) + " (first: " + what.second + ") ";
  }
  return text;
}

// ---------------------------------------------------------------------------
// The health port alone.

TEST(HealthPort, AnswersServingWithoutTlsOrTokensWhileThePlannerPortNeedsBoth) {
  TempDir pki;
  const std::string script =
      "cd '" + pki.path() + "' && openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 "
      "-nodes -keyout server.key -out server.crt -days 1 -subj /CN=localhost "
      "-addext subjectAltName=DNS:localhost,IP:127.0.0.1 > openssl.log 2>&1 && "
      "printf 'robot-1 s3cret\\n' > tokens";
  ASSERT_EQ(std::system(script.c_str()), 0) << ReadFile(pki.File("openssl.log"));
  Replica replica({"--tls-cert", pki.File("server.crt"), "--tls-key", pki.File("server.key"),
                   "--tokens", pki.File("tokens")});

  EXPECT_EQ(HealthOf(replica.health_address()), "SERVING");
  EXPECT_EQ(HealthOf(replica.health_address(), "gkplan.v1.Planner"), "SERVING");
  EXPECT_EQ(HealthOf(replica.health_address(), "no.such.Service"), "NOT_FOUND");
  // The planner port speaks TLS only: plaintext health checks do not get through.
  EXPECT_EQ(HealthOf(replica.address()), "UNAVAILABLE");
  // Over TLS but without a token, health is refused there as every other call.
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadFile(pki.File("server.crt"));
  grpc::ChannelArguments args;
  args.SetSslTargetNameOverride("localhost");
  auto tls = grpc::CreateCustomChannel(replica.address(), grpc::SslCredentials(ssl), args);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  grpc::health::v1::HealthCheckResponse response;
  EXPECT_EQ(grpc::health::v1::Health::NewStub(tls)
                ->Check(&context, grpc::health::v1::HealthCheckRequest(), &response)
                .error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
}

TEST(HealthPort, RefusesPlanAndReflection) {
  Replica replica;
  client::ClientOptions options;
  options.servers = {replica.health_address()};
  options.max_attempts = 1;
  options.timeout = std::chrono::seconds(30);
  client::PlannerClient client(options);
  v1::PlanResponse response;
  const grpc::Status plan = client.Plan(SmallPlan("drawer"), &response);
  EXPECT_EQ(plan.error_code(), grpc::StatusCode::UNIMPLEMENTED) << plan.error_message();

  auto channel = grpc::CreateChannel(replica.health_address(), grpc::InsecureChannelCredentials());
  auto reflection = grpc::reflection::v1alpha::ServerReflection::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  auto stream = reflection->ServerReflectionInfo(&context);
  grpc::reflection::v1alpha::ServerReflectionRequest list;
  list.set_list_services("");
  stream->Write(list);
  stream->WritesDone();
  grpc::reflection::v1alpha::ServerReflectionResponse listed;
  EXPECT_FALSE(stream->Read(&listed));
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNIMPLEMENTED);

  // The planner port still plans.
  options.servers = {replica.address()};
  client::PlannerClient planner(options);
  const grpc::Status served = planner.Plan(SmallPlan("drawer"), &response);
  EXPECT_TRUE(served.ok()) << served.error_message();
}

TEST(HealthPort, ServerRefusesToStartWhenTheHealthAddressIsTaken) {
  Replica other;
  const ProcessResult result = RunServerExpectingExit({"--health-listen", other.address()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("cannot listen on --health-listen " + other.address()),
            std::string::npos)
      << result.output;
}

TEST(HealthPort, NegativeShutdownDelayIsRefusedNamingTheFlag) {
  const ProcessResult result = RunServerExpectingExit({"--shutdown-delay-ms", "-1"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.output.find("--shutdown-delay-ms = -1: expected >= 0"), std::string::npos)
      << result.output;
}

TEST(HealthPort, SigtermTurnsItNotServingWhileThePlannerStillAnswersForTheDelay) {
  Replica replica({"--shutdown-delay-ms", "2000"});
  ASSERT_EQ(HealthOf(replica.health_address()), "SERVING");
  replica.SendSigterm();
  const auto start = Clock::now();
  while (HealthOf(replica.health_address()) != "NOT_SERVING" &&
         Clock::now() - start < std::chrono::seconds(10)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(HealthOf(replica.health_address(), "gkplan.v1.Planner"), "NOT_SERVING");
  client::ClientOptions options;
  options.servers = {replica.address()};
  options.max_attempts = 1;
  options.timeout = std::chrono::seconds(30);
  client::PlannerClient client(options);
  v1::PlanResponse response;
  const grpc::Status status = client.Plan(SmallPlan("drawer"), &response);
  const double since_signal_s = std::chrono::duration<double>(Clock::now() - start).count();
  // Only meaningful inside the 2 s delay; a machine slow enough to take longer
  // shows the planner's refusal instead, which this message explains.
  EXPECT_TRUE(status.ok()) << status.error_message() << " (" << since_signal_s
                           << " s after SIGTERM)";
  EXPECT_EQ(replica.Wait(), 0);
  const std::string log = replica.log();
  const auto not_serving = log.find("health NOT_SERVING; still accepting calls for 2000 ms");
  const auto refusing = log.find("refusing new calls");
  ASSERT_NE(not_serving, std::string::npos) << log;
  ASSERT_NE(refusing, std::string::npos) << log;
  EXPECT_LT(not_serving, refusing);
}

// ---------------------------------------------------------------------------
// Three replicas, behind nginx or balanced by the client.

enum class Route { kNginx, kClientRoundRobin };

std::string RouteName(const ::testing::TestParamInfo<Route>& info) {
  return info.param == Route::kNginx ? "ThroughNginx" : "ClientRoundRobin";
}

class ScaleOut : public ::testing::TestWithParam<Route> {
 protected:
  void Start(const std::vector<std::string>& replica_args = {}) {
    std::vector<std::string> addresses;
    for (int i = 0; i < kReplicas; ++i) {
      replicas_.push_back(std::make_unique<Replica>(replica_args));
      addresses.push_back(replicas_.back()->address());
    }
    if (GetParam() == Route::kNginx) {
      nginx_ = std::make_unique<Nginx>(addresses);
      ASSERT_TRUE(WaitUntilServing(nginx_->address(), std::chrono::seconds(30)))
          << nginx_->error_log();
    }
  }

  client::ClientOptions Client() const {
    client::ClientOptions options;
    if (nginx_) {
      options.servers = {nginx_->address()};
    } else {
      for (const auto& replica : replicas_) options.servers.push_back(replica->address());
      options.round_robin = true;
    }
    options.timeout = std::chrono::seconds(30);
    options.max_attempts = 6;
    options.initial_backoff = std::chrono::milliseconds(20);
    options.max_backoff = std::chrono::milliseconds(500);
    return options;
  }

  std::string Logs() const {
    std::string text = nginx_ ? "nginx: " + nginx_->error_log() + "\n" : "";
    for (std::size_t i = 0; i < replicas_.size(); ++i) {
      const std::string log = replicas_[i]->log();
      text += "replica " + std::to_string(i) + " (last 2000 chars): " +
              log.substr(log.size() > 2000 ? log.size() - 2000 : 0) + "\n";
    }
    return text;
  }

  void ExpectEveryRequestServed(const PlanLoad& load) {
    EXPECT_EQ(load.ok(), kRequests) << Describe(load.failures()) << Logs();
    EXPECT_TRUE(load.failures().empty()) << Describe(load.failures());
  }

  const v1::PlanRequest request_ = SmallPlan("drawer");
  std::vector<std::unique_ptr<Replica>> replicas_;
  std::unique_ptr<Nginx> nginx_;
};

TEST_P(ScaleOut, TwoThousandRequestsFromThirtyTwoClientsAllSucceedOnEveryReplica) {
  Start();
  PlanLoad load(Client(), request_, kRequests, kClients);
  load.Join();
  ExpectEveryRequestServed(load);
  int served = 0;
  for (const auto& replica : replicas_) {
    EXPECT_GE(replica->ServedPlans(), kMinShare) << Logs();
    served += replica->ServedPlans();
  }
  // Nothing served twice or lost on the way: the replicas' logs add up.
  EXPECT_EQ(served, kRequests);
}

TEST_P(ScaleOut, AReplicaKilledMidRunCostsNoRequestAndServesAgainOnceRestarted) {
  Start();
  PlanLoad load(Client(), request_, kRequests, kClients);
  Replica& victim = *replicas_[1];
  ASSERT_TRUE(load.WaitFinished(kRequests / 3));
  const int served_before = victim.ServedPlans();
  victim.Kill();
  ASSERT_TRUE(load.WaitFinished(kRequests * 2 / 3));
  victim.Restart();
  load.Join();
  ExpectEveryRequestServed(load);
  EXPECT_GT(served_before, 0);

  // Restarted on the same port, it takes its share again: nginx retries it
  // after fail_timeout (2 s), the client's channel reconnects within max_backoff.
  client::PlannerClient client(Client());
  const auto start = Clock::now();
  while (victim.ServedPlans() == 0 && Clock::now() - start < std::chrono::seconds(30)) {
    v1::PlanResponse response;
    const grpc::Status status = client.Plan(request_, &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
  }
  EXPECT_GT(victim.ServedPlans(), 0) << Logs();
}

TEST_P(ScaleOut, SigtermUnderLoadTurnsHealthNotServingFirstThenDrainsWithoutAFailedRequest) {
  Start({"--shutdown-delay-ms", "500"});
  PlanLoad load(Client(), request_, kRequests, kClients);
  Replica& victim = *replicas_[1];
  ASSERT_TRUE(load.WaitFinished(kRequests / 10));
  ASSERT_EQ(HealthOf(victim.health_address()), "SERVING");
  // One long call straight to the victim, surely in flight when it stops
  // accepting: 1000 latched-door expansions take seconds, the delay 0.5 s.
  client::ClientOptions direct;
  direct.servers = {victim.address()};
  direct.max_attempts = 1;
  direct.timeout = std::chrono::seconds(60);
  const v1::PlanRequest capped = CappedPlan(1000);
  auto in_flight = std::async(std::launch::async, [&] {
    client::PlannerClient client(direct);
    v1::PlanResponse response;
    const grpc::Status status = client.Plan(capped, &response);
    return std::make_pair(status, response);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  victim.SendSigterm();
  const auto start = Clock::now();
  std::string health;
  while ((health = HealthOf(victim.health_address())) == "SERVING" &&
         Clock::now() - start < std::chrono::seconds(10)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(health, "NOT_SERVING");
  while (victim.log().find("refusing new calls") == std::string::npos &&
         Clock::now() - start < std::chrono::seconds(10)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // The premise: the replica stopped accepting under load, not after it.
  EXPECT_LT(load.finished(), kRequests);
  EXPECT_EQ(victim.Wait(), 0) << victim.log();
  load.Join();
  ExpectEveryRequestServed(load);
  const auto [status, response] = in_flight.get();
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.status(), v1::BUDGET_EXHAUSTED);
  EXPECT_EQ(convert::CheckPolicy(capped.problem(), response), "");

  // The log tells the order: health first, then no new calls, then the calls
  // already accepted finish (answered OK after "refusing new calls").
  const std::string log = victim.log();
  const auto not_serving = log.find("health NOT_SERVING");
  const auto refusing = log.find("refusing new calls");
  ASSERT_NE(not_serving, std::string::npos) << log;
  ASSERT_NE(refusing, std::string::npos) << log;
  EXPECT_LT(not_serving, refusing);
  const std::string after = log.substr(refusing);
  EXPECT_NE(after.find(" rpc=Plan id=capped "), std::string::npos)
      << "the long call did not finish after the replica stopped accepting: " << after;
  EXPECT_EQ(after.find(" status=CANCELLED "), std::string::npos) << after;
  EXPECT_NE(after.find("stopped"), std::string::npos) << after;
}

INSTANTIATE_TEST_SUITE_P(Deploy, ScaleOut,
                         ::testing::Values(Route::kNginx, Route::kClientRoundRobin), RouteName);

}  // namespace
}  // namespace gkplan::testing
