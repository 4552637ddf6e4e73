// SPDX-License-Identifier: Apache-2.0
// The gRPC client of gkplan-server: PlannerClient (TLS, mutual TLS, bearer
// token, deadlines, retries of UNAVAILABLE with exponential backoff, failover
// between several servers) and the CLI's remote backend built on it.
#pragma once

#include <grpcpp/channel.h>
#include <grpcpp/support/status.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "client/backend.h"
#include "client/cli.h"
#include "gkplan/v1/gkplan.grpc.pb.h"

namespace gkplan::client {

struct ClientOptions {
  /// gkplan-server addresses (`host:port`, or any gRPC target such as
  /// `dns:///name:port`); at least one. See `round_robin` for the order.
  std::vector<std::string> servers;
  /// false: every request starts at the server that answered last, the others
  /// are for failover. true: requests take the servers in turn (client-side
  /// load balancing over replicas), and a name resolving to several
  /// addresses (a Kubernetes headless Service) is balanced over all of them.
  bool round_robin = false;
  /// TLS: PEM file of the CA that signed the servers' certificates. TLS is on
  /// when this or `tls_cert` is set (no CA = the system's roots).
  std::string tls_ca;
  std::string tls_cert;  ///< PEM client certificate chain (mutual TLS)
  std::string tls_key;   ///< PEM client private key (mutual TLS)
  /// Expected name in the servers' certificates; empty = the address's host.
  std::string tls_server_name;
  /// Sent as `authorization: Bearer TOKEN` on every call; empty = none.
  std::string token;
  /// Deadline of one request, retries included [ms]; 0 = none.
  std::chrono::milliseconds timeout{0};
  /// Calls made for one request before an UNAVAILABLE is returned (≥ 1).
  int max_attempts = 5;
  /// Wait after every server failed once [ms]; doubles per round up to
  /// `max_backoff`, which also caps how long a channel waits before it
  /// reconnects to a server that went away (gRPC's own default is 120 s).
  std::chrono::milliseconds initial_backoff{50};
  std::chrono::milliseconds max_backoff{2000};
  /// Largest response accepted [bytes].
  int max_response_bytes = 64 << 20;
  /// Set from any thread to cancel the running request (CANCELLED); must
  /// outlive the client. nullptr = not cancellable.
  const std::atomic<bool>* cancel = nullptr;
  /// Without `cancel`, calls use gRPC's blocking API, whose calling thread
  /// receives the answer itself; false = the callback API, whose answer
  /// arrives on gRPC's thread and wakes the caller (one hand-off more; kept
  /// to measure the difference, `gkplan bench-server --callback-api`).
  bool blocking_calls = true;
};

/// Thread-safe: one client may serve many threads at once. Failed calls are
/// retried only on UNAVAILABLE (the server is unreachable, draining or died
/// with the call) and on a CANCELLED this client did not cause (a server
/// shutting down drops calls it had received but not started that way);
/// planning is stateless, so a retry is always safe. Each retry goes to the
/// next server.
class PlannerClient {
 public:
  /// @throws InvalidArgument when `servers` is empty, `max_attempts` < 1, a PEM
  ///   file cannot be read, or only one of `tls_cert` and `tls_key` is given.
  explicit PlannerClient(ClientOptions options);

  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response);
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request,
                            v1::UpdateBeliefResponse* response);
  grpc::Status Simulate(const v1::SimulateRequest& request, v1::SimulateResponse* response);

  const ClientOptions& options() const { return options_; }

 private:
  /// `start` begins the call on the callback API (used when a cancel flag is
  /// watched); `blocking` makes it on the blocking API, whose calling thread
  /// polls for the answer itself: one thread wake-up less per call.
  template <typename Request, typename Response, typename Start, typename Blocking>
  grpc::Status Invoke(const Request& request, Response* response, Start start, Blocking blocking);

  ClientOptions options_;
  std::vector<std::unique_ptr<v1::Planner::Stub>> stubs_;  ///< one per server
  std::atomic<std::size_t> preferred_{0};  ///< the server that answered last
  std::atomic<std::size_t> next_{0};       ///< round robin: the next request's first server
};

/// The bearer token held in `path`: the last field of its first non-blank,
/// non-`#` line (so the server's `ROBOT TOKEN` lines work as they are).
/// @throws InvalidArgument when the file cannot be read or holds no token.
std::string ReadTokenFile(const std::string& path);

/// ClientOptions from the CLI's backend options (`timeout_s` [s], `token_file`).
/// @throws InvalidArgument when the token file cannot be read.
ClientOptions ClientOptionsFrom(const BackendOptions& options);

/// A backend that sends every request to `options.servers` over gRPC, with
/// TLS (`tls_ca`, `tls_cert`, `tls_key`), a bearer token (`token_file`) and a
/// per-request deadline (`timeout_s`) when given.
/// @throws InvalidArgument for unusable options (e.g. an unreadable PEM file).
std::unique_ptr<PlannerBackend> MakeRemoteBackend(const BackendOptions& options);
/// The same from full client options (e.g. `max_attempts = 1` for a benchmark).
/// @throws InvalidArgument as PlannerClient's constructor.
std::unique_ptr<PlannerBackend> MakeRemoteBackend(ClientOptions options);

/// `record` and `replay` (client/record_replay.cc): store requests with the
/// answers a server gave, and check that a server still gives them.
void RegisterRecordReplayCommands(CLI::App& app, CliContext& ctx);
/// `bench-server` (client/bench_server.cc): a closed-loop load generator.
void RegisterBenchServerCommand(CLI::App& app, CliContext& ctx);

}  // namespace gkplan::client
