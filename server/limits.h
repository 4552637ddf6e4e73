// SPDX-License-Identifier: Apache-2.0
// Size checks done on the received protobuf, before any conversion or
// planning, so that an oversized request costs the server next to nothing.
#pragma once

#include <grpcpp/support/status.h>

#include "gkplan/v1/gkplan.pb.h"
#include "server/server.h"

namespace gkplan::server {

/// OK, or RESOURCE_EXHAUSTED naming the field path, its size and the flag, e.g.
/// `problem.candidates: 65 candidates exceed the server limit --max-candidates = 64`.
grpc::Status CheckLimits(const v1::PlanningProblem& problem, const ServerLimits& limits,
                         const std::string& path = "problem");
/// CheckLimits plus `problem.options.max_expansions` against `--max-expansions`.
grpc::Status CheckLimits(const v1::PlanRequest& request, const ServerLimits& limits);
grpc::Status CheckLimits(const v1::UpdateBeliefRequest& request, const ServerLimits& limits);
grpc::Status CheckLimits(const v1::SimulateRequest& request, const ServerLimits& limits);

}  // namespace gkplan::server
