#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The main job: install, build, then run one whole episode of the system on
# this machine — gkplan-server, the simulated world (gkplan-simworld), the
# perception node and the bridge (the executive) over DDS on loopback — on the
# bundled cabinet (a door hinged left or right, five candidate mechanisms)
# with a random seed (GKPLAN_SEED to fix it). Exit 0 when the door opened.
# Second part: the planned policy of the same cabinet as a picture.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh default

out="${GKPLAN_DEMO_DIR:-build/demo}"
seed="${GKPLAN_SEED:-$((RANDOM % 1000))}"
mkdir -p "$out"
bin=build/bin
echo
echo "== gkplan: one episode on the bundled cabinet (seed $seed) =="
status=0
"$bin/gkplan" episode --scenario cabinet --seed "$seed" --report "$out/episode" \
    --dds-config deploy/cyclonedds/loopback.xml || status=$?
echo
echo "episode report: $out/episode/episode.json, $out/episode/belief.png, $out/episode/path.png"
echo "process logs:   $out/episode/logs/"

echo
echo "== the planned policy of the same cabinet (first actions, expected cost, belief branches) =="
"$bin/gkplan" scenario cabinet --seed "$seed" --out "$out/cabinet.request.json"
"$bin/gkplan" plan --request "$out/cabinet.request.json" --out "$out/cabinet.response.json"
"$bin/gkplan" show "$out/cabinet.response.json" --request "$out/cabinet.request.json" --depth 4
"$bin/gkplan" render "$out/cabinet.response.json" --request "$out/cabinet.request.json" \
    --out "$out/cabinet.policy.svg" --png "$out/cabinet.policy.png"
echo "the policy as a picture: $out/cabinet.policy.png (and .svg)"
if [ "$status" -eq 0 ]; then
  echo "demo: the cabinet is open (report in $out/episode/)"
else
  echo "demo: the episode did not open the cabinet (exit $status; report and logs in $out/episode/)" >&2
fi
exit "$status"
