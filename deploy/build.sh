#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs what is missing, then configures and builds gkplan with CMake
# preset $1 (default: "default") into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-default}"

bash deploy/install-deps.sh
# ccache keys on paths relative to the source tree, so fresh clones reuse it.
export CCACHE_BASEDIR="$PWD"
cmake --preset "$preset"
# 2 parallel jobs: PCL translation units need ~2 GiB each.
cmake --build --preset "$preset" -j "${GKPLAN_JOBS:-2}"
