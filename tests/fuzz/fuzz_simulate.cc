// SPDX-License-Identifier: Apache-2.0
// Fuzz target: a SimulateRequest as JSON or binary, through the server's path
// (limits, validation, SIM(x, θ, a)); the answer holds every vertex, finite.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "proto/convert/convert.h"
#include "server/limits.h"
#include "tests/fuzz/fuzz_input.h"
#include "tests/fuzz/requests.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gkplan;
  v1::SimulateRequest request;
  if (!fuzz::Decode(data, size, &request)) return 0;
  const grpc::Status limits = server::CheckLimits(request, fuzz::FuzzLimits());
  if (!limits.ok()) {
    fuzz::Require(limits.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED, "CheckLimits: " + limits.error_message());
    return 0;
  }
  v1::SimulateResponse response;
  const grpc::Status status = convert::HandleSimulate(request, &response);
  fuzz::Require(status.error_code() != grpc::StatusCode::INTERNAL,
                "HandleSimulate INTERNAL: " + status.error_message());
  if (!status.ok()) return 0;
  fuzz::Require(response.vertices_size() == request.problem().vertices_size(),
                "HandleSimulate: vertex count differs from the request");
  for (const auto& v : response.vertices()) {
    const auto& p = v.pose().position();
    fuzz::Require(std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()),
                  "HandleSimulate: a non-finite vertex position");
  }
  return 0;
}
