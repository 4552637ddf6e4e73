// SPDX-License-Identifier: Apache-2.0
#include "client/backend.h"

#include <chrono>
#include <cmath>
#include <utility>

#include "client/remote.h"
#include "proto/convert/convert.h"

namespace gkplan::client {
namespace {

class InProcessBackend final : public PlannerBackend {
 public:
  explicit InProcessBackend(const BackendOptions& options)
      : timeout_s_(options.timeout_s), cancel_(options.cancel) {}

  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    Termination termination;
    if (timeout_s_ > 0.0 && std::isfinite(timeout_s_)) {
      termination.WithDeadline(Termination::Clock::now() +
                               std::chrono::duration_cast<Termination::Clock::duration>(
                                   std::chrono::duration<double>(timeout_s_)));
    }
    termination.WithCancelFlag(cancel_);
    return convert::HandlePlan(request, termination, response);
  }

  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request,
                            v1::UpdateBeliefResponse* response) override {
    return convert::HandleUpdateBelief(request, response);
  }

  grpc::Status Simulate(const v1::SimulateRequest& request,
                        v1::SimulateResponse* response) override {
    return convert::HandleSimulate(request, response);
  }

 private:
  double timeout_s_;
  const std::atomic<bool>* cancel_;
};

}  // namespace

std::unique_ptr<PlannerBackend> MakeInProcessBackend(const BackendOptions& options) {
  return std::make_unique<InProcessBackend>(options);
}

std::unique_ptr<PlannerBackend> MakeBackend(const BackendOptions& options) {
  if (options.servers.empty()) return MakeInProcessBackend(options);
  return MakeRemoteBackend(options);
}

}  // namespace gkplan::client
