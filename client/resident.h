// SPDX-License-Identifier: Apache-2.0
// The resident memory of a process, for soak runs (`gkplan bench-server
// --server-pid`) and the fault tests' leak checks (docs/reliability.md).
#pragma once

namespace gkplan::client {

/// VmRSS [KiB] of process `pid` from /proc/PID/status, 0 when it cannot be read.
long ResidentKib(int pid);

}  // namespace gkplan::client
