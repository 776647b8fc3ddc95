#!/usr/bin/env bash
# `gist route --to "<product>"` end to end on ci-small: the GIST, Naive and
# NavComposer-style instructions from the map's start (the same without the
# capture: the product commands never read ground truth), JSON, determinism, the
# X,Y form still working, and clear errors (unknown method, navcomposer
# without the capture's ground truth, nothing found).
#   route_cli_test.sh GIST [MAP_DIR]   (MAP_DIR: an existing ci-small bundle)
set -uo pipefail
gist=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gist" route --help | grep -q -- '--method' || fail "route --help has no --method"
if [ $# -ge 2 ]; then
  ln -s "$2" "$work/map"  # an existing bundle (the ci_small_map fixture)
else
  "$gist" -q generate --preset ci-small --seed 1 --out "$work/store" || fail "generate"
  "$gist" -q render "$work/store" --out "$work/cap" --every 60 || fail "render"
  "$gist" -q map "$work/cap" --out "$work/map" || fail "map"
fi
grep -q '"instructions"' "$work/map/metrics.json" || fail "metrics.json has no instructions block"

# The first mapped product's name.
name=$(sed -n '/"products": \[/,$p' "$work/map/map.json" | grep -m1 '"name":' |
  sed 's/.*"name": "\(.*\)",*/\1/')
[ -n "$name" ] || fail "no product name in map.json"

"$gist" route "$work/map" --to "$name" >"$work/gist.txt" || fail "route --to \"$name\""
grep -q '^gist: ' "$work/gist.txt" || fail "no gist instruction: $(cat "$work/gist.txt")"
grep -q 'Then stop\.' "$work/gist.txt" || fail "no definite end: $(cat "$work/gist.txt")"
grep -q "the map's start" "$work/gist.txt" || fail "start is not the map's start: $(cat "$work/gist.txt")"
grep -qiE 'north|south|east|west' "$work/gist.txt" && fail "cardinal direction in gist text"
"$gist" route "$work/map" --to "$name" >"$work/gist2.txt"
cmp -s "$work/gist.txt" "$work/gist2.txt" || fail "gist instruction differs between runs"

"$gist" route "$work/map" --to "$name" --method naive >"$work/naive.txt" || fail "naive"
grep -q '^naive: Head .* from the entrance' "$work/naive.txt" || fail "naive text: $(cat "$work/naive.txt")"
"$gist" route "$work/map" --to "$name" --method navcomposer >"$work/nav.txt" || fail "navcomposer"
grep -q '^navcomposer: ' "$work/nav.txt" || fail "navcomposer text: $(cat "$work/nav.txt")"
grep -q 'meter' "$work/nav.txt" && fail "navcomposer gave a distance: $(cat "$work/nav.txt")"
"$gist" route "$work/map" --to "$name" --json >"$work/route.json" || fail "route --json"
grep -q '"instruction":' "$work/route.json" || fail "json has no instruction"
grep -q '"landmarks":' "$work/route.json" || fail "json has no landmarks"
"$gist" route "$work/map" --to "$name" --set instructions.distances=false >"$work/nodist.txt" ||
  fail "--set instructions.distances=false"
grep -q 'meter' "$work/nodist.txt" && fail "no-distance ablation has distances"

# The X,Y form is unchanged.
"$gist" route "$work/map" --from 1,1 --to 2,2 --json | grep -q '"status"' || fail "route --to X,Y"

expect_error() {  # name, pattern, command...
  local name=$1 pattern=$2
  shift 2
  "$gist" "$@" >/dev/null 2>"$work/err.txt"
  [ $? -eq 1 ] || fail "$name: exit code not 1"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: message: $(cat "$work/err.txt")"
}
expect_error bad-method "--method" route "$work/map" --to "$name" --method vlm
expect_error bad-instruction-option "instructions.fine_round_m" route "$work/map" --to "$name" \
  --set instructions.fine_round_m=0
# A map whose capture (and so its ground truth) cannot be found.
mkdir -p "$work/moved"
cp -rL "$work/map" "$work/moved/map"
sed -i "s#\"path\": \"[^\"]*\"#\"path\": \"$work/nowhere\"#" "$work/moved/map/map.json"
expect_error navcomposer-no-truth "ground truth" route "$work/moved/map" --to "$name" --method navcomposer
# The product commands never read the ground truth: without the capture the
# route, its start and its instruction are the same.
"$gist" route "$work/moved/map" --to "$name" >"$work/moved.txt" || fail "gist route without the capture"
cmp -s "$work/gist.txt" "$work/moved.txt" ||
  fail "route differs without the capture: $(diff "$work/gist.txt" "$work/moved.txt")"
"$gist" search "$work/map" "$name" --json >"$work/search.json" || fail "search"
"$gist" search "$work/moved/map" "$name" --json >"$work/search-moved.json" || fail "search without the capture"
cmp -s "$work/search.json" "$work/search-moved.json" || fail "search differs without the capture"

"$gist" route "$work/map" --to "zzzqqq xxyyzz" >"$work/none.txt"
code=$?
[ $code -eq 3 ] || [ $code -eq 0 ] || fail "gibberish query: exit $code"

[ $failures -eq 0 ] && echo "route CLI: all checks passed"
exit $failures
