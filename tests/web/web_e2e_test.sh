#!/usr/bin/env bash
# gist serve end to end in headless Chromium: a tiny store (ci-small,
# rendered every 60th frame) is generated, rendered and mapped, served on a
# free loopback port, and e2e_test.js drives the page (search, results,
# route, steps, speech, a dish, keyboard only, axe at WCAG 2.2 AA).
#   web_e2e_test.sh GIST [SCREENSHOT_DIR] [MAP_DIR]
# MAP_DIR: an existing bundle (for development: skips generate/render/map).
set -euo pipefail
gist=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
server=""
cleanup() {
  if [ -n "$server" ]; then kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
shots=${2:-$work/shots}

if [ ! -x /usr/bin/chromium ] && [ -z "${CHROMIUM:-}" ]; then
  echo "FAIL: /usr/bin/chromium is missing (scripts/install-deps.sh installs it)"
  exit 1
fi
bash "$here/../../scripts/install-node-deps.sh"

if [ $# -ge 3 ]; then
  map=$3
else
  "$gist" -q generate --preset ci-small --seed 1 --out "$work/store"
  "$gist" -q render "$work/store" --out "$work/cap" --every 60
  "$gist" -q map "$work/cap" --out "$work/map"
  map=$work/map
fi

"$gist" -q serve "$map" --port 0 >"$work/serve.txt" 2>"$work/serve.err" &
server=$!
url=""
for _ in $(seq 1 100); do
  url=$(grep -o 'http://127\.0\.0\.1:[0-9]*/' "$work/serve.txt" || true)
  [ -n "$url" ] && break
  kill -0 "$server" 2>/dev/null || { echo "FAIL: gist serve exited: $(cat "$work/serve.err")"; exit 1; }
  sleep 0.1
done
[ -n "$url" ] || { echo "FAIL: gist serve printed no address"; exit 1; }
echo "gist serve at $url"

node "$here/e2e_test.js" "$url" "$shots"
kill -0 "$server" || { echo "FAIL: gist serve died during the test"; exit 1; }
