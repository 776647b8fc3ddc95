#!/usr/bin/env bash
# Load test of gist serve on loopback with wrk: the search and the route
# endpoints, 16 connections, 30 s each (not part of CI).
#   scripts/load-test.sh GIST MAP_DIR [SECONDS] [QUERY] [PRODUCT]
# Prints wrk's report (requests/s, latency percentiles, errors) per endpoint.
set -euo pipefail
gist=$1
map=$2
seconds=${3:-30}
query=${4:-basmati rice}
product=${5:-}
work=$(mktemp -d)
server=""
cleanup() {
  if [ -n "$server" ]; then kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
"$gist" -q serve "$map" --port 0 >"$work/serve.txt" &
server=$!
url=""
for _ in $(seq 1 100); do
  url=$(grep -o 'http://127\.0\.0\.1:[0-9]*/' "$work/serve.txt" || true)
  [ -n "$url" ] && break
  sleep 0.1
done
[ -n "$url" ] || { echo "gist serve printed no address" >&2; exit 1; }
enc() { python3 -c 'import sys, urllib.parse; print(urllib.parse.quote(sys.argv[1]))' "$1"; }
if [ -z "$product" ]; then
  product=$(curl -s "${url}api/search?q=$(enc "$query")" |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["hits"][0]["name"])')
fi
for endpoint in "api/search?q=$(enc "$query")" "api/route?to=$(enc "$product")"; do
  echo "== $endpoint"
  curl -s -o /dev/null -w 'single request: HTTP %{http_code}, %{time_total} s\n' "$url$endpoint"
  wrk -t 2 -c 16 -d "${seconds}s" --latency "$url$endpoint"
done
