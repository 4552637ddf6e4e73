#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# render-local.sh DIR LISTEN SERVER...: writes DIR/nginx.conf from local.conf.in
# (nginx on LISTEN = HOST:PORT balancing over the SERVER = HOST:PORT replicas)
# and the temp directories it names. Run nginx on it with
#   nginx -p DIR -c DIR/nginx.conf -g 'daemon off;'
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 DIR LISTEN SERVER..." >&2
  exit 2
fi
here="$(cd "$(dirname "$0")" && pwd)"
dir="$(cd "$1" && pwd)"
listen="$2"
shift 2
servers=""
for server in "$@"; do
  # A replica that fails a call is left out for 2 s, then tried again.
  servers+="    server ${server} max_fails=1 fail_timeout=2s;"$'\n'
done
mkdir -p "$dir/tmp"
awk -v prefix="$dir" -v listen="$listen" -v proxy="$here/grpc-proxy.conf" -v servers="${servers%$'\n'}" '
  /^@SERVERS@$/ { print servers; next }
  { gsub(/@PREFIX@/, prefix); gsub(/@LISTEN@/, listen); gsub(/@PROXY_CONF@/, proxy); print }
' "$here/local.conf.in" > "$dir/nginx.conf"
