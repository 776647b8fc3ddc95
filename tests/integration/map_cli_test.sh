#!/usr/bin/env bash
# `gist map` and `gist route` end to end on ci-small: the bundle's files, the
# metrics of a simulated capture, determinism, a capture with no RGB (as real
# scans may be), named route outcomes, and clear errors that leave nothing.
#   map_cli_test.sh GIST [KEEP_DIR]
# KEEP_DIR: the store, capture and map are made there and kept (KEEP_DIR/
# {store,cap,map}): the ci_small_map fixture the route, search, localize and
# web tests then read instead of each rendering and mapping ci-small again.
set -uo pipefail
gist=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
made=$work
if [ $# -ge 2 ]; then
  made=$2
  rm -rf "$made"
  mkdir -p "$made"
fi

"$gist" map --help | grep -q -- '--no-metrics' || fail "map --help"
"$gist" route --help | grep -q -- '--from' || fail "route --help"
"$gist" -q generate --preset ci-small --seed 1 --out "$made/store" || fail "generate"
# Every 60th pose (1 frame/s) over the whole walk: enough to map the store.
"$gist" -q render "$made/store" --out "$made/cap" --every 60 || fail "render"

"$gist" -q map "$made/cap" --out "$made/map" || fail "map"
ln -s "$made/store" "$work/store"
ln -s "$made/cap" "$work/cap"
ln -s "$made/map" "$work/map"
for f in map.json occupancy.pgm occupancy.yaml graph.geojson graph.graphml \
         occupancy.png topology.png metrics.json routes.png products.png \
         mosaics/mosaic_000.jpg; do
  [ -s "$work/map/$f" ] || fail "missing map/$f"
done
grep -q '"format_version": 3' "$work/map/map.json" || fail "map.json format_version"
grep -q '"products": \[' "$work/map/map.json" || fail "map.json has no products"
grep -q '"labeler": "simulated"' "$work/map/map.json" || fail "map.json labeler"
grep -q '"labeler_sensitivity"' "$work/map/metrics.json" || fail "metrics.json sensitivity"
grep -q '"recall_by_level"' "$work/map/metrics.json" || fail "metrics.json recall by level"
grep -q '"coverage"' "$work/map/metrics.json" || fail "metrics.json topology coverage"
grep -q 'edgedefault="undirected"' "$work/map/graph.graphml" || fail "graphml"
grep -q '"startid"' "$work/map/graph.geojson" || fail "geojson edges"

# Same capture and options: byte-identical bundle. Written beside the first
# (map.json records the capture's path relative to the bundle folder).
"$gist" -q map "$made/cap" --out "$made/map2" || fail "map again"
[ "$made" = "$work" ] || mv "$made/map2" "$work/map2"
for f in map.json occupancy.pgm graph.geojson graph.graphml metrics.json \
         mosaics/mosaic_000.jpg; do
  cmp -s "$work/map/$f" "$work/map2/$f" || fail "$f differs between runs"
done

# A scan with depth, confidence and poses only (no RGB, no ground truth).
mkdir -p "$work/scan"
cp -r "$work/cap/depth" "$work/cap/confidence" "$work/cap/odometry.csv" \
  "$work/cap/camera_matrix.csv" "$work/scan/"
"$gist" -q map "$work/scan" --out "$work/scanmap" || fail "map of a capture without RGB"
[ -s "$work/scanmap/occupancy.pgm" ] || fail "no occupancy from the RGB-less scan"
[ ! -e "$work/scanmap/metrics.json" ] || fail "metrics without ground truth"
# A scan with depth and poses only gets its refined trajectory too (TUM).
for t in odometry refined; do
  [ "$(grep -vc '^#' "$work/scanmap/trajectory_$t.tum")" -eq \
    "$(($(wc -l <"$work/scan/odometry.csv") - 1))" ] ||
    fail "trajectory_$t.tum of the RGB-less scan: not one pose per frame"
done
grep -q '"pose_refinement"' "$work/scanmap/map.json" ||
  fail "no pose_refinement statistics in the RGB-less scan's map.json"
[ ! -e "$work/scanmap/products.png" ] || fail "products without RGB"
grep -q '"products": \[' "$work/scanmap/map.json" && fail "products in an RGB-less map"

# A route between node 0 and the node of its component farthest from it in
# edges (at least two edges away when the component has such a node).
read -r from to < <(python3 - "$work/map/map.json" <<'PY'
import collections, json, sys
g = json.load(open(sys.argv[1]))["graph"]
adj = collections.defaultdict(list)
for e in g["edges"]:
    adj[e["a"]].append(e["b"])
    adj[e["b"]].append(e["a"])
hops, queue = {0: 0}, collections.deque([0])
while queue:
    n = queue.popleft()
    for m in adj[n]:
        if m not in hops:
            hops[m] = hops[n] + 1
            queue.append(m)
far = max(hops, key=lambda n: (hops[n], -n))
xy = {n["id"]: (n["x"], n["y"]) for n in g["nodes"]}
print("%r,%r %r,%r" % (*xy[0], *xy[far]))
PY
)
"$gist" route "$work/map" --from "$from" --to "$to" >"$work/route.txt" || fail "route $from → $to"
grep -q '^1\. walk' "$work/route.txt" || fail "route text: $(cat "$work/route.txt")"
"$gist" route "$work/map" --from "$from" --to "$to" --json >"$work/route.json" || fail "route --json"
grep -q '"status": "ok"' "$work/route.json" || fail "route json status"
"$gist" route "$work/map" --from "-50,-50" --to "$to" >"$work/out.txt"
[ $? -eq 3 ] || fail "start outside the map: exit code not 3"
grep -q 'start_outside_map' "$work/out.txt" || fail "outside-map outcome not named: $(cat "$work/out.txt")"

expect_error() {  # name, pattern, command...
  local name=$1 pattern=$2
  shift 2
  "$gist" "$@" >/dev/null 2>"$work/err.txt"
  [ $? -eq 1 ] || fail "$name: exit code not 1"
  [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "$name: not one line: $(cat "$work/err.txt")"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: no '$pattern' in: $(cat "$work/err.txt")"
}
expect_error missing-capture "nope" map "$work/nope" --out "$work/out1"
[ ! -e "$work/out1" ] || fail "output left after a missing capture"
expect_error bad-option "topology.merge_radius: unknown key" map "$work/cap" --out "$work/out2" \
  --set topology.merge_radius=1
[ ! -e "$work/out2" ] || fail "output left after a bad option"
expect_error bad-sensor-option "accuracy = 1.5" map "$work/cap" --out "$work/out3" \
  --set simulated_labeler.accuracy=1.5
[ ! -e "$work/out3" ] || fail "output left after a bad sensor option"
expect_error bad-detector "--detector" map "$work/cap" --out "$work/out4" --detector yolo
# Never replace the input, nor a folder gist did not write (unless --force).
ls -R "$made/cap" >"$work/cap-before.txt"
expect_error map-over-input "is the input" map "$work/cap" --out "$made/cap" --force
expect_error map-over-parent "contains the input" map "$work/cap" --out "$made"
ls -R "$made/cap" | cmp -s - "$work/cap-before.txt" || fail "the capture changed"
mkdir -p "$work/mine" && echo keep >"$work/mine/keep.txt"
expect_error map-over-user-folder "--force" map "$work/cap" --out "$work/mine"
[ -f "$work/mine/keep.txt" ] || fail "a user's folder was replaced"
expect_error map-over-store "gist wrote a store there" map "$work/cap" --out "$made/store"
expect_error missing-model "nope.onnx" map "$work/cap" --out "$work/out5" --detector onnx:"$work/nope.onnx"
[ ! -e "$work/out5" ] || fail "output left after a missing model"
expect_error simulated-needs-truth "ground_truth" map "$work/scan" --out "$work/out6" --detector simulated
expect_error not-a-map "map.json" route "$work/cap" --from 0,0 --to 1,1
expect_error bad-route-option "route.turn_threshold_deg" route "$work/map" --from "$from" --to "$to" \
  --set route.turn_threshold_deg=500
if [ $failures -eq 0 ]; then echo "map CLI: all checks passed"; else
  [ "$made" != "$work" ] && rm -rf "$made"  # no half-made fixture for the tests that read it
  exit 1
fi
