#!/usr/bin/env bash
# `gist judge MAP --instructions FILE.json` on the ci-small fixture: a route
# of one's own and one of ci-small's drawn scenarios (d01) judged and
# followed per id, as a table and as JSON keyed by the same ids, with the judge's and follower's
# versions; byte-identical between runs; errors name the file and the id.
#   judge_cli_test.sh GIST MAP_DIR STORE_DIR
set -uo pipefail
gist=$1
map=$2
store=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gist" judge --help | grep -q -- '--instructions' || fail "judge --help"
# The entrance and the first product of the store's catalogue.
read -r x y name < <(python3 - "$store" <<'PY'
import json, sys
d = sys.argv[1]
scene = json.load(open(d + "/scene.json"))
cat = json.load(open(d + "/catalogue.json"))
placed = {p["sku_id"] for p in scene["placements"]}
sku = next(s for s in cat["skus"] if s["id"] in placed)
e = scene["entrance"]["p_m"]
print(e[0], e[1], sku["name"])
PY
)
[ -n "$name" ] || fail "no product in the store"
python3 - "$work/in.json" "$x" "$y" "$name" <<'PY'
import json, sys
out, x, y, name = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
json.dump({
  "plain": {"from": [x, y], "to": name,
            "text": "Walk straight ahead for about 4 meters, then stop. The " + name + " is on your left."},
  "cardinal": {"from": [x, y], "to": name,
               "text": "Head north, then east. It is over there by the red crates."},
  "drawn": {"scenario": "d01", "text": "Walk straight ahead and stop."},
}, open(out, "w"))
PY
"$gist" -q judge "$map" --instructions "$work/in.json" --trials 20 >"$work/table.txt" ||
  fail "judge: $(cat "$work/table.txt")"
grep -q '^plain ' "$work/table.txt" || fail "no row for plain: $(cat "$work/table.txt")"
grep -q 'blind_cane' "$work/table.txt" || fail "no persona rows"
grep -q 'judge judge_v2, follower follower_v2' "$work/table.txt" || fail "no versions line"
"$gist" -q judge "$map" --instructions "$work/in.json" --trials 20 --json >"$work/a.json" || fail "judge --json"
"$gist" -q judge "$map" --instructions "$work/in.json" --trials 20 --json >"$work/b.json"
cmp -s "$work/a.json" "$work/b.json" || fail "judge --json differs between runs"
python3 - "$work/a.json" <<'PY' || fail "judge --json content"
import json, sys
j = json.load(open(sys.argv[1]))
assert sorted(j) == ["cardinal", "drawn", "plain"], sorted(j)
for k, v in j.items():
    assert v["judge_version"] == "judge_v2" and v["follower_version"] == "follower_v2", v
    for c in ("ego", "landmark", "cognitive", "safety", "universal"):
        assert 1 <= v["judge"][c]["score"] <= 5, (k, c)
    assert set(v["follower"]) == {"sighted_typical", "sighted_poor_sod", "low_vision", "blind_cane"}
    assert v["parse"]["steps"], k
# Cardinal words and pointing: egocentric clarity and universal design low.
assert j["cardinal"]["judge"]["ego"]["score"] <= 3, j["cardinal"]["judge"]["rationale"]
assert j["cardinal"]["judge"]["universal"]["score"] <= 2, j["cardinal"]["judge"]["rationale"]
assert j["cardinal"]["judge"]["ego"]["score"] < j["plain"]["judge"]["ego"]["score"]
PY

# Errors: exit 1 with a message naming the file and the id.
echo '{"x": {"scenario": "s99", "text": "Walk."}}' >"$work/bad1.json"
"$gist" -q judge "$map" --instructions "$work/bad1.json" 2>"$work/err1.txt" >/dev/null
[ $? -eq 1 ] || fail "unknown scenario: exit code"
grep -q 'bad1.json: "x": scenario "s99"' "$work/err1.txt" || fail "unknown scenario: $(cat "$work/err1.txt")"
echo '{"x": {"from": [0, 0], "to": "No Such Product", "text": "Walk."}}' >"$work/bad2.json"
"$gist" -q judge "$map" --instructions "$work/bad2.json" 2>"$work/err2.txt" >/dev/null
grep -q 'no product named "No Such Product"' "$work/err2.txt" || fail "unknown product: $(cat "$work/err2.txt")"
echo '{"x": {"scenario": "s01"}}' >"$work/bad3.json"
"$gist" -q judge "$map" --instructions "$work/bad3.json" 2>"$work/err3.txt" >/dev/null
grep -q 'text' "$work/err3.txt" || fail "missing text: $(cat "$work/err3.txt")"
echo '[]' >"$work/bad4.json"
"$gist" -q judge "$map" --instructions "$work/bad4.json" 2>"$work/err4.txt" >/dev/null
grep -q 'bad4.json: must be a non-empty object' "$work/err4.txt" || fail "not an object: $(cat "$work/err4.txt")"
echo '{"x": {"scenario": "s01", "text": "a", "colour": 1}}' >"$work/bad5.json"
"$gist" -q judge "$map" --instructions "$work/bad5.json" 2>"$work/err5.txt" >/dev/null
grep -q 'colour' "$work/err5.txt" || fail "unknown key: $(cat "$work/err5.txt")"

[ $failures -eq 0 ] && echo "judge_cli_test: ok"
exit $((failures > 0))
