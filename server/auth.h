// SPDX-License-Identifier: Apache-2.0
// Bearer-token authentication of every call (Planner, health, reflection),
// run by gRPC's security layer before a handler sees the call.
#pragma once

#include <grpcpp/security/auth_metadata_processor.h>

#include <string>
#include <vector>

namespace gkplan::server {

/// The auth-context property that carries the robot name of an accepted token.
inline constexpr char kRobotProperty[] = "gkplan-robot";

struct Token {
  std::string robot;  ///< who holds it; "-" when the line named no one
  std::string secret;
};

/// Reads a tokens file: one token a line, `TOKEN` or `ROBOT-NAME TOKEN`;
/// blank lines and lines starting with `#` are skipped.
/// @throws InvalidArgument when the file cannot be read, a line has more than
///   two fields, or the file holds no token.
std::vector<Token> LoadTokens(const std::string& path);

/// Accepts a call whose `authorization` metadata is `Bearer TOKEN` for a known
/// token (compared in constant time), and records the robot name in the auth
/// context; refuses any other call with UNAUTHENTICATED.
class TokenAuthProcessor final : public grpc::AuthMetadataProcessor {
 public:
  explicit TokenAuthProcessor(std::vector<Token> tokens);

  /// A lookup in memory: runs inline on the transport thread.
  bool IsBlocking() const override { return false; }

  grpc::Status Process(const InputMetadata& auth_metadata, grpc::AuthContext* context,
                       OutputMetadata* consumed_auth_metadata,
                       OutputMetadata* response_metadata) override;

 private:
  std::vector<Token> tokens_;
};

}  // namespace gkplan::server
