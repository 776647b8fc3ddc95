#!/usr/bin/env bash
# gist tasks and gist score on the ci_small_bench fixture (issue 27): a task
# pack holds nothing of the truth; GIST's own answers, converted into a
# submission, score exactly as the bench scored them; a geometry-only map of
# the pack's capture and random poses make the baseline row; a catalogue of
# malformed submissions each fails with one line naming the file and field,
# exit 1, and writes nothing; the bench folder is never written to.
set -uo pipefail
gist=$1
bench=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
snapshot() { (cd "$1" && find . -printf '%p %s %T@ %y\n' | sort); }
[ -f "$bench/stages.json" ] || { echo "FAIL: no bench fixture at $bench"; exit 1; }
before=$(snapshot "$bench")

# Export: the capture and the second walk without ground truth.
"$gist" tasks export "$bench" --out "$work/pack" 2>"$work/log.txt" ||
  fail "export: $(cat "$work/log.txt")"
for f in tasks.json capture/odometry.csv capture/camera_matrix.csv search/queries.json \
         localization/walk/frames.csv localization/walk/camera_matrix.csv; do
  [ -s "$work/pack/$f" ] || fail "pack: missing $f"
done
# The localization queries carry no pose.
[ ! -e "$work/pack/localization/walk/odometry.csv" ] && [ ! -e "$work/pack/localization/walk/imu.csv" ] ||
  fail "the localization walk carries its poses"
head -1 "$work/pack/localization/walk/frames.csv" | grep -qx 'timestamp,frame,fx,fy,cx,cy' ||
  fail "frames.csv header: $(head -1 "$work/pack/localization/walk/frames.csv")"
[ -z "$(find "$work/pack" -name ground_truth -o -name 'scene.json' -o -name 'poses.csv' \
       -o -name 'instances*' -o -name 'catalogue.json')" ] || fail "the pack holds ground truth"
python3 - "$work/pack" <<'PY' || fail "pack contents"
import json, sys, os
pack = sys.argv[1]
t = json.load(open(os.path.join(pack, "tasks.json")))
assert t["format_version"] == 1 and t["store"]["preset"] == "ci-small", t["store"]
assert "seed" not in t["store"], "the pack gives its store's seed away"
assert {"mapping", "products", "search", "localization", "instructions"} <= set(t["tasks"]), t["tasks"].keys()
sc = json.load(open(os.path.join(pack, "instructions/scenarios.json")))
assert len(sc) == 6 and all(x["id"].startswith("d") for x in sc), sc
q = json.load(open(os.path.join(pack, "search/queries.json")))
assert q and all(set(x) == {"id", "text"} for x in q), "queries carry more than id and text"
frames = len(os.listdir(os.path.join(pack, "localization/walk/depth")))
assert frames == t["tasks"]["localization"]["frames"], (frames, t["tasks"]["localization"])
PY

# GIST's answers score exactly as the bench scored them.
"$gist" tasks submission "$bench" --out "$work/gist" 2>"$work/log.txt" ||
  fail "submission: $(cat "$work/log.txt")"
"$gist" score "$work/pack" --truth "$bench" --submission "$work/gist" --json \
  >"$work/score.json" 2>"$work/log.txt" || fail "score: $(cat "$work/log.txt")"
python3 - "$work/score.json" <<'PY' || fail "the converted GIST submission does not score as the bench did"
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
a, b = (json.dumps(r["grade"], sort_keys=True) for r in rows[:2])
assert a == b, "GIST (bench) and the converted submission differ"
# ci-small's six drawn scenarios: the instruction task is graded too.
assert rows[1]["grade"]["covered"] == ["mapping", "products", "search", "localization", "instructions"], rows[1]["grade"]["covered"]
PY

# The baseline: our own geometry-only map of the pack's capture (no ground
# truth there, so no products), and random poses.
"$gist" map "$work/pack/capture" --out "$work/m0" 2>"$work/log.txt" || fail "map of the pack: $(cat "$work/log.txt")"
"$gist" tasks baseline "$work/pack" --map "$work/m0" --out "$work/base" 2>"$work/log.txt" ||
  fail "baseline: $(cat "$work/log.txt")"
"$gist" score "$work/pack" --truth "$bench" --submission "$work/gist" --submission "$work/base" \
  --out "$work/sc" >"$work/report.txt" 2>"$work/log.txt" || fail "score with the baseline: $(cat "$work/log.txt")"
[ -s "$work/sc/report.md" ] && [ -s "$work/sc/score.json" ] || fail "score --out wrote no report"
grep -q '^| Baseline: geometry only, random poses, target name only | not submitted |' "$work/report.txt" ||
  fail "the baseline's product row is not 'not submitted'"
python3 - "$work/sc/score.json" <<'PY' || fail "baseline figures"
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
gist, base = rows[0]["grade"], rows[2]["grade"]
assert base["missing"] == ["products", "search"], base["missing"]
# The same geometric pipeline on the pack's capture builds the same map.
assert base["mapping"]["occupancy"]["occupied"]["iou"] == gist["mapping"]["occupancy"]["occupied"]["iou"]
assert base["localization"]["top1_m"] > gist["localization"]["top1_m"], "random poses beat GIST"
PY

# The malformed-submission catalogue: one line naming the file and field,
# exit 1, nothing written.
case_no=0
expect_bad() {  # name, pattern, damage (a shell snippet run in the copy)
  local name=$1 pattern=$2 damage=$3
  case_no=$((case_no + 1))
  local dir="$work/bad$case_no"
  cp -r "$work/gist" "$dir"
  (cd "$dir" && eval "$damage")
  "$gist" score "$work/pack" --truth "$bench" --submission "$dir" --out "$work/out$case_no" \
    >/dev/null 2>"$work/err.txt"
  local code=$?
  [ $code -eq 1 ] || fail "$name: exit code $code, not 1"
  [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "$name: not one line: $(cat "$work/err.txt")"
  grep -qF -- "$pattern" "$work/err.txt" || fail "$name: no '$pattern' in: $(cat "$work/err.txt")"
  [ ! -e "$work/out$case_no" ] || fail "$name: wrote an output folder"
}
edit_json() {  # file, python expression on d
  python3 -c "import json,sys; d=json.load(open('$1')); $2; json.dump(d, open('$1','w'))"
}
expect_bad wrong-frame 'graph.geojson: features[0].properties.frame = "odom": expected "map"' \
  'edit_json graph.geojson "d[\"features\"][0][\"properties\"][\"frame\"]=\"odom\""'
expect_bad frame-out-of-range 'localization.csv:2: frame = 9999: the pack' \
  'sed -i "2s/^[0-9]*,/9999,/" localization.csv'
expect_bad duplicated-frame 'given twice' \
  'sed -n 2p localization.csv >> localization.csv'
expect_bad nan 'x_m = nan: not finite' \
  'sed -i "2s/^\([0-9]*\),\([0-9]*\),[^,]*,/\1,\2,nan,/" localization.csv'
expect_bad rank-gap 'rank 2 is missing' \
  'awk -F, "NR==1 || \$2!=2" localization.csv > l && mv l localization.csv'
expect_bad bad-header 'expected the header frame,rank,x_m,y_m,yaw_deg' \
  'sed -i "1s/.*/frame,x,y/" localization.csv'
expect_bad missing-field 'products.json: products[0].position_m: required key is missing' \
  'edit_json products.json "del d[\"products\"][0][\"position_m\"]"'
expect_bad unknown-key 'products[0].colour: unknown key' \
  'edit_json products.json "d[\"products\"][0][\"colour\"]=\"red\""'
expect_bad unknown-query 'query = "q999": the pack has no such query' \
  'edit_json search.json "d[\"answers\"][0][\"query\"]=\"q999\""'
expect_bad repeated-query 'answered twice' \
  'edit_json search.json "d[\"answers\"].append(d[\"answers\"][0])"'
expect_bad bad-kind 'expected "product" or "zone"' \
  'edit_json search.json "d[\"answers\"][0][\"targets\"]=[{\"kind\":\"aisle\",\"label\":\"x\",\"position_m\":[0,0]}]"'
expect_bad bad-point 'position_m: expected [x, y] in metres' \
  'edit_json products.json "d[\"products\"][0][\"position_m\"]=[1]"'
expect_bad format-version 'format_version = 7: this gist reads 1' \
  'edit_json products.json "d[\"format_version\"]=7"'
expect_bad no-meta 'submission.json' 'rm submission.json'
expect_bad empty-name 'submission.json.name: empty' \
  'edit_json submission.json "d[\"name\"]=\" \""'
expect_bad malformed-json 'search.json' 'echo "{" > search.json'

# A pack from another run, and outputs over inputs.
cp -r "$work/pack/tasks.json" "$work/tasks.json"
mkdir -p "$work/pack2" && cp -rl "$work/pack/." "$work/pack2/" && rm "$work/pack2/tasks.json"
python3 -c "import json; d=json.load(open('$work/tasks.json')); d['store']['id']='0123456789abcdef'; json.dump(d, open('$work/pack2/tasks.json','w'))"
"$gist" score "$work/pack2" --truth "$bench" --submission "$work/gist" >/dev/null 2>"$work/err.txt"
[ $? -eq 1 ] && grep -q 'exported from another store (ci-small, id 0123456789abcdef)' "$work/err.txt" || fail "a foreign pack: $(cat "$work/err.txt")"
"$gist" score "$work/pack" --truth "$bench" --submission "$work/gist" --out "$work/gist" >/dev/null 2>"$work/err.txt"
[ $? -ne 0 ] || fail "score --out over its submission was not refused"
"$gist" score "$work/pack" --truth "$bench" --submission "$work/gist" --out "$work/gist" --force \
  >/dev/null 2>"$work/err.txt"
[ $? -ne 0 ] && [ -s "$work/gist/submission.json" ] || fail "score --out --force replaced its submission"
"$gist" tasks export "$bench" --out "$bench" --force >/dev/null 2>"$work/err.txt"
[ $? -ne 0 ] || fail "export over the bench folder was not refused"
"$gist" tasks export "$work/nowhere" --out "$work/p3" >/dev/null 2>"$work/err.txt"
[ $? -eq 1 ] && grep -q 'nowhere' "$work/err.txt" || fail "export from a missing folder: $(cat "$work/err.txt")"

[ "$(snapshot "$bench")" = "$before" ] || fail "the bench folder changed"
if [ "$failures" -gt 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "tasks CLI: all checks passed"
