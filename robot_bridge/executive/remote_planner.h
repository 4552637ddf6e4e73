// SPDX-License-Identifier: Apache-2.0
// The planning service over gRPC (gkplan_executive_remote): the CLI's
// PlannerClient (TLS, token, failover between several addresses) inside a
// RetryingPlanner (backoff on UNAVAILABLE and DEADLINE_EXCEEDED). Kept out of
// gkplan_executive so that the loop itself links no gRPC client code.
#pragma once

#include <memory>

#include "client/remote.h"
#include "robot_bridge/executive/planner.h"

namespace gkplan::executive {

struct RemotePlannerOptions {
  /// Addresses, TLS, token, per-call deadline. PlannerClient itself fails
  /// over between the addresses on UNAVAILABLE (`client.max_attempts` calls,
  /// with its own backoff); `retry` then retries the whole call, also on
  /// DEADLINE_EXCEEDED.
  client::ClientOptions client;
  RetryOptions retry;
};

/// @throws InvalidArgument as PlannerClient's constructor (no address, an
///   unreadable PEM file) or RetryingPlanner's.
std::unique_ptr<Planner> MakeRemotePlanner(RemotePlannerOptions options);

}  // namespace gkplan::executive
