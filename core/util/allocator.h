// SPDX-License-Identifier: Apache-2.0
// Process-level allocator tuning for programs that plan again and again.
#pragma once

#include <malloc.h>

namespace gkplan {

/// A plan allocates and frees a few MB to tens of MB (the explicit belief
/// graph). glibc hands large blocks back to the kernel on free (mmap'd blocks,
/// and heap top above the trim threshold), so the next plan page-faults them
/// back in: measured at about 1.5× the cabinet's planning time. Keeping up to
/// 256 MiB of freed memory for reuse removes that. Call once at the start of
/// a long-running planner process (gkplan-server, the benchmarks); the core
/// library never calls it.
inline void KeepFreedMemoryForReuse() {
  constexpr int kBytes = 256 << 20;
  mallopt(M_MMAP_THRESHOLD, kBytes);
  mallopt(M_TRIM_THRESHOLD, kBytes);
}

}  // namespace gkplan
