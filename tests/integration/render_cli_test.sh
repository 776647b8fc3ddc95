#!/usr/bin/env bash
# `gist render` end to end on ci-small: a capture the reader-facing layout
# expects, a contact sheet, and clear errors that leave nothing behind.
set -uo pipefail
gist=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gist" render --help | grep -q -- '--every' || fail "render --help"
"$gist" -q generate --preset ci-small --seed 1 --out "$work/store" || fail "generate"
"$gist" -q render "$work/store" --out "$work/cap" --frames 12 --every 20 || fail "render"
for f in odometry.csv camera_matrix.csv imu.csv depth/000011.png confidence/000011.png rgb/000011.jpg \
         ground_truth/poses.csv ground_truth/instances/000011.png ground_truth/contact_sheet.png; do
  [ -s "$work/cap/$f" ] || fail "missing $f"
done
[ "$(ls "$work/cap/depth" | wc -l)" -eq 12 ] || fail "expected 12 depth frames"
head -1 "$work/cap/odometry.csv" | grep -q '^timestamp, frame, x, y, z, qx, qy, qz, qw' || fail "odometry header"

expect_error() {  # name, pattern, args
  local name=$1 pattern=$2
  shift 2
  "$gist" render "$@" >/dev/null 2>"$work/err.txt"
  [ $? -ne 0 ] || fail "$name: exit 0"
  [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "$name: not one line: $(cat "$work/err.txt")"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: no '$pattern' in: $(cat "$work/err.txt")"
}
expect_error missing-scene "nope/scene.json" "$work/nope" --out "$work/out1"
[ ! -e "$work/out1" ] || fail "output left after missing scene"
expect_error bad-option "lidar.max_rang_m: unknown key" "$work/store" --out "$work/out2" --set lidar.max_rang_m=3
expect_error unwritable "proc" "$work/store" --out /proc/gist-capture --frames 1
if [ $failures -eq 0 ]; then echo "render CLI: all checks passed"; else exit 1; fi
