// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/planner.h"

#include <algorithm>
#include <thread>
#include <utility>

#include "core/gkgraph/types.h"
#include "core/solvers/termination.h"
#include "core/util/format.h"
#include "proto/convert/convert.h"

namespace gkplan::executive {

bool IsTransient(grpc::StatusCode code) {
  return code == grpc::StatusCode::UNAVAILABLE || code == grpc::StatusCode::DEADLINE_EXCEEDED;
}

InProcessPlanner::InProcessPlanner(InProcessPlannerOptions options) : options_(options) {
  if (!(options_.deadline_ms >= 0.0)) {
    throw InvalidArgument(Format("deadline_ms: {} (expected >= 0; 0 = none)", options_.deadline_ms));
  }
}

grpc::Status InProcessPlanner::Plan(const v1::PlanRequest& request, v1::PlanResponse* response) {
  Termination termination;
  termination.WithMaxExpansions(options_.max_expansions);
  if (options_.deadline_ms > 0.0) {
    termination.WithDeadline(Termination::Clock::now() +
                             std::chrono::duration_cast<Termination::Clock::duration>(
                                 std::chrono::duration<double, std::milli>(options_.deadline_ms)));
  }
  if (options_.cancel != nullptr) termination.WithCancelFlag(options_.cancel);
  return convert::HandlePlan(request, termination, response);
}

grpc::Status InProcessPlanner::UpdateBelief(const v1::UpdateBeliefRequest& request,
                                            v1::UpdateBeliefResponse* response) {
  return convert::HandleUpdateBelief(request, response);
}

RetryingPlanner::RetryingPlanner(std::unique_ptr<Planner> inner, RetryOptions options)
    : inner_(std::move(inner)), options_(std::move(options)) {
  if (inner_ == nullptr) throw InvalidArgument("inner: null (expected a planner to retry)");
  if (options_.max_retries < 0) {
    throw InvalidArgument(Format("max_retries: {} (expected >= 0)", options_.max_retries));
  }
  if (options_.initial_backoff.count() < 0) {
    throw InvalidArgument(Format("initial_backoff: {} ms (expected >= 0)", options_.initial_backoff.count()));
  }
  if (options_.max_backoff.count() < 0) {
    throw InvalidArgument(Format("max_backoff: {} ms (expected >= 0)", options_.max_backoff.count()));
  }
}

grpc::Status RetryingPlanner::Retry(const std::function<grpc::Status()>& call) {
  std::chrono::milliseconds backoff = options_.initial_backoff;
  grpc::Status status = call();
  int attempts = 1;
  for (; attempts <= options_.max_retries && IsTransient(status.error_code()); ++attempts) {
    if (options_.sleep) {
      options_.sleep(backoff);
    } else {
      std::this_thread::sleep_for(backoff);
    }
    backoff = std::min(backoff * 2, options_.max_backoff);
    ++retries_;
    status = call();
  }
  if (IsTransient(status.error_code()) && attempts > 1) {
    return {status.error_code(), Format("after {} attempts: {}", attempts, status.error_message())};
  }
  return status;
}

grpc::Status RetryingPlanner::Plan(const v1::PlanRequest& request, v1::PlanResponse* response) {
  return Retry([&] { return inner_->Plan(request, response); });
}

grpc::Status RetryingPlanner::UpdateBelief(const v1::UpdateBeliefRequest& request,
                                           v1::UpdateBeliefResponse* response) {
  return Retry([&] { return inner_->UpdateBelief(request, response); });
}

}  // namespace gkplan::executive
