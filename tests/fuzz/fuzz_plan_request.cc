// SPDX-License-Identifier: Apache-2.0
// Fuzz target: a PlanRequest as JSON or binary, through the server's path
// (limits, FromProto validation, LAO* or value iteration under a small
// expansion budget, the answer checked by CheckPolicy).
#include <cstddef>
#include <cstdint>

#include "proto/convert/convert.h"
#include "proto/convert/policy_check.h"
#include "server/limits.h"
#include "tests/fuzz/fuzz_input.h"
#include "tests/fuzz/requests.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gkplan;
  v1::PlanRequest request;
  if (!fuzz::Decode(data, size, &request)) return 0;
  // The recorded requests cap their own search far above what a fuzz input
  // may spend; the budget, not the input, decides how long a plan runs.
  auto* options = request.mutable_problem()->mutable_options();
  if (options->max_expansions() == 0 || options->max_expansions() > fuzz::kFuzzExpansions) {
    options->set_max_expansions(fuzz::kFuzzExpansions);
  }
  const grpc::Status limits = server::CheckLimits(request, fuzz::FuzzLimits());
  if (!limits.ok()) {
    fuzz::Require(limits.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED, "CheckLimits: " + limits.error_message());
    return 0;
  }
  v1::PlanResponse response;
  const grpc::Status status =
      convert::HandlePlan(request, Termination().WithMaxExpansions(fuzz::kFuzzExpansions), &response);
  fuzz::Require(status.error_code() != grpc::StatusCode::INTERNAL, "HandlePlan INTERNAL: " + status.error_message());
  if (!status.ok()) {
    fuzz::Require(!status.error_message().empty(), "HandlePlan: an error without a message");
    return 0;
  }
  fuzz::Require(response.status() != v1::PLAN_STATUS_UNSPECIFIED, "HandlePlan: OK with PLAN_STATUS_UNSPECIFIED");
  const std::string problems = convert::CheckPolicy(request.problem(), response);
  fuzz::Require(problems.empty(), "CheckPolicy: " + problems);
  return 0;
}
