// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/remote_planner.h"

#include <utility>

namespace gkplan::executive {
namespace {

class RemotePlanner final : public Planner {
 public:
  explicit RemotePlanner(client::ClientOptions options) : client_(std::move(options)) {}
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    return client_.Plan(request, response);
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request,
                            v1::UpdateBeliefResponse* response) override {
    return client_.UpdateBelief(request, response);
  }

 private:
  client::PlannerClient client_;
};

}  // namespace

std::unique_ptr<Planner> MakeRemotePlanner(RemotePlannerOptions options) {
  return std::make_unique<RetryingPlanner>(std::make_unique<RemotePlanner>(std::move(options.client)),
                                           std::move(options.retry));
}

}  // namespace gkplan::executive
