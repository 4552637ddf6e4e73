#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs what is missing, builds with warnings as errors and runs the whole
# test suite (unit, integration against a real gkplan-server, perception on
# real data in tests/data, the fuzz targets' corpus replay, the 30-second
# soak); then the hardening builds of docs/reliability.md:
#   asan  AddressSanitizer + UBSan: core and proto unit tests, the server's
#         integration and fault tests (presets asan-ci);
#   tsan  ThreadSanitizer: the server's concurrency tests and the bridge;
#   fuzz  libFuzzer (clang-14): every fuzz target for GKPLAN_FUZZ_RUNS executions.
# The hardening builds run with GKPLAN_HARDEN=1 only: their cold builds have
# not been shown to fit CI's 45 minutes on a fresh 2-core machine next to the
# ci build and suite (docs/reliability.md, "CI time": the attempt, and the
# measurement that would decide). Each step prints its wall time.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="${GKPLAN_TEST_JOBS:-2}"
export CCACHE_BASEDIR="$PWD"
step() {  # step NAME COMMAND...: runs COMMAND, then prints how long it took
  local name="$1" start=$SECONDS
  shift
  echo "== $name"
  "$@"
  echo "== $name: $((SECONDS - start)) s"
}

step "ci build" bash deploy/build.sh ci
step "ci tests" ctest --preset ci -j "$jobs"
if [[ "${GKPLAN_HARDEN:-0}" != "1" ]]; then exit 0; fi

# Sanitizer builds: only what their tests need (see the build presets):
# asan-ci = the core, the protobuf boundary and the server with its
# integration and fault tests (the full `asan` preset adds the robot side).
step "asan build" sh -c 'cmake --preset asan-ci >/dev/null && cmake --build --preset asan-ci -j "${GKPLAN_JOBS:-2}"'
step "asan tests" ctest --preset asan-ci -j "$jobs"
step "tsan build" sh -c 'cmake --preset tsan >/dev/null && cmake --build --preset tsan -j "${GKPLAN_JOBS:-2}"'
# setarch -R: ThreadSanitizer of GCC 12 cannot map its shadow memory under
# the kernel's full address-space randomisation (vm.mmap_rnd_bits = 32).
step "tsan tests" setarch "$(uname -m)" -R ctest --preset tsan -j "$jobs"
step "fuzz build" sh -c 'cmake --preset fuzz >/dev/null && cmake --build --preset fuzz -j "${GKPLAN_JOBS:-2}"'
step "fuzz runs" ctest --preset fuzz -j "$jobs"
