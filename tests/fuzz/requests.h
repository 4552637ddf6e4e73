// SPDX-License-Identifier: Apache-2.0
// The server's path for one decoded request, shared by the request fuzz
// targets: size limits first (server/limits.h), then the shared handler
// (proto/convert), which validates and, for a valid request, plans or
// simulates. Planning gets a small expansion budget so one input costs
// milliseconds.
#pragma once

#include <cstdint>

#include "server/server.h"

namespace gkplan::fuzz {

/// Belief-state expansions one fuzzed Plan may use.
inline constexpr std::uint64_t kFuzzExpansions = 50;

/// Limits under which a fuzzed request is planned: smaller than the server's
/// defaults, so that a valid input stays cheap. Requests over them are still
/// validated (FromProto), only not planned.
inline server::ServerLimits FuzzLimits() {
  server::ServerLimits limits;
  limits.max_vertices = 32;
  limits.max_candidates = 8;
  limits.max_edges = 64;
  limits.max_actions = 32;
  limits.max_expansions = kFuzzExpansions;
  return limits;
}

}  // namespace gkplan::fuzz
