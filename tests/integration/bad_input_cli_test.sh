#!/usr/bin/env bash
# The bad-input catalogue as a test: every case a user can run into with a
# wrong flag, a damaged capture, an edited map bundle, an absurd spec or an
# output folder that is not gist's. Each must exit non-zero (2 for a usage
# error, 1 for bad data) with a one-line message that names what is wrong,
# within a time bound, and leave every file where it was: nothing written,
# nothing removed (the inputs, the working folder and the fixture are
# compared before and after each case).
#   bad_input_cli_test.sh GIST CI_SMALL_DIR [TABLE.md]
# CI_SMALL_DIR holds store/, cap/ and map/ (the ci_small_map fixture); it is
# only read: a case that needs a damaged input damages a hard-linked copy,
# replacing (never writing through) the file it changes. TABLE.md, when
# given, receives the cases as a Markdown table (case, command, exit, first
# line of the message).
set -uo pipefail
gist=$(realpath "$1")
fixture=$(realpath "$2")
table=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
in=$work/in    # damaged copies of the inputs
cwd=$work/cwd  # where each command runs (relative outputs land here)
mkdir -p "$in" "$cwd"
rows=$work/rows.md

# Everything a case could touch: names, sizes, modification times and types.
snapshot() {
  find "$work/in" "$work/cwd" "$fixture" -printf '%p|%s|%T@|%y\n' 2>/dev/null | sort
}

# expect NAME EXIT PATTERN ARGS...: `gist ARGS` run in $cwd/NAME exits EXIT, its
# first stderr line matches PATTERN (grep -E), and no file changed.
expect() {
  local name=$1 want=$2 pattern=$3
  shift 3
  local before after rc first
  # Each case in a folder of its own, so one case's stray output cannot
  # change what the next one meets.
  local here=$cwd/$name
  mkdir -p "$here"
  before=$(snapshot)
  local t0=$SECONDS
  (cd "$here" && timeout 60 "$gist" "$@" >"$work/out.txt" 2>"$work/err.txt" </dev/null)
  rc=$?
  [ $((SECONDS - t0)) -le 20 ] || echo "slow case: $name took $((SECONDS - t0)) s"
  after=$(snapshot)
  first=$(grep -v '^$' "$work/err.txt" | head -1)
  local shown="gist $*"
  shown=${shown//$work\//}
  shown=${shown//$fixture\//}
  printf '| %s | `%s` | %d | %s |\n' "$name" "${shown:0:90}" "$rc" \
    "$(printf '%s' "${first:0:160}" | sed "s#$work/##g; s#$fixture/##g; s/|/\\\\|/g")" >>"$rows"
  [ "$rc" -eq "$want" ] || fail "$name: exit $rc, expected $want: $first"
  printf '%s\n' "$first" | grep -qE -- "$pattern" || fail "$name: message '$first' does not match /$pattern/"
  [ "$(grep -cv '^$' "$work/err.txt")" -le 2 ] || fail "$name: more than a line or two on stderr: $(head -c 400 "$work/err.txt")"
  [ "$before" = "$after" ] || fail "$name: files changed: $(diff <(printf '%s\n' "$before") <(printf '%s\n' "$after") | head -5)"
}

# A hard-linked copy of a fixture folder, safe to damage file by file.
copy() { cp -rl "$fixture/$1" "$in/$2"; }
# Replaces FILE's contents (a new inode, so the fixture's link is untouched).
replace() { rm -f "$1" && cat >"$1"; }

# --- Data loss: outputs never replace what gist did not write --------------
mkdir -p "$in/keep" && echo mine >"$in/keep/keep.txt"
expect out-unrelated-folder 1 "not written by gist|--force" generate --preset ci-small --seed 9 --out "$in/keep"
expect out-root 1 "refus|never" generate --preset ci-small --seed 9 --out / --force
expect map-over-its-capture 1 "input" map "$fixture/cap" --out "$fixture/cap" --force
expect render-over-its-store 1 "input" render "$fixture/store" --out "$fixture/store" --force
grep -q mine "$in/keep/keep.txt" || fail "keep.txt lost"

# --- Flags: validated, never wrapped or silently defaulted ------------------
expect seed-negative 2 "--seed.*whole number" generate --preset ci-small --seed -1 --out x
expect seed-overflow 2 "--seed.*whole number" generate --preset ci-small --seed 18446744073709551616 --out x
expect out-empty 2 "--out.*empty" generate --preset ci-small --out ""
expect frames-negative 2 "--frames.*integer in" render "$fixture/store" --out x --frames -5
expect frames-fraction 2 "--frames.*integer in" render "$fixture/store" --out x --frames 2.5
expect every-zero 2 "--every.*integer in" render "$fixture/store" --out x --every 0
expect threads-negative 2 "--threads.*integer in" map "$fixture/cap" --out x --threads -3
expect k-negative 2 "--k.*integer in" localize "$fixture/map" --capture "$fixture/cap" --frame 0 --k -1
expect frame-negative 2 "--frame.*integer in" localize "$fixture/map" --capture "$fixture/cap" --frame -2
expect bench-frames-zero 2 "--frames.*integer in" bench --preset ci-small --frames 0 --out x
expect top-zero 2 "--top.*integer in" search "$fixture/map" milk --top 0
expect to-nan 1 "--to nan,nan.*finite" route "$fixture/map" --to nan,nan
expect to-inf 1 "--to inf,2.*finite" route "$fixture/map" --from 1,1 --to inf,2
expect from-nan 1 "finite" route "$fixture/map" --from nan,1 --to 2,2

# --- Specs and configuration files ------------------------------------------
truncate -s 3G "$in/huge.json"  # sparse: no disk, but 3 GB to a reader
mkdir -p "$in/a-folder.json"
printf '{"format_version": 1, "store": {"area_m2": 300, "area_m2": 90}}\n' >"$in/dup.json"
printf '{"occupancy": {"resolution_m": 0.05}, "occupancy": {"resolution_m": 0.1}}\n' >"$in/dup-config.json"
expect spec-3gb 1 "too large" generate --spec "$in/huge.json" --out x
expect spec-folder 1 "is a folder" generate --spec "$in/a-folder.json" --out x
expect spec-duplicate-key 1 "store.area_m2. appears twice" generate --spec "$in/dup.json" --out x
expect spec-int-wrap 1 "shelving.levels.*too large" generate --preset ci-small --set shelving.levels=4294967299 --out x
expect spec-area-beyond-limit 1 "store.area_m2.*20000" generate --preset ci-small --set store.area_m2=100000 --out x
expect set-number-overflow 1 "--set occupancy.resolution_m=1e400: number overflow" map "$fixture/cap" --out x --set occupancy.resolution_m=1e400
expect set-negative-frames 1 "max_frames = -5: must be >= 0" render "$fixture/store" --out x --set max_frames=-5
expect set-int-beyond-range 1 "occupancy.threads = 4294967299: must be in" map "$fixture/cap" --out x --set occupancy.threads=4294967299
expect spec-missing 1 "no such file" generate --spec "$in/nothing.json" --out x
expect config-3gb 1 "too large" map "$fixture/cap" --out x --config "$in/huge.json"
expect config-folder 1 "is a folder" map "$fixture/cap" --out x --config "$in/a-folder.json"
expect config-duplicate-key 1 "occupancy. appears twice" map "$fixture/cap" --out x --config "$in/dup-config.json"

# --- Capture folders ---------------------------------------------------------
echo "not a folder" >"$in/capture-file"
ln -s "$in/loop" "$in/loop"
expect capture-is-a-file 1 "is a file, not a capture folder" map "$in/capture-file" --out x
expect capture-symlink-loop 1 "symlink loop" map "$in/loop" --out x
expect capture-missing 1 "does not exist" map "$in/nothing" --out x

copy cap cap-cut
odo=$in/cap-cut/odometry.csv
# Without the two optional trailing columns, so the last field is a number
# (cy): cut inside it ("360" → "3"), the last row still parses.
sed 's/, distortion_center_x, distortion_center_y$//; s/,,$//' "$fixture/cap/odometry.csv" | head -c -3 | replace "$odo"
expect odometry-cut-in-last-row 1 "odometry.csv: does not end with a newline" map "$in/cap-cut" --out x

copy cap cap-fx
awk 'NR == 1 { print "1e-300, 0, 480"; next } { print }' "$fixture/cap/camera_matrix.csv" | replace "$in/cap-fx/camera_matrix.csv"
sed -E '2,$ s/^(([^,]*,){9})[^,]*,/\1 1e-300,/' "$fixture/cap/odometry.csv" | replace "$in/cap-fx/odometry.csv"
expect fx-absurd 1 "fx = 1e-300.*not focal lengths" map "$in/cap-fx" --out x

copy cap cap-jpeg
first_rgb=$(ls "$fixture/cap/rgb" | head -1)
head -c 20000 "$fixture/cap/rgb/$first_rgb" | replace "$in/cap-jpeg/rgb/$first_rgb"
expect rgb-truncated-jpeg 1 "truncated JPEG" map "$in/cap-jpeg" --out x --no-metrics

# A PNG whose header claims 32000 × 24000 pixels (the rest is the real frame).
big_png() {  # SOURCE.png → stdout, with the IHDR size and its CRC replaced
  /usr/bin/python3 - "$1" <<'EOF'
import struct, sys, zlib
b = bytearray(open(sys.argv[1], 'rb').read())
ihdr = bytearray(b[12:29])
ihdr[4:12] = struct.pack('>II', 32000, 24000)
b[12:29] = ihdr
b[29:33] = struct.pack('>I', zlib.crc32(bytes(ihdr)) & 0xffffffff)
sys.stdout.buffer.write(bytes(b))
EOF
}
copy cap cap-png
first_depth=$(ls "$fixture/cap/depth" | head -1)
big_png "$fixture/cap/depth/$first_depth" | replace "$in/cap-png/depth/$first_depth"
expect depth-png-claims-32000x24000 1 "size 32000x24000 is not a depth map" map "$in/cap-png" --out x

# --- Map bundles -------------------------------------------------------------
echo "not a folder" >"$in/map-file"
expect map-is-a-file 1 "is a file, not a map bundle folder" route "$in/map-file" --from 1,1 --to 2,2

copy map map-huge
rm "$in/map-huge/map.json" && truncate -s 3G "$in/map-huge/map.json"
expect map-json-3gb 1 "too large" route "$in/map-huge" --from 1,1 --to 2,2

copy map map-dup
sed '0,/"format_version": 3,/s//"format_version": 3, "format_version": 3,/' "$fixture/map/map.json" | replace "$in/map-dup/map.json"
expect map-json-duplicate-key 1 "format_version. appears twice" route "$in/map-dup" --from 1,1 --to 2,2

copy map map-version
sed '0,/"format_version": 3,/s//"format_version": 4294967299,/' "$fixture/map/map.json" | replace "$in/map-version/map.json"
expect map-version-wrap 1 "format_version 4294967299 is not supported" route "$in/map-version" --from 1,1 --to 2,2

copy map map-edge
/usr/bin/python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
d["graph"]["edges"][0]["length_m"] = -2.5
json.dump(d, sys.stdout, indent=1)' "$fixture/map/map.json" | replace "$in/map-edge/map.json"
expect edge-length-negative 1 "edges\[0\].length_m = -2.5" route "$in/map-edge" --from 1,1 --to 2,2

copy map map-pgm-size
printf 'P5\n10 10\n255\n' | cat - <(head -c 100 /dev/zero) | replace "$in/map-pgm-size/occupancy.pgm"
expect pgm-size-disagrees 1 "10 × 10 cells, but .*map.json says" route "$in/map-pgm-size" --from 1,1 --to 2,2

copy map map-pgm-values
/usr/bin/python3 -c '
import sys
b = bytearray(open(sys.argv[1], "rb").read())
b[-1] = 100
sys.stdout.buffer.write(bytes(b))' "$fixture/map/occupancy.pgm" | replace "$in/map-pgm-values/occupancy.pgm"
expect pgm-not-trinary 1 "is 100: a gist map holds only" route "$in/map-pgm-values" --from 1,1 --to 2,2

copy map map-pgm-huge
printf 'P5\n100000 100000\n255\n' | cat - <(head -c 1000 /dev/zero) | replace "$in/map-pgm-huge/occupancy.pgm"
expect pgm-header-100000x100000 1 "occupancy.pgm: the header says 100000 × 100000" route "$in/map-pgm-huge" --from 1,1 --to 2,2

copy map map-zones
big_png "$fixture/map/zones_index.png" | replace "$in/map-zones/zones_index.png"
expect zones-png-claims-32000x24000 1 "zones_index.png: the header says 32000 × 24000" route "$in/map-zones" --from 1,1 --to 2,2

copy map map-posemap
rm "$in/map-posemap/posemap.bin" && truncate -s 3G "$in/map-posemap/posemap.bin"
expect posemap-3gb 1 "posemap.bin.*too large" localize "$in/map-posemap" --capture "$fixture/cap" --frame 0

# The bundle's capture path is relative to the bundle, so a command reads the
# same capture from any working folder.
grep -q '"path": "../cap"' "$fixture/map/map.json" || fail "map.json capture path is not relative to the bundle: $(grep -m1 '"path"' "$fixture/map/map.json")"

echo "| case | command | exit | first line of the message |" >"$work/table.md"
echo "|---|---|---|---|" >>"$work/table.md"
cat "$rows" >>"$work/table.md"
[ -n "$table" ] && cp "$work/table.md" "$table"
echo "$(wc -l <"$rows") cases"
if [ "$failures" -gt 0 ]; then
  cat "$work/table.md"
  echo "$failures failure(s)"
  exit 1
fi
echo "bad-input catalogue: all cases passed"
