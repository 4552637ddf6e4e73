#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs what is missing, builds with warnings as errors and runs the whole
# test suite (unit, integration against a real gkplan-server, perception on
# real data in tests/data).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh ci
ctest --preset ci -j "${GKPLAN_TEST_JOBS:-2}"
