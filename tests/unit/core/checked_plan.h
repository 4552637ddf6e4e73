// SPDX-License-Identifier: Apache-2.0
// Plan with every policy checked by convert::CheckPolicy, so that each test
// that plans also checks the policy invariants on what it got.
#pragma once

#include <gtest/gtest.h>

#include "core/planner.h"
#include "proto/convert/policy_check.h"

namespace gkplan::testing {

/// Plan(problem, termination); a policy that breaks an invariant of
/// convert::CheckPolicy is a test failure naming the violation.
inline PlanResult PlanChecked(const Problem& problem, const Termination& termination = {}) {
  PlanResult result = Plan(problem, termination);
  EXPECT_EQ(convert::CheckPolicy(problem, result), "") << "the policy of a " << ToString(result.status) << " plan";
  return result;
}

}  // namespace gkplan::testing
