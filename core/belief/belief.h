// SPDX-License-Identifier: Apache-2.0
// The belief update of paper Eq. 4 (docs/design.md §6).
#pragma once

#include <string>
#include <vector>

#include "core/gkgraph/types.h"

namespace gkplan {

/// One observed vertex pose after an action.
struct Observation {
  std::string vertex;  ///< vertex id
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< X_WV observed
};

struct BeliefUpdate {
  std::vector<double> belief;          ///< posterior, one per candidate
  std::vector<double> log_likelihood;  ///< log N(z | SIM(x, θ, a), Σ) per candidate
  bool explained = true;  ///< false when no candidate explains the observation
  std::string worst_vertex;  ///< the vertex the most likely candidate disagrees with most
};

}  // namespace gkplan
