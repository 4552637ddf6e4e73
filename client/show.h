// SPDX-License-Identifier: Apache-2.0
// The human-readable policy summary of `gkplan show`.
#pragma once

#include <string>

#include "gkplan/v1/gkplan.pb.h"

namespace gkplan::client {

/// Status, expected cost and stats of `response`, then its policy as an
/// indented tree from node 0: per node the action index and force, the
/// predicted displacement of the goal vertex from its start position [m], the
/// value, the belief (nonzero candidates), goal / dead-end / frontier markers;
/// per branch its probability and candidates. Stops after `max_depth` actions;
/// a node reached twice is printed once.
/// @param request the request that produced `response`, or nullptr. With it,
///   candidates are shown by name and the displacement is the goal vertex's;
///   without it, candidates are `#index` and the displacement is the largest
///   of any vertex.
std::string SummarizePolicy(const v1::PlanResponse& response, const v1::PlanRequest* request,
                            int max_depth);

}  // namespace gkplan::client
