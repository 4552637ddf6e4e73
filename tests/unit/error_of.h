// SPDX-License-Identifier: Apache-2.0
// The caller-error message of a call, shared by the unit tests.
#pragma once

#include <string>

#include "core/gkgraph/types.h"

namespace gkplan::testing {

/// The message of the InvalidArgument that `f()` throws, or
/// "(no InvalidArgument thrown)" when it returns; any other exception passes
/// through (and fails the test).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(no InvalidArgument thrown)";
}

}  // namespace gkplan::testing
