#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Regenerates tests/integration/recorded/: builds the requests from the bundled
# scenarios (`gkplan scenario NAME`), starts a gkplan-server with default
# limits on a free loopback port and records every answer with `gkplan record`.
# Writes nothing when record_check.py refuses a pair (an answer cut by the
# server's clock, or a Plan request not bounded by maxExpansions): the
# recordings must replay equal on any machine.
# Usage: tests/integration/record.sh BUILD_DIR
set -euo pipefail
bin="$(cd "${1:?usage: record.sh BUILD_DIR}" && pwd)/bin"
here="$(cd "$(dirname "$0")" && pwd)"
out="$here/recorded"
work="$(mktemp -d)"
trap 'rm -rf "$work"; [ -n "${server:-}" ] && kill -TERM "$server" 2>/dev/null || true' EXIT

for s in drawer cabinet latched-door fridge locked-cabinet maybe-locked-cabinet; do
  "$bin/gkplan" scenario "$s" --out "$work/$s.scenario.json" 2>/dev/null
done
# Reachable target poses for the target-goal cases: a goal node of a plan.
for s in drawer cabinet; do
  python3 - "$work" "$s" <<'EOF'
import json, sys
work, s = sys.argv[1], sys.argv[2]
d = json.load(open(f"{work}/{s}.scenario.json"))
d["problem"]["goal"]["displacement"] = 0.1
d["problem"]["actions"]["sphereSamples"] = 8
json.dump(d, open(f"{work}/{s}.small.json", "w"))
EOF
  "$bin/gkplan" plan --request "$work/$s.small.json" --out "$work/$s.small.response.json"
done

python3 - "$work" <<'EOF'
import copy, json, sys
work = sys.argv[1]
req = f"{work}/requests"
import os
os.makedirs(req, exist_ok=True)

def scenario(name):
    return json.load(open(f"{work}/{name}.scenario.json"))

def small(name, solver="LAO_STAR", samples=8, displacement=0.1):
    d = scenario(name)
    p = d["problem"]
    p["goal"]["displacement"] = displacement
    p["actions"]["sphereSamples"] = samples
    p["options"]["solver"] = solver
    d["requestId"] = f"{name}-{solver.lower()}"
    return d

# Every Plan request bounds its work by expansions, never by the server's
# clock: a cap it does not reach when it converges, so the same answer comes
# back on any machine (record_check below refuses anything cut by a deadline).
RECORD_CAP = "20000"

def write(name, d):
    if "simulate" not in name and "update-belief" not in name:
        opts = d["problem"].setdefault("options", {})
        if str(opts.get("maxExpansions", "0")) == "0":
            opts["maxExpansions"] = RECORD_CAP
    json.dump(d, open(f"{req}/{name}.json", "w"), indent=1)

def goal_pose(name):
    d = json.load(open(f"{work}/{name}.small.response.json"))
    p = scenario(name)["problem"]
    gv = p["goal"]["vertex"]
    for node in d["policy"]["nodes"]:
        if node.get("goal"):
            for v in node["vertices"]:
                if v["id"] == gv:
                    return v["pose"]
    raise SystemExit(f"{name}: no goal node")

def target(name, solver):
    d = small(name, solver)
    g = d["problem"]["goal"]
    g.pop("displacement", None)
    g["target"] = goal_pose(name)
    g["positionTolerance"] = 0.01
    d["requestId"] = f"{name}-target-{solver.lower()}"
    return d

# --- Plan: every scenario as `gkplan scenario` writes it, both solvers, both goal kinds
def solver(name, solver):
    d = scenario(name); d["problem"]["options"]["solver"] = solver
    d["requestId"] = f"{name}-{solver.lower()}"
    return d
for name in ("drawer", "cabinet", "latched-door", "fridge", "locked-cabinet", "maybe-locked-cabinet"):
    write(f"{name}-lao", solver(name, "LAO_STAR"))
    if name != "latched-door":
        write(f"{name}-vi", solver(name, "VALUE_ITERATION"))
# Value iteration enumerates the latched door's whole reachable belief space
# (over 200000 states at a 0.1 m goal): a 5 cm goal with three actions
# converges in under 100 expansions, and a 0.1 m goal capped at 500 expansions
# is a value-iteration search cut short, deterministically.
write("latched-door-vi", small("latched-door", "VALUE_ITERATION", samples=3, displacement=0.05))
d = small("latched-door", "VALUE_ITERATION", samples=6); d["problem"]["options"]["maxExpansions"] = "500"
d["requestId"] = "latched-door-vi-budget"
write("latched-door-vi-budget", d)
write("drawer-target-lao", target("drawer", "LAO_STAR"))
write("cabinet-target-vi", target("cabinet", "VALUE_ITERATION"))
write("cabinet-target-lao", target("cabinet", "LAO_STAR"))
d = small("drawer", displacement=0.3); d["problem"]["options"]["maxExpansions"] = "5"
d["requestId"] = "drawer-budget"
write("drawer-budget", d)
d = small("cabinet"); n = len(d["problem"]["candidates"])
d["problem"]["belief"] = [0.6] + [0.4 / (n - 1)] * (n - 1)
write("cabinet-belief", d)
d = small("cabinet"); d["problem"]["actions"]["sphereSamples"] = 0
d["problem"]["actions"]["forces"] = [{"x": 1, "y": 0, "z": 0}, {"x": -1, "y": 0, "z": 0},
    {"x": 0, "y": 1, "z": 0}, {"x": 0, "y": -1, "z": 0}, {"x": 0, "y": 0, "z": 1},
    {"x": 0, "y": 0, "z": -1}, {"x": 0.7071067811865476, "y": 0.7071067811865476, "z": 0}]
write("cabinet-forces", d)
d = small("drawer"); d["problem"]["cost"] = {"perAction": 1, "perMeter": 10}
write("drawer-per-meter", d)

# --- Simulate
def simulate(name, candidate, action=None, force=None):
    r = {"problem": scenario(name)["problem"], "candidate": candidate}
    if force is not None: r["force"] = force
    else: r["action"] = action
    return r
write("simulate-drawer", simulate("drawer", 0, 3))
write("simulate-cabinet-force", simulate("cabinet", 1, force={"x": 0.3, "y": -2, "z": 0.5}))
write("simulate-latched-door", simulate("latched-door", 0, 7))
write("simulate-fridge", simulate("fridge", 2, 11))

# --- UpdateBelief (observations written by the caller of this script)
# placeholders; filled below from Simulate answers
# --- errors
def bad(name, mutate, base="drawer"):
    d = small(base); d["requestId"] = name; mutate(d["problem"]); write(name, d)

def axis(p):
    e = next(e for e in p["candidates"][0]["edges"] if e["modes"][0]["joint"].get("type") == "PRISMATIC")
    e["modes"][0]["joint"]["axis"] = {"x": 2, "y": 0, "z": 0}
bad("err-non-unit-axis", axis)
def missing(p): p["candidates"][1]["edges"][0]["to"] = "nowhere"
bad("err-missing-vertex", missing)
def nan(p): p["vertices"][2]["pose"]["position"]["x"] = "NaN"
bad("err-nan-position", nan)
def limits(p):
    for e in p["candidates"][0]["edges"]:
        for m in e["modes"]:
            j = m["joint"]
            if j.get("type") in ("PRISMATIC", "REVOLUTE"):
                j["lower"], j["upper"] = 0.5, 0.1
                return
bad("err-lower-above-upper", limits)
def loop(p):
    # A third body joined to both the frame and the drawer closes a loop of bodies.
    p["vertices"].append({"id": "extra", "pose": {"position": {"x": 0.1, "y": 0.1, "z": 0.1}}})
    joint = {"type": "PRISMATIC", "axis": {"x": 1, "y": 0, "z": 0}, "lower": 0, "upper": 0.1}
    for frm in ("v1", "v7"):
        p["candidates"][0]["edges"].append(
            {"id": frm + "-extra", "from": frm, "to": "extra", "modes": [{"joint": joint}]})
bad("err-not-a-tree", loop)
def disconnected(p): p["vertices"].append({"id": "stray", "pose": {"position": {"x": 1, "y": 1, "z": 1}}})
bad("err-disconnected-vertex", disconnected)
def quat(p): p["vertices"][1]["pose"]["orientation"] = {"w": 0, "x": 0, "y": 0, "z": 0}
bad("err-zero-quaternion", quat)
def belief(p): p["belief"] = [0.5] + [0.1] * (len(p["candidates"]) - 1)
bad("err-belief-sum", belief)
def unspecified(p): p["candidates"][2]["edges"][0]["modes"][0]["joint"]["type"] = "JOINT_TYPE_UNSPECIFIED"
bad("err-unspecified-joint", unspecified)
def over_actions(p): p["actions"]["sphereSamples"] = 5000
bad("err-over-limit-actions", over_actions)
def over_candidates(p): p["candidates"] = [p["candidates"][i % len(p["candidates"])] for i in range(65)]
bad("err-over-limit-candidates", over_candidates)
def over_expansions(p): p["options"]["maxExpansions"] = "1000000000"
bad("err-over-limit-expansions", over_expansions)
def cond(p):
    for e in p["candidates"][0]["edges"]:
        for m in e["modes"]:
            if m.get("when"):
                m["when"][0]["edge"] = "no-such-edge"; return
    raise SystemExit("latched-door has no condition")
d = scenario("latched-door"); d["requestId"] = "err-unknown-condition-edge"; cond(d["problem"])
write("err-unknown-condition-edge", d)
r = simulate("cabinet", 99, 0); write("err-simulate-candidate", r)
r = simulate("cabinet", 0, 400); write("err-simulate-action", r)
r = {"problem": scenario("cabinet")["problem"], "observed": [{"id": "ghost", "pose": {}}], "action": 0}
write("err-update-belief-unknown-vertex", r)
r = {"problem": scenario("cabinet")["problem"], "observed": []}
write("err-update-belief-no-act", r)
EOF

# UpdateBelief requests observe what Simulate predicts for the true candidate.
for spec in "cabinet 0 4" "drawer 0 5" "fridge 1 2"; do
  set -- $spec
  "$bin/gkplan" simulate --request <(python3 -c "
import json; d=json.load(open('$work/$1.scenario.json'))
print(json.dumps({'problem': d['problem'], 'candidate': $2, 'action': $3}))") --out "$work/sim-$1.json"
  python3 - "$work" "$1" "$3" <<'EOF'
import json, sys
work, name, action = sys.argv[1], sys.argv[2], int(sys.argv[3])
p = json.load(open(f"{work}/{name}.scenario.json"))["problem"]
seen = json.load(open(f"{work}/sim-{name}.json"))["vertices"]
r = {"problem": p, "action": action, "observed": seen}
json.dump(r, open(f"{work}/requests/update-belief-{name}.json", "w"), indent=1)
if name == "drawer":
    goal = p["goal"]["vertex"]
    r["observed"] = [v for v in seen if v["id"] == goal]
    json.dump(r, open(f"{work}/requests/update-belief-drawer-subset.json", "w"), indent=1)
    far = json.loads(json.dumps(seen))
    for v in far: v["pose"]["position"]["z"] = v["pose"]["position"].get("z", 0) + 5.0
    r["observed"] = far
    json.dump(r, open(f"{work}/requests/update-belief-unexplained.json", "w"), indent=1)
EOF
done

"$bin/gkplan-server" --listen 127.0.0.1:0 > "$work/server.out" 2> "$work/server.log" &
server=$!
for _ in $(seq 100); do grep -q listening "$work/server.out" && break; sleep 0.1; done
address="$(sed -n 's/^listening on //p' "$work/server.out")"
"$bin/gkplan" record --server "$address" --out "$work/recorded" "$work"/requests/*.json
kill -TERM "$server"; wait "$server"; server=""
"$here/record_check.py" "$work/recorded"
rm -rf "$out"
mv "$work/recorded" "$out"
echo "recorded $(ls "$out"/*.request.json | wc -l) pairs in $out"
