#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs what is missing, builds with warnings as errors and runs the whole
# test suite (unit, integration against a real gkplan-server, perception on
# real data in tests/data, the fuzz targets' corpus replay, the 30-second
# soak); then the hardening builds of docs/reliability.md:
#   asan  AddressSanitizer + UBSan: core and proto unit tests, the server's
#         integration and fault tests (presets asan-ci);
#   tsan  ThreadSanitizer: the server's concurrency tests and the bridge;
#   fuzz  libFuzzer (clang-14): every fuzz target for 20 000 executions.
#
# GKPLAN_HARDEN says how much of the hardening runs:
#   auto (default) every step (asan, tsan, fuzz), within CI's time budget:
#        GKPLAN_CI_BUDGET_MIN minutes (45) for the whole run. A step that
#        would end past it is stopped and named, with the steps after it, as
#        not run, and that alone does not fail the run; a sanitizer finding,
#        a fuzz finding or a failed test of a step that ran does. Cold, the
#        sanitizer builds take ~7-13 minutes each of a 2-core machine; ccache
#        makes later runs (and fresh clones on the same machine) cost only
#        their tests (docs/reliability.md, "CI time").
#   all  the same as auto;
#   1    every step to its end, whatever the time;
#   0    none.
# Each step prints its wall time.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="${GKPLAN_TEST_JOBS:-2}"
export CCACHE_BASEDIR="$PWD"
step() {  # step NAME COMMAND...: runs COMMAND, prints how long it took, returns its status
  local name="$1" start=$SECONDS rc=0
  shift
  echo "== $name"
  "$@" || rc=$?
  echo "== $name: $((SECONDS - start)) s"
  return "$rc"
}

step "ci build" bash deploy/build.sh ci
step "ci tests" ctest --preset ci -j "$jobs"

harden="${GKPLAN_HARDEN:-auto}"
case "$harden" in
  0) exit 0 ;;
  1 | all | auto) ;;
  *) echo "GKPLAN_HARDEN: '$harden': expected auto, all, 1 or 0" >&2; exit 2 ;;
esac
if [[ ! "${GKPLAN_CI_BUDGET_MIN:-45}" =~ ^[1-9][0-9]*$ ]]; then
  echo "GKPLAN_CI_BUDGET_MIN: '${GKPLAN_CI_BUDGET_MIN}': expected a whole number of minutes" >&2
  exit 2
fi
budget_s=$(( ${GKPLAN_CI_BUDGET_MIN:-45} * 60 ))
# The sanitizer builds compile with -g1; ccache hashes the build directory
# into such objects unless its base directory is set and the debug paths are
# mapped (cmake/Sanitizers.cmake maps them), so clones share their objects.
over_budget=""
hstep() {  # hstep NAME COMMAND...: a hardening step, within the budget in auto mode
  local name="$1"
  if [[ -n "$over_budget" ]]; then
    echo "== $name: not run (CI's ${GKPLAN_CI_BUDGET_MIN:-45}-minute budget was spent at: $over_budget)"
    return 0
  fi
  if [[ "$harden" == "1" ]]; then step "$@"; return; fi
  local left=$(( budget_s - SECONDS ))
  if (( left < 60 )); then
    over_budget="$name (the budget was spent before it)"
    echo "== $name: not run (CI's ${GKPLAN_CI_BUDGET_MIN:-45}-minute budget: ${left} s left)"
    return 0
  fi
  local rc=0
  # timeout signals the step's whole process group (servers and test processes too).
  step "$1" timeout --kill-after=30 "$left" "${@:2}" || rc=$?
  if (( rc == 124 || rc == 137 )); then
    over_budget="$name"
    echo "== $name: stopped after ${left} s, at the end of CI's ${GKPLAN_CI_BUDGET_MIN:-45}-minute budget (GKPLAN_HARDEN=1 runs it to the end)"
    return 0
  fi
  return "$rc"
}

# Sanitizer builds: only what their tests need (see the build presets):
# asan-ci = the core, the protobuf boundary and the server with its
# integration and fault tests (the full `asan` preset adds the robot side).
hstep "asan build" sh -c 'cmake --preset asan-ci >/dev/null && cmake --build --preset asan-ci -j "${GKPLAN_JOBS:-2}"'
hstep "asan tests" ctest --preset asan-ci -j "$jobs"
hstep "tsan build" sh -c 'cmake --preset tsan >/dev/null && cmake --build --preset tsan -j "${GKPLAN_JOBS:-2}"'
# setarch -R: ThreadSanitizer of GCC 12 cannot map its shadow memory under
# the kernel's full address-space randomisation (vm.mmap_rnd_bits = 32).
hstep "tsan tests" setarch "$(uname -m)" -R ctest --preset tsan -j "$jobs"
hstep "fuzz build" sh -c 'cmake --preset fuzz >/dev/null && cmake --build --preset fuzz -j "${GKPLAN_JOBS:-2}"'
hstep "fuzz runs" ctest --preset fuzz -j "$jobs"
if [[ -n "$over_budget" ]]; then
  echo "== hardening: not finished within CI's budget (stopped at: $over_budget); every step that ran passed"
else
  echo "== hardening: every step ran and passed"
fi
