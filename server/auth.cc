// SPDX-License-Identifier: Apache-2.0
#include "server/auth.h"

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <string_view>

#include "core/gkgraph/types.h"

namespace gkplan::server {
namespace {

constexpr std::string_view kBearer = "Bearer ";

/// Equal strings, in time that depends on the lengths only.
bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return diff == 0;
}

}  // namespace

std::vector<Token> LoadTokens(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InvalidArgument(fmt::format("--tokens {}: cannot be read", path));
  std::vector<Token> tokens;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::vector<std::string> words;
    for (std::string word; fields >> word;) words.push_back(word);
    if (words.empty() || words[0].front() == '#') continue;
    if (words.size() > 2) {
      throw InvalidArgument(fmt::format("--tokens {}:{}: {} fields; expected TOKEN or ROBOT TOKEN",
                                        path, number, words.size()));
    }
    if (words.size() == 1) {
      tokens.push_back({"-", words[0]});
    } else {
      tokens.push_back({words[0], words[1]});
    }
  }
  if (tokens.empty()) throw InvalidArgument(fmt::format("--tokens {}: holds no token", path));
  return tokens;
}

TokenAuthProcessor::TokenAuthProcessor(std::vector<Token> tokens) : tokens_(std::move(tokens)) {}

grpc::Status TokenAuthProcessor::Process(const InputMetadata& auth_metadata,
                                         grpc::AuthContext* context,
                                         OutputMetadata* consumed_auth_metadata,
                                         OutputMetadata* response_metadata) {
  const auto it = auth_metadata.find("authorization");
  if (it == auth_metadata.end()) {
    return {grpc::StatusCode::UNAUTHENTICATED,
            "missing bearer token: send metadata 'authorization: Bearer TOKEN'"};
  }
  const std::string_view value(it->second.data(), it->second.size());
  if (value.substr(0, kBearer.size()) != kBearer) {
    return {grpc::StatusCode::UNAUTHENTICATED,
            "authorization metadata is not of the form 'Bearer TOKEN'"};
  }
  const std::string_view secret = value.substr(kBearer.size());
  const Token* match = nullptr;
  for (const auto& token : tokens_) {
    // No early exit: every token is compared, whichever matches.
    if (ConstantTimeEquals(secret, token.secret)) match = &token;
  }
  if (match == nullptr) return {grpc::StatusCode::UNAUTHENTICATED, "unknown bearer token"};
  context->AddProperty(kRobotProperty, match->robot);
  consumed_auth_metadata->insert({std::string(it->first.data(), it->first.size()),
                                  std::string(value)});
  return grpc::Status::OK;
}

}  // namespace gkplan::server
