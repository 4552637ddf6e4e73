// SPDX-License-Identifier: Apache-2.0
// The caller-error message of a call, shared by the unit tests.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "core/gkgraph/types.h"

namespace gkplan::testing {

/// The message of the InvalidArgument that `f()` throws. When `f()` returns
/// instead, the test fails here and the result is "(no InvalidArgument
/// thrown)"; any other exception passes through (and fails the test).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InvalidArgument thrown";
  return "(no InvalidArgument thrown)";
}

}  // namespace gkplan::testing
