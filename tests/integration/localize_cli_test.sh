#!/usr/bin/env bash
# `gist localize` end to end on ci-small (or on the bundle and capture given
# as $2 $3): a frame localized to top-k poses (text and JSON), the pose map
# cached in the bundle and reused, gist map's metrics.json "localization"
# block and localization.png, and one-line errors (exit 1) for a bad frame,
# a missing map, a corrupt posemap.bin and malformed options.
set -uo pipefail
gist=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gist" localize --help | grep -q -- '--frame' || fail "localize --help"
if [ $# -ge 3 ]; then
  map=$2
  cap=$3
else
  "$gist" -q generate --preset ci-small --seed 1 --out "$work/store" || fail "generate"
  "$gist" -q render "$work/store" --out "$work/cap" --every 60 || fail "render"
  "$gist" -q map "$work/cap" --out "$work/map" || fail "map"
  map=$work/map
  cap=$work/cap
fi

# gist map scored the localizer and cached the pose map.
[ -f "$map/posemap.bin" ] || fail "no posemap.bin in the bundle"
[ -f "$map/localization.png" ] || fail "no localization.png in the bundle"
python3 - "$map/metrics.json" <<'PY' || fail "metrics.json localization block"
import json, sys
loc = json.load(open(sys.argv[1]))["localization"]
for k in ("top1_m", "top3_m", "top5_m", "zone_accuracy", "frames_200",
          "drift_walk", "particle_filter", "aliasing", "paper"):
    assert k in loc, k
assert loc["paper"]["top5_m"] == 1.45
assert loc["top5_m"] is None or loc["top5_m"] <= loc["top1_m"] + 1e-9
assert loc["particle_filter"]["frames"] >= 1
PY

# A frame that sees products: top-5 poses.
frame=$(python3 -c "
import json,sys
rows=json.load(open('$map/metrics.json'))['localization']['paper_frames']['rows']
print(next(r['frame'] for r in rows if r['labels']>0))")
"$gist" -q localize "$map" --capture "$cap" --frame "$frame" >"$work/out.txt" 2>"$work/err.txt"
[ $? -eq 0 ] || fail "localize frame $frame: $(cat "$work/err.txt")"
grep -q '^top 5 of ' "$work/out.txt" || fail "no top 5: $(cat "$work/out.txt")"
[ "$(grep -c '^  [0-9]\. (' "$work/out.txt")" -eq 5 ] || fail "not 5 hypotheses"

"$gist" localize "$map" --capture "$cap" --frame "$frame" --k 3 --json >"$work/out.json" 2>"$work/err.txt"
[ $? -eq 0 ] || fail "localize --json: $(cat "$work/err.txt")"
python3 - "$work/out.json" <<'PY' || fail "json answer"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["status"] == "ok", j["status"]
assert len(j["hypotheses"]) == 3
s = [h["score"] for h in j["hypotheses"]]
assert s == sorted(s, reverse=True)
assert j["pose_map"]["rebuilt"] is False  # gist map's cache was reused
PY
# Same answer twice (deterministic).
"$gist" localize "$map" --capture "$cap" --frame "$frame" --k 3 --json >"$work/again.json" 2>/dev/null
cmp -s "$work/out.json" "$work/again.json" || fail "two runs differ"

# An option that changes the pose map rebuilds it.
"$gist" localize "$map" --capture "$cap" --frame "$frame" --json --set localizer.rays=10 >"$work/r10.json" 2>/dev/null
grep -q '"rebuilt": true' "$work/r10.json" || fail "rays=10 did not rebuild the pose map"

expect_error() {  # name, pattern, command...
  local name=$1 pattern=$2
  shift 2
  "$gist" "$@" >/dev/null 2>"$work/err.txt"
  local rc=$?
  # 1: bad data; 2 (want_exit=2): a usage error, a flag's value refused.
  [ "$rc" -eq "${want_exit:-1}" ] || fail "$name: exit code $rc, not ${want_exit:-1}"
  [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "$name: not one line: $(cat "$work/err.txt")"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: no '$pattern' in: $(cat "$work/err.txt")"
}
expect_error bad-frame "--frame 999999" localize "$map" --capture "$cap" --frame 999999
want_exit=2 expect_error negative-frame "--frame: '-1' must be an integer" localize "$map" --capture "$cap" --frame -1
expect_error missing-map "nope" localize "$work/nope" --capture "$cap" --frame 0
expect_error missing-capture "nocap" localize "$map" --capture "$work/nocap" --frame 0
want_exit=2 expect_error bad-k "--k: '0' must be an integer in \[1, 1000\]" localize "$map" --capture "$cap" --frame 0 --k 0
expect_error bad-option "localizer.rayz" localize "$map" --capture "$cap" --frame 0 --set localizer.rayz=3
echo '{"localizer": {"rays": "many"}}' >"$work/bad.json"
expect_error bad-config "localizer.rays" localize "$map" --capture "$cap" --frame 0 --config "$work/bad.json"
cp -r "$map" "$work/corrupt"
printf 'garbage' >"$work/corrupt/posemap.bin"
expect_error corrupt-posemap "posemap.bin" localize "$work/corrupt" --capture "$cap" --frame "$frame"
"$gist" -q localize "$work/corrupt" --capture "$cap" --frame "$frame" --rebuild-posemap >/dev/null 2>&1 ||
  fail "--rebuild-posemap did not recover from a corrupt file"

[ $failures -eq 0 ] || { echo "$failures failure(s)"; exit 1; }
echo "localize CLI: all checks passed"
