// SPDX-License-Identifier: Apache-2.0
// gRPC adds two services to every ServerBuilder of the process on its own: the
// default health service (EnableDefaultHealthCheckService, which we want) and
// server reflection (a plugin that registers itself when grpc++_reflection is
// linked, which we do not want on an unauthenticated port). A
// ServerBuilderOption is gRPC's public hook to edit a builder's plugins, so the
// health port drops reflection there. The health service itself is only added
// when the server starts, and a builder without any service refuses to build,
// so a generic service that answers every other method UNIMPLEMENTED (gRPC's
// CallbackGenericService as it is) is registered.
#include "server/health_port.h"

#include <grpcpp/generic/async_generic_service.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/server_builder_option.h>
#include <grpcpp/impl/server_builder_plugin.h>

#include <chrono>

#include "gkplan/v1/gkplan.grpc.pb.h"

namespace gkplan::server {
namespace {

/// Removes every plugin (server reflection is the one gRPC installs) from
/// the builder it is given to.
class NoPlugins final : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    plugins->clear();
  }
};

}  // namespace

std::unique_ptr<HealthPort> HealthPort::Start(const std::string& address) {
  grpc::EnableDefaultHealthCheckService(true);
  auto others = std::make_unique<grpc::CallbackGenericService>();
  grpc::ServerBuilder builder;
  builder.SetOption(std::make_unique<NoPlugins>());
  builder.RegisterCallbackGenericService(others.get());
  // gRPC sets SO_REUSEPORT by default, so a second server on a taken port
  // would share it silently and answer for the other; here that is an error.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  int port = 0;
  builder.AddListeningPort(address, grpc::InsecureServerCredentials(), &port);
  // Health answers are tiny: refuse anything larger than a health request.
  builder.SetMaxReceiveMessageSize(4096);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) return nullptr;
  server->GetHealthCheckService()->SetServingStatus(v1::Planner::service_full_name(), true);
  return std::make_unique<HealthPort>(std::move(others), std::move(server), port);
}

HealthPort::HealthPort(std::unique_ptr<grpc::CallbackGenericService> others,
                       std::unique_ptr<grpc::Server> server, int port)
    : others_(std::move(others)), server_(std::move(server)), port_(port) {}

HealthPort::~HealthPort() { Shutdown(); }

void HealthPort::SetNotServing() {
  if (server_) server_->GetHealthCheckService()->Shutdown();
}

void HealthPort::Shutdown() {
  if (!server_) return;
  server_->Shutdown(std::chrono::system_clock::now());
  server_->Wait();
  server_.reset();
}

}  // namespace gkplan::server
