#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Refuses recorded pairs whose answer depends on the machine.

Usage: record_check.py DIR   (DIR holds NAME.request.json / NAME.response.json)

A pair is refused, and the script exits 1 naming its request, when
- the server answered DEADLINE_EXCEEDED, CANCELLED or UNAVAILABLE;
- a Plan request does not bound its work by problem.options.maxExpansions;
- a Plan answer is BUDGET_EXHAUSTED with fewer expansions than maxExpansions
  (the server's deadline cut it, not the expansion cap);
- planning took longer than MAX_PLANNING_MS, so a slower or busier machine
  could reach the server's 10 s default budget first.
"""
import glob
import json
import os
import sys

MAX_PLANNING_MS = 2500.0  # a quarter of the server's 10 s default budget
CLOCK_CODES = ("DEADLINE_EXCEEDED", "CANCELLED", "UNAVAILABLE")


def refusal(request_file, response_file):
    request = json.load(open(request_file))
    recorded = json.load(open(response_file))
    code = recorded.get("code")
    if code in CLOCK_CODES:
        return f"answered {code} ({recorded.get('message', '')}): the server's clock or state decided it"
    if recorded.get("rpc") != "Plan" or code != "OK":
        return None
    cap = int(request.get("problem", {}).get("options", {}).get("maxExpansions", "0"))
    if cap == 0:
        return "problem.options.maxExpansions is 0: the work is bounded only by the server's deadline"
    response = recorded.get("response", {})
    expansions = int(response.get("stats", {}).get("expansions", "0"))
    if response.get("status") == "BUDGET_EXHAUSTED" and expansions < cap:
        return (f"BUDGET_EXHAUSTED after {expansions} expansions, below maxExpansions {cap}: "
                "cut by the server's deadline")
    ms = float(response.get("stats", {}).get("planningMs", 0.0))
    if ms > MAX_PLANNING_MS:
        return (f"planning took {ms:.0f} ms (more than {MAX_PLANNING_MS:.0f} ms): "
                "too close to the server's budget on a slower machine; lower maxExpansions or shrink it")
    return None


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: record_check.py DIR")
    requests = sorted(glob.glob(os.path.join(sys.argv[1], "*.request.json")))
    if not requests:
        sys.exit(f"{sys.argv[1]}: no *.request.json pairs")
    refused = 0
    for request_file in requests:
        response_file = request_file[: -len(".request.json")] + ".response.json"
        reason = refusal(request_file, response_file)
        if reason:
            refused += 1
            print(f"refused {os.path.basename(request_file)}: {reason}", file=sys.stderr)
    if refused:
        print(f"record_check: {refused} of {len(requests)} pairs refused; nothing written", file=sys.stderr)
        sys.exit(1)
    print(f"record_check: {len(requests)} pairs bounded by maxExpansions or finished well inside the budget")


if __name__ == "__main__":
    main()
