// SPDX-License-Identifier: Apache-2.0
// Happens-before edges that ThreadSanitizer cannot see because they are made
// inside uninstrumented libraries (Debian's gRPC): the tsan preset defines
// GKPLAN_TSAN; every other build compiles these to nothing.
#pragma once

#ifdef GKPLAN_TSAN
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace gkplan::tsan {

/// What this thread did so far happens before whatever follows a later
/// Acquire(addr) on another thread.
inline void Release([[maybe_unused]] void* addr) {
#ifdef GKPLAN_TSAN
  __tsan_release(addr);
#endif
}

/// The other side of Release(addr).
inline void Acquire([[maybe_unused]] void* addr) {
#ifdef GKPLAN_TSAN
  __tsan_acquire(addr);
#endif
}

}  // namespace gkplan::tsan
