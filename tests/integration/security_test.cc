// SPDX-License-Identifier: Apache-2.0
// TLS, mutual TLS and bearer tokens, with a throwaway CA made by openssl at
// test time: the right credentials work, wrong or missing ones are refused.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "client/remote.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "proto/convert/convert.h"
#include "proto/convert/policy_check.h"
#include "tests/integration/server_process.h"
#include "tests/integration/test_requests.h"

namespace gkplan::testing {
namespace {

using client::ClientOptions;
using client::PlannerClient;

/// A CA with a server certificate (CN localhost, SAN localhost and
/// 127.0.0.1) and a client certificate, plus a second, untrusted CA with a
/// client certificate of its own.
class Pki {
 public:
  Pki() {
    const std::string d = dir_.path();
    WriteFile(dir_.File("server.ext"), "subjectAltName=DNS:localhost,IP:127.0.0.1\n");
    WriteFile(dir_.File("client.ext"), "extendedKeyUsage=clientAuth\n");
    const std::string key = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    const std::string script =
        "set -e; cd '" + d + "'; "
        "openssl req -x509" + key + " -keyout ca.key -out ca.crt -days 1 -subj /CN=gkplan-test-ca; "
        "openssl req -x509" + key + " -keyout other-ca.key -out other-ca.crt -days 1 "
        "-subj /CN=gkplan-other-ca; "
        "openssl req" + key + " -keyout server.key -out server.csr -subj /CN=localhost; "
        "openssl x509 -req -in server.csr -CA ca.crt -CAkey ca.key -CAcreateserial "
        "-out server.crt -days 1 -extfile server.ext; "
        "openssl req" + key + " -keyout client.key -out client.csr -subj /CN=robot-1; "
        "openssl x509 -req -in client.csr -CA ca.crt -CAkey ca.key -CAcreateserial "
        "-out client.crt -days 1 -extfile client.ext; "
        "openssl req" + key + " -keyout other-client.key -out other-client.csr -subj /CN=intruder; "
        "openssl x509 -req -in other-client.csr -CA other-ca.crt -CAkey other-ca.key "
        "-CAcreateserial -out other-client.crt -days 1 -extfile client.ext; "
        "printf '# robots\\nrobot-1 s3cret-token-1\\n\\nbare-token-2\\n' > tokens";
    const std::string command = "sh -c \"" + script + "\" > '" + d + "/openssl.log' 2>&1";
    ok_ = std::system(command.c_str()) == 0;
  }
  bool ok() const { return ok_; }
  std::string File(const std::string& name) const { return dir_.File(name); }
  std::string log() const { return ReadFile(dir_.File("openssl.log")); }

 private:
  TempDir dir_;
  bool ok_ = false;
};

class Security : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(pki_.ok()) << pki_.log(); }

  std::vector<std::string> TlsFlags() const {
    return {"--tls-cert", pki_.File("server.crt"), "--tls-key", pki_.File("server.key")};
  }
  ClientOptions Client(const ServerProcess& server) const {
    ClientOptions options;
    options.servers = {server.address()};
    options.max_attempts = 1;
    options.timeout = std::chrono::seconds(60);
    return options;
  }
  static grpc::Status Call(const ClientOptions& options) {
    PlannerClient client(options);
    v1::PlanResponse response;
    const v1::PlanRequest request = SmallPlan("maybe-locked-cabinet");
    const grpc::Status status = client.Plan(request, &response);
    if (status.ok()) {
      EXPECT_EQ(convert::CheckPolicy(request.problem(), response), "");
    }
    return status;
  }

  Pki pki_;
};

TEST_F(Security, TlsServerAnswersAClientThatTrustsItsCa) {
  ServerProcess server(TlsFlags());
  ClientOptions options = Client(server);
  options.tls_ca = pki_.File("ca.crt");
  const grpc::Status status = Call(options);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(Security, TlsServerRefusesPlaintextAndClientsOfAnotherCa) {
  ServerProcess server(TlsFlags());
  ClientOptions plaintext = Client(server);
  EXPECT_EQ(Call(plaintext).error_code(), grpc::StatusCode::UNAVAILABLE);
  ClientOptions wrong_ca = Client(server);
  wrong_ca.tls_ca = pki_.File("other-ca.crt");
  EXPECT_EQ(Call(wrong_ca).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(Security, MutualTlsAcceptsOnlyCertificatesOfTheClientCa) {
  auto flags = TlsFlags();
  flags.insert(flags.end(), {"--client-ca", pki_.File("ca.crt")});
  ServerProcess server(flags);

  ClientOptions good = Client(server);
  good.tls_ca = pki_.File("ca.crt");
  good.tls_cert = pki_.File("client.crt");
  good.tls_key = pki_.File("client.key");
  const grpc::Status status = Call(good);
  EXPECT_TRUE(status.ok()) << status.error_message();

  ClientOptions no_certificate = Client(server);
  no_certificate.tls_ca = pki_.File("ca.crt");
  EXPECT_EQ(Call(no_certificate).error_code(), grpc::StatusCode::UNAVAILABLE);

  ClientOptions foreign = good;
  foreign.tls_cert = pki_.File("other-client.crt");
  foreign.tls_key = pki_.File("other-client.key");
  EXPECT_EQ(Call(foreign).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(Security, BearerTokensAreCheckedOnEveryCall) {
  auto flags = TlsFlags();
  flags.insert(flags.end(), {"--tokens", pki_.File("tokens")});
  ServerProcess server(flags);
  ClientOptions options = Client(server);
  options.tls_ca = pki_.File("ca.crt");

  options.token = "s3cret-token-1";
  grpc::Status status = Call(options);
  EXPECT_TRUE(status.ok()) << status.error_message();
  options.token = "bare-token-2";
  status = Call(options);
  EXPECT_TRUE(status.ok()) << status.error_message();

  options.token = "s3cret-token-2";
  status = Call(options);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(status.error_message(), "unknown bearer token");
  options.token.clear();
  status = Call(options);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(status.error_message(),
            "missing bearer token: send metadata 'authorization: Bearer TOKEN'");

  // The standard services are behind the tokens too.
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadFile(pki_.File("ca.crt"));
  auto health = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(server.address(), grpc::SslCredentials(ssl)));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  grpc::health::v1::HealthCheckResponse serving;
  EXPECT_EQ(health->Check(&context, {}, &serving).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);

  EXPECT_EQ(server.Stop(), 0);
  // The log names the robot a token belongs to.
  EXPECT_NE(server.log().find("robot=robot-1 status=OK"), std::string::npos) << server.log();
}

TEST_F(Security, CliPlansThroughMutualTlsWithATokenFile) {
  auto flags = TlsFlags();
  flags.insert(flags.end(), {"--client-ca", pki_.File("ca.crt"), "--tokens", pki_.File("tokens")});
  ServerProcess server(flags);
  TempDir dir;
  WriteFile(dir.File("request.json"), convert::ToJson(SmallPlan("drawer")));
  // The server's tokens file works as the client's: its first token is used.
  const std::vector<std::string> command = {
      GKPLAN_CLI_BIN, "plan", "--request", dir.File("request.json"), "--out",
      dir.File("response.json"), "--server", server.address(), "--tls-ca", pki_.File("ca.crt"),
      "--tls-cert", pki_.File("client.crt"), "--tls-key", pki_.File("client.key"),
      "--token-file", pki_.File("tokens"), "--timeout", "60"};
  const ProcessResult result = RunProcess(command);
  EXPECT_EQ(result.exit_code, 0) << result.output;
  v1::PlanResponse response;
  convert::ParseJson(ReadFile(dir.File("response.json")), &response, "response.json");
  EXPECT_EQ(response.request_id(), "drawer-small");
  EXPECT_EQ(response.status(), v1::OPTIMAL);
  EXPECT_EQ(convert::CheckPolicy(SmallPlan("drawer").problem(), response), "");

  // Without the token the CLI reports the server's refusal, exit 1.
  std::vector<std::string> no_token(command.begin(), command.end() - 4);
  const ProcessResult refused = RunProcess(no_token);
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find("UNAUTHENTICATED: missing bearer token"), std::string::npos)
      << refused.output;
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(Security, TokensWithoutTlsAreRefusedAtStartup) {
  const ProcessResult result = RunServerExpectingExit({"--tokens", pki_.File("tokens")});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.output.find("bearer tokens need TLS"), std::string::npos) << result.output;
}

}  // namespace
}  // namespace gkplan::testing
