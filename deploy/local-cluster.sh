#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# local-cluster.sh N [--port P] [-- SERVER-FLAGS...]: scale-out on one machine.
# Starts N gkplan-server replicas on free loopback ports (each with a health
# port) and nginx in front of them on 127.0.0.1:P (default 50051), prints the
# address, and stops them all on Ctrl-C or SIGTERM. SERVER-FLAGS go to every
# replica (e.g. -- --workers 1). Binaries from build/bin, or $GKPLAN_BIN_DIR.
#   deploy/local-cluster.sh 3 &
#   build/bin/gkplan bench-server --server 127.0.0.1:50051 --request req.json
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${GKPLAN_BIN_DIR:-$root/build/bin}"
usage="usage: $0 N [--port P] [-- SERVER-FLAGS...]"

[ $# -ge 1 ] || { echo "$usage" >&2; exit 2; }
replicas="$1"
shift
port=50051
server_flags=()
while [ $# -gt 0 ]; do
  case "$1" in
    --port) [ $# -ge 2 ] || { echo "$usage" >&2; exit 2; }; port="$2"; shift 2 ;;
    --) shift; server_flags=("$@"); break ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
done
if ! [[ "$replicas" =~ ^[1-9][0-9]*$ ]]; then
  echo "local-cluster: N = '$replicas': expected a number of replicas >= 1" >&2
  exit 2
fi
if ! [[ "$port" =~ ^[0-9]+$ ]] || [ "$port" -lt 1 ] || [ "$port" -gt 65535 ]; then
  echo "local-cluster: --port '$port': expected 1..65535" >&2
  exit 2
fi
[ -x "$bin/gkplan-server" ] || { echo "local-cluster: no $bin/gkplan-server (build it first)" >&2; exit 2; }
command -v nginx >/dev/null || { echo "local-cluster: nginx not found (deploy/install-deps.sh)" >&2; exit 2; }

dir="$(mktemp -d "${TMPDIR:-/tmp}/gkplan-cluster-XXXXXX")"
pids=()
stop() {
  trap - INT TERM EXIT
  # Our own children only, each by its pid: SIGTERM drains them.
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  echo "local-cluster: stopped (logs were in $dir)" >&2
  rm -rf "$dir"
}
trap 'stop; exit 0' INT TERM
trap stop EXIT

# The first stdout line of a replica names its port: "listening on HOST:PORT".
wait_for_line() {  # FILE PREFIX PID -> prints the rest of the line
  local file="$1" prefix="$2" pid="$3"
  for _ in $(seq 600); do
    local line
    line="$(grep -m1 "^$prefix" "$file" 2>/dev/null || true)"
    if [ -n "$line" ]; then echo "${line#"$prefix"}"; return 0; fi
    kill -0 "$pid" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}

addresses=()
for i in $(seq "$replicas"); do
  "$bin/gkplan-server" --listen 127.0.0.1:0 --health-listen 127.0.0.1:0 "${server_flags[@]}" \
    > "$dir/replica-$i.out" 2> "$dir/replica-$i.log" &
  pids+=("$!")
  address="$(wait_for_line "$dir/replica-$i.out" "listening on " "$!")" || {
    echo "local-cluster: replica $i did not start:" >&2
    cat "$dir/replica-$i.log" >&2
    exit 1
  }
  health="$(wait_for_line "$dir/replica-$i.out" "health on " "$!")" || true
  addresses+=("$address")
  echo "replica $i: $address (health $health, log $dir/replica-$i.log)"
done

mkdir -p "$dir/nginx"
bash "$root/deploy/nginx/render-local.sh" "$dir/nginx" "127.0.0.1:$port" "${addresses[@]}"
nginx -p "$dir/nginx" -c "$dir/nginx/nginx.conf" -g 'daemon off;' 2> "$dir/nginx/stderr.log" &
pids+=("$!")
# nginx has no "listening" line: wait until the port accepts connections.
for _ in $(seq 100); do
  if ! kill -0 "${pids[-1]}" 2>/dev/null; then
    echo "local-cluster: nginx did not start:" >&2
    cat "$dir/nginx/stderr.log" "$dir/nginx/error.log" >&2 2>/dev/null || true
    exit 1
  fi
  if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then break; fi
  sleep 0.1
done
echo "listening on 127.0.0.1:$port ($replicas replicas behind nginx; Ctrl-C stops all)"
# `wait -n` returns when any child exits: a replica or nginx that dies ends the cluster.
status=0
wait -n "${pids[@]}" || status=$?
echo "local-cluster: a process exited (status $status); stopping the rest" >&2
exit 1
