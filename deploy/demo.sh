#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The main job: install, build, then plan the bundled cabinet scenario (a door
# hinged left or right, five candidate mechanisms from its rectangle) and print
# the policy: first actions, expected cost, belief branches.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh default

out="${GKPLAN_DEMO_DIR:-build/demo}"
mkdir -p "$out"
bin=build/bin
echo
echo "== gkplan: planning the bundled cabinet (seed ${GKPLAN_SEED:-1}) =="
"$bin/gkplan" scenario cabinet --seed "${GKPLAN_SEED:-1}" --out "$out/cabinet.request.json"
"$bin/gkplan" plan --request "$out/cabinet.request.json" --out "$out/cabinet.response.json"
"$bin/gkplan" show "$out/cabinet.response.json" --request "$out/cabinet.request.json" --depth 8
"$bin/gkplan" render "$out/cabinet.response.json" --request "$out/cabinet.request.json" \
    --out "$out/cabinet.policy.svg" --png "$out/cabinet.policy.png"
echo
echo "request and policy JSON: $out/cabinet.request.json, $out/cabinet.response.json"
echo "the policy as a picture: $out/cabinet.policy.png (and .svg)"
