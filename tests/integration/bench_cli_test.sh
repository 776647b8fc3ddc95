#!/usr/bin/env bash
# `gist bench` end to end on ci-small (every 60th pose): results.json keys, the
# figures against committed lower bounds (a regression gate, not a timed
# test), the report files, stage caching (a changed map parameter re-maps
# without re-rendering), --compare, and bad input that exits 1 with one line
# and leaves no results.json. The first run's folder is kept in $3 (the
# ci_small_bench fixture, which cli.tasks reads).
set -uo pipefail
gist=$1
bounds=$2
keep=$3
rm -rf "$keep"
mkdir -p "$(dirname "$keep")"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gist" bench --help | grep -q -- '--compare' || fail "bench --help"

"$gist" bench --preset ci-small --seed 1 --every 60 --out "$keep" 2>"$work/log1.txt" ||
  fail "bench: $(cat "$work/log1.txt")"
for f in results.json report.md report.html tables/headline.csv tables/map_quality.csv \
         tables/keyframes.csv tables/timings.csv figures/occupancy.png figures/topology.png \
         figures/products.png figures/store.png; do
  [ -s "$keep/$f" ] || fail "missing $f"
done
grep -q '<html lang="en">' "$keep/report.html" || fail "report.html lang"
grep -q 'src="data:image/png;base64,' "$keep/report.html" || fail "report.html embeds no image"
grep -q '<th scope="col">' "$keep/report.html" || fail "report.html table headers"
grep -q '^### Search on the dev and test splits' "$keep/report.md" || fail "report.md: no dev/test search table"
grep -q '^| Search success, test split' "$keep/report.md" || fail "report.md: no test-split search headline"
grep -q 'render: [0-9]* frames' "$work/log1.txt" || fail "first run did not render: $(cat "$work/log1.txt")"

# Keys, pending capabilities as null, and the committed lower bounds.
python3 - "$keep/results.json" "$bounds" <<'PY' || fail "results.json keys or bounds"
import json, sys
r = json.load(open(sys.argv[1]))
b = json.load(open(sys.argv[2]))
bad = []
def at(key):
    cur = r
    for part in key.split("."):
        if not isinstance(cur, dict) or part not in cur:
            raise KeyError(key)
        cur = cur[part]
    return cur
for key in b["required_keys"]:
    try:
        at(key)
    except KeyError:
        bad.append("missing key " + key)
for key in b["pending"]:
    try:
        if at(key) is not None:
            bad.append(key + " should be null while pending")
    except KeyError:
        bad.append("missing pending key " + key)
    if key not in r.get("pending", []):
        bad.append(key + " not listed in pending")
def null_leaves(j, prefix=""):
    for k, v in j.items():
        key = prefix + "." + k if prefix else k
        if key in ("instructions.paper", "pending"):
            continue
        if v is None:
            yield key
        elif isinstance(v, dict):
            yield from null_leaves(v, key)
for key in null_leaves(r):
    if key not in r.get("pending", []):
        bad.append(key + " is null but not listed in pending")
if r.get("format_version") != 1:
    bad.append("format_version")
# Calibrations: named, with whether ci-small seed 1 is their own store.
cal = {c["id"]: c for c in r.get("calibrations", [])}
expect = {"keyframe_threshold": False, "scenario_fit": False, "probe_failures": False,
          "labeler_accuracy": True, "pose_refinement": True, "product_tracks": True}
for cid, in_sample in expect.items():
    if cid not in cal:
        bad.append("calibrations: no " + cid)
    elif cal[cid]["in_sample"] is not in_sample:
        bad.append(f"calibrations.{cid}.in_sample = {cal[cid]['in_sample']}, expected {in_sample}")
if cal.get("keyframe_threshold", {}).get("value") != 0.781:
    bad.append("calibrations.keyframe_threshold.value is not the effective 0.781")
for key, bound in b["bounds"].items():
    v = at(key)
    if not isinstance(v, (int, float)):
        bad.append(f"{key} = {v!r}: not a number")
        continue
    if "min" in bound and v < bound["min"]:
        bad.append(f"{key} = {v} < lower bound {bound['min']} ({bound.get('note', '')})")
    if "max" in bound and v > bound["max"]:
        bad.append(f"{key} = {v} > upper bound {bound['max']} ({bound.get('note', '')})")
for line in bad:
    print("  " + line)
sys.exit(1 if bad else 0)
PY

# A changed mapping parameter: store and capture come from the cache.
"$gist" bench --preset ci-small --seed 1 --every 60 --out "$work/b" --cache "$keep/cache" \
  --set topology.merge_radius_m=0.8 2>"$work/log2.txt" || fail "bench rerun: $(cat "$work/log2.txt")"
grep -q 'generate: cached' "$work/log2.txt" || fail "rerun regenerated: $(cat "$work/log2.txt")"
grep -q 'render: cached' "$work/log2.txt" || fail "rerun re-rendered: $(cat "$work/log2.txt")"
grep -q 'map: cached' "$work/log2.txt" && fail "rerun did not re-map after a map parameter changed"
grep -q '"merge_radius_m": 0.8' "$work/b/results.json" || fail "effective config not in results.json"
[ "$(ls -d "$keep/cache/render-"* | wc -l)" -eq 1 ] || fail "more than one render in the cache"
ls "$keep/cache" | grep -q partial && fail "staging folders left in the cache"

# --compare: a table of the numeric keys, exit 0.
cp "$keep/results.json" "$work/b2.json"
"$gist" bench --compare "$work/b2.json" "$work/b/results.json" >"$work/cmp.txt" || fail "compare exit code"
grep -q '^occupancy.iou_occupied ' "$work/cmp.txt" || fail "compare: no occupancy.iou_occupied row"
grep -q '^config.map.topology.merge_radius_m ' "$work/cmp.txt" || fail "compare: no config row"

# The preset's render default: ci-small renders every 60th pose unless told;
# --every and --set still win; other presets keep 10 fps.
every_of() {  # bench args... → the effective render.trajectory.frame_every
  "$gist" bench "$@" --print-config | python3 -c \
    'import json, sys; print(json.load(sys.stdin)["config"]["render"]["trajectory"]["frame_every"])'
}
[ "$(every_of --preset ci-small)" = 60 ] || fail "ci-small's default --every is not 60"
[ "$(every_of --preset ci-small --every 6)" = 6 ] || fail "--every 6 did not override ci-small's"
[ "$(every_of --preset ci-small --set render.trajectory.frame_every=12)" = 12 ] ||
  fail "--set render.trajectory.frame_every did not override ci-small's"
[ "$(every_of --preset paper-grocery)" = 6 ] || fail "paper-grocery's default --every is not 6"

# --seeds: a bench per seed (short walks here) and the headline over them.
"$gist" -q bench --preset ci-small --seeds 1-2 --frames 20 --out "$work/seeds" --cache "$work/seeds-cache" \
  2>"$work/log3.txt" || fail "bench --seeds: $(cat "$work/log3.txt")"
for f in seed-1/results.json seed-2/results.json results.json report.md tables/seeds.csv; do
  [ -s "$work/seeds/$f" ] || fail "bench --seeds wrote no $f"
done
python3 - "$work/seeds" <<'PY' || fail "bench --seeds results.json"
import json, math, os, sys
d = sys.argv[1]
s = json.load(open(os.path.join(d, "results.json")))
assert s["kind"] == "seeds" and s["seeds"] == [1, 2], s["seeds"]
per = [json.load(open(os.path.join(d, "seed-%d" % k, "results.json"))) for k in (1, 2)]
assert per[0]["seed"] == 1 and per[1]["seed"] == 2
row = next(r for r in s["headline"] if r["key"] == "occupancy.iou_occupied")
vals = [p["occupancy"]["iou_occupied"] for p in per]
assert row["values"] == vals and row["n"] == 2, row
assert abs(row["mean"] - sum(vals) / 2) < 1e-12, row
half = 12.706 * abs(vals[0] - vals[1]) / math.sqrt(2) / math.sqrt(2)
assert abs(row["ci95"][1] - row["mean"] - half) < 1e-9, row
PY
grep -q '^| Occupancy IoU (occupied) |' "$work/seeds/report.md" || fail "bench --seeds report: $(head -20 "$work/seeds/report.md")"

expect_error() {  # name, pattern, command...
  local name=$1 pattern=$2
  shift 2
  "$gist" "$@" >/dev/null 2>"$work/err.txt"
  [ $? -eq 1 ] || fail "$name: exit code not 1"
  [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "$name: not one line: $(cat "$work/err.txt")"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: no '$pattern' in: $(cat "$work/err.txt")"
}
expect_error unknown-preset "no-such-store" bench --preset no-such-store --out "$work/e1"
[ ! -e "$work/e1/results.json" ] || fail "results.json after an unknown preset"
expect_error bad-set "topology.merge_radius" bench --preset ci-small --out "$work/e2" \
  --set topology.merge_radius=1
[ ! -e "$work/e2/results.json" ] || fail "results.json after a bad --set"
expect_error unknown-section "nonsense" bench --preset ci-small --out "$work/e3" --set nonsense.x=1
[ ! -e "$work/e3/results.json" ] || fail "results.json after an unknown --set key"
expect_error bad-value "accuracy = 1.5" bench --preset ci-small --out "$work/e4" \
  --set simulated_labeler.accuracy=1.5
[ ! -e "$work/e4" ] || fail "output folder after a bad value"
expect_error bad-seeds "seed 2 is given twice" bench --preset ci-small --seeds 1,2,2 --out "$work/e5"
[ ! -e "$work/e5" ] || fail "output folder after a bad --seeds"

if [ "$failures" -gt 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "bench CLI: all checks passed"
