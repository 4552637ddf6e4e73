// SPDX-License-Identifier: Apache-2.0
// Where the CLI's requests go: the in-process planner (the same handlers as
// gkplan-server) or one or more remote gkplan-server instances.
#pragma once

#include <grpcpp/support/status.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "gkplan/v1/gkplan.pb.h"

namespace gkplan::client {

struct BackendOptions {
  /// gkplan-server addresses (`host:port`); empty = plan in-process.
  std::vector<std::string> servers;
  /// Take the servers in turn (ClientOptions::round_robin) instead of failing over.
  bool round_robin = false;
  std::string tls_ca;      ///< PEM file of the CA that signed the server; empty = insecure
  std::string tls_cert;    ///< PEM client certificate (mutual TLS)
  std::string tls_key;     ///< PEM client key (mutual TLS)
  std::string token_file;  ///< file holding a bearer token; empty = none
  double timeout_s = 0.0;  ///< [s] per request; 0 = none
  /// Set from any thread (e.g. a SIGINT handler) to cancel a running request;
  /// must outlive the backend. nullptr = not cancellable.
  const std::atomic<bool>* cancel = nullptr;
};

/// The three rpcs of gkplan.v1.Planner. Errors are statuses, never exceptions.
class PlannerBackend {
 public:
  virtual ~PlannerBackend() = default;
  /// A policy for the request's problem; INVALID_ARGUMENT (with the field
  /// path) for a bad problem, CANCELLED when the cancel flag was set.
  virtual grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) = 0;
  /// The belief after the request's observation (paper Eq. 4).
  virtual grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request,
                                    v1::UpdateBeliefResponse* response) = 0;
  /// SIM(x, θ, a) for the request's candidate.
  virtual grpc::Status Simulate(const v1::SimulateRequest& request,
                                v1::SimulateResponse* response) = 0;
};

/// Plans in this process with gkplan::convert's handlers. `timeout_s` becomes
/// the planning deadline (the answer is then BUDGET_EXHAUSTED, as from the
/// server); `cancel` stops a solve with CANCELLED.
std::unique_ptr<PlannerBackend> MakeInProcessBackend(const BackendOptions& options);

/// The in-process backend when `options.servers` is empty, else the remote
/// one (MakeRemoteBackend, client/remote.h).
std::unique_ptr<PlannerBackend> MakeBackend(const BackendOptions& options);

}  // namespace gkplan::client
