// SPDX-License-Identifier: Apache-2.0
// The health port (`--health-listen`): a second, plaintext listener that
// serves grpc.health.v1.Health and nothing else, for probes and load balancers
// that send no token and cannot do TLS (Kubernetes' built-in gRPC probe).
#pragma once

#include <memory>
#include <string>

namespace grpc {
class CallbackGenericService;
class Server;
}

namespace gkplan::server {

/// grpc.health.v1.Health alone on its own plaintext port: no Planner, no
/// reflection, no tokens. It answers for the whole server ("") and for
/// "gkplan.v1.Planner", both SERVING from Start until SetNotServing.
class HealthPort {
 public:
  /// Starts listening on `address` (`HOST:PORT`; port 0 picks a free one).
  /// @returns nullptr when the address cannot be bound.
  static std::unique_ptr<HealthPort> Start(const std::string& address);
  /// Use Start; takes a started server that serves health only, and the
  /// service that answers every other method UNIMPLEMENTED.
  HealthPort(std::unique_ptr<grpc::CallbackGenericService> others,
             std::unique_ptr<grpc::Server> server, int port);
  ~HealthPort();
  HealthPort(const HealthPort&) = delete;
  HealthPort& operator=(const HealthPort&) = delete;

  /// The bound port (the free one picked for port 0).
  int port() const { return port_; }
  /// Reports NOT_SERVING for every service from now on (draining).
  void SetNotServing();
  /// Stops the listener; answers to health checks in flight are cut.
  void Shutdown();

 private:
  std::unique_ptr<grpc::CallbackGenericService> others_;  ///< outlives server_
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace gkplan::server
