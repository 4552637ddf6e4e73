// SPDX-License-Identifier: Apache-2.0
// gkplan-server: the stateless gkplan.v1.Planner gRPC service (docs/design.md §1),
// plus grpc.health.v1.Health and server reflection.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/problem.h"

namespace gkplan::server {

/// Per-request size limits. A request over one is refused with
/// RESOURCE_EXHAUSTED naming the field, its value and the flag of the limit.
struct ServerLimits {
  std::size_t max_message_bytes = 4u << 20;  ///< [bytes] of one received message
  std::size_t max_vertices = 256;            ///< vertices of the problem
  std::size_t max_candidates = kMaxCandidates;  ///< candidate mechanisms (at most kMaxCandidates)
  std::size_t max_edges = 4096;              ///< edges summed over all candidates
  std::size_t max_actions = 512;             ///< forces of the action set
  std::uint64_t max_expansions = kDefaultMaxExpansions;  ///< belief-state expansions of one Plan
};

struct ServerConfig {
  /// ADDR:PORT to listen on; port 0 picks a free one.
  std::string listen = "127.0.0.1:50051";
  /// Planning threads; 0 = one per core.
  unsigned workers = 0;
  /// Requests accepted beyond the busy workers; past it RESOURCE_EXHAUSTED.
  std::size_t max_queue = 128;
  /// Planning budget of a request that carries no deadline [ms].
  std::chrono::milliseconds default_budget{10000};
  /// The most time the search of a request with a deadline stops before it,
  /// to build and send its best policy so far (it never takes more than 10 %
  /// of the time left) [ms].
  std::chrono::milliseconds answer_margin{50};
  /// Plaintext `HOST:PORT` serving grpc.health.v1.Health only (no tokens, no
  /// TLS) for probes and load balancers; empty = none; port 0 picks a free one.
  std::string health_listen;
  /// On SIGTERM, how long health reports NOT_SERVING while calls are still
  /// accepted, so that load balancers move traffic away first [ms].
  std::chrono::milliseconds shutdown_delay{0};
  /// How long SIGTERM waits for in-flight requests before cancelling them [ms].
  std::chrono::milliseconds drain_timeout{30000};
  /// How often in-flight calls are checked for client cancellation [ms].
  std::chrono::milliseconds cancel_poll{5};
  /// A request that can make at most this many SIM calls (Simulate: 1;
  /// UpdateBelief: one per candidate; Plan: expansion cap × candidates ×
  /// actions) runs inline on gRPC's thread when a worker is free, without the
  /// hand-off to a planning thread; 0 = never inline.
  std::uint64_t inline_max_sim_calls = 20000;
  /// PEM files. TLS when `tls_cert` is set; mutual TLS when `client_ca` is too.
  std::string tls_cert;
  std::string tls_key;
  std::string client_ca;
  /// Bearer tokens, one a line: `TOKEN` or `ROBOT-NAME TOKEN`; empty = no tokens.
  std::string tokens_file;
  ServerLimits limits;
};

/// Checks a configuration before anything is started.
/// @throws InvalidArgument naming the flag and its value (e.g. max_candidates
///   above kMaxCandidates, a key without a certificate, tokens without TLS).
void ValidateConfig(const ServerConfig& config);

/// Serves until SIGTERM or SIGINT; then health turns NOT_SERVING (on both
/// ports), calls are still accepted for `shutdown_delay`, then refused, and
/// in-flight ones finish (up to `drain_timeout`); returns 0. Prints
/// `listening on HOST:PORT` as the first line of stdout once it accepts calls,
/// and `health on HOST:PORT` as the second when `health_listen` is set.
/// Must be called before any other thread of the process is started: it
/// blocks SIGTERM and SIGINT so that only it receives them.
/// @throws InvalidArgument for a bad configuration or unreadable files.
/// @returns the process exit code (1 when an address cannot be bound).
int RunServer(const ServerConfig& config);

}  // namespace gkplan::server
