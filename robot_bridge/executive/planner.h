// SPDX-License-Identifier: Apache-2.0
// The planning service as the executive sees it: Plan and UpdateBelief of
// gkplan.v1 (the protobuf messages are the data types here, not a transport).
// Implementations: InProcessPlanner (the server's own handlers, in this
// process), the remote planner (remote_planner.h, gRPC to gkplan-server), and
// RetryingPlanner around either.
#pragma once

#include <grpcpp/support/status.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

#include "gkplan/v1/gkplan.pb.h"

namespace gkplan::executive {

class Planner {
 public:
  virtual ~Planner() = default;
  /// A policy for the request's problem. Planning outcomes (INFEASIBLE,
  /// BUDGET_EXHAUSTED) are OK statuses with the outcome in the response.
  virtual grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) = 0;
  /// Paper Eq. 4: the belief after the request's observation.
  virtual grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request,
                                    v1::UpdateBeliefResponse* response) = 0;
};

struct InProcessPlannerOptions {
  /// Cap on belief-state expansions per plan (0 = the problem's own cap or the
  /// core default); a capped plan is BUDGET_EXHAUSTED with the best policy so far.
  std::uint64_t max_expansions = 0;
  /// Planning deadline per plan [ms]; 0 = none. Results then depend on the
  /// machine's speed: deterministic runs use `max_expansions` only.
  double deadline_ms = 0.0;
  /// Set from any thread to cancel a running plan (CANCELLED); must outlive
  /// the planner. nullptr = not cancellable.
  const std::atomic<bool>* cancel = nullptr;
};

/// Plans in this process with gkplan::convert's handlers, exactly as
/// gkplan-server answers.
class InProcessPlanner final : public Planner {
 public:
  explicit InProcessPlanner(InProcessPlannerOptions options = {});
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override;
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request,
                            v1::UpdateBeliefResponse* response) override;

 private:
  InProcessPlannerOptions options_;
};

struct RetryOptions {
  /// Retries after the first call (so at most 1 + max_retries calls) of a
  /// call that failed with UNAVAILABLE or DEADLINE_EXCEEDED.
  int max_retries = 3;
  std::chrono::milliseconds initial_backoff{100};  ///< wait before the first retry
  std::chrono::milliseconds max_backoff{2000};     ///< the wait doubles up to this
  /// How to wait; empty = std::this_thread::sleep_for. Tests pass a recorder.
  std::function<void(std::chrono::milliseconds)> sleep;
};

/// Retries the calls of `inner` that failed with UNAVAILABLE or
/// DEADLINE_EXCEEDED (planning is stateless, so a retry is always safe), with
/// exponential backoff. Any other status is returned at once. After the last
/// retry the last failure is returned, its message prefixed with
/// "after N attempts: ".
class RetryingPlanner final : public Planner {
 public:
  /// @throws InvalidArgument (path `max_retries` / `initial_backoff` /
  ///   `max_backoff`) for a negative count or backoff, or a null `inner`.
  RetryingPlanner(std::unique_ptr<Planner> inner, RetryOptions options);
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override;
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request,
                            v1::UpdateBeliefResponse* response) override;
  /// Retries made so far (calls beyond the first of each request).
  std::uint64_t retries() const { return retries_; }

 private:
  grpc::Status Retry(const std::function<grpc::Status()>& call);

  std::unique_ptr<Planner> inner_;
  RetryOptions options_;
  std::uint64_t retries_ = 0;
};

/// True for the codes a retry can cure: UNAVAILABLE and DEADLINE_EXCEEDED.
bool IsTransient(grpc::StatusCode code);

}  // namespace gkplan::executive
