// SPDX-License-Identifier: Apache-2.0
// Fuzz target: an UpdateBeliefRequest as JSON or binary, through the server's
// path (limits, validation, the belief update of Eq. 4); a posterior must be a
// distribution over the candidates.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "proto/convert/convert.h"
#include "server/limits.h"
#include "tests/fuzz/fuzz_input.h"
#include "tests/fuzz/requests.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gkplan;
  v1::UpdateBeliefRequest request;
  if (!fuzz::Decode(data, size, &request)) return 0;
  const grpc::Status limits = server::CheckLimits(request, fuzz::FuzzLimits());
  if (!limits.ok()) {
    fuzz::Require(limits.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED, "CheckLimits: " + limits.error_message());
    return 0;
  }
  v1::UpdateBeliefResponse response;
  const grpc::Status status = convert::HandleUpdateBelief(request, &response);
  fuzz::Require(status.error_code() != grpc::StatusCode::INTERNAL,
                "HandleUpdateBelief INTERNAL: " + status.error_message());
  if (!status.ok()) return 0;
  fuzz::Require(response.belief_size() == request.problem().candidates_size(),
                "HandleUpdateBelief: belief size differs from the candidates");
  double sum = 0.0;
  for (const double p : response.belief()) {
    fuzz::Require(std::isfinite(p) && p >= 0.0, "HandleUpdateBelief: a posterior entry that is not a probability");
    sum += p;
  }
  fuzz::Require(std::abs(sum - 1.0) < 1e-6, "HandleUpdateBelief: the posterior does not sum to 1");
  return 0;
}
