#!/usr/bin/env bash
# `gist search` end to end on ci-small (or on the bundle given as $2): intent queries (attributes, dishes,
# misspellings) answered with targets and routes, JSON output, the named
# "nothing found" outcome (exit 3) and one-line errors (exit 1).
set -uo pipefail
gist=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gist" search --help | grep -q -- '--ontology' || fail "search --help"
if [ $# -ge 2 ]; then
  map=$2  # an existing bundle (for development: skips generate/render/map)
else
  "$gist" -q generate --preset ci-small --seed 1 --out "$work/store" || fail "generate"
  "$gist" -q render "$work/store" --out "$work/cap" --every 60 || fail "render"
  "$gist" -q map "$work/cap" --out "$work/map" || fail "map"
  map=$work/map
fi

search() {  # expected exit code, output file, args...
  local code=$1 out=$2
  shift 2
  "$gist" -q search "$map" "$@" >"$out" 2>"$work/err.txt"
  local got=$?
  local what="$*"
  [ $got -eq "$code" ] || fail "search ${what:0:60}: exit $got, not $code: $(head -c 300 "$out" "$work/err.txt")"
}

search 0 "$work/vegan.txt" "vegan protein"
grep -q 'attribute: vegan + protein' "$work/vegan.txt" || fail "vegan protein: $(cat "$work/vegan.txt")"
grep -q '^targets:' "$work/vegan.txt" || fail "vegan protein: no targets"
grep -q '^route from' "$work/vegan.txt" || fail "vegan protein: no route"

search 0 "$work/biryani.txt" "biryani ingredients"
grep -q '(dish biryani)' "$work/biryani.txt" || fail "biryani: not a dish: $(cat "$work/biryani.txt")"
grep -q 'basmati rice →' "$work/biryani.txt" || fail "biryani: no basmati rice target"
grep -q 'stops' "$work/biryani.txt" || fail "biryani: no multi-stop route"

search 0 "$work/pav.txt" "what do I need for pav bhaji"
grep -q '(dish pav_bhaji)' "$work/pav.txt" || fail "pav bhaji: $(cat "$work/pav.txt")"

search 0 "$work/fuzzy.txt" "basmtai rice" --top 3
grep -q "fuzzy match for 'basmtai'" "$work/fuzzy.txt" || fail "misspelling: $(cat "$work/fuzzy.txt")"
[ "$(grep -c '^ *[0-9]*\. ' "$work/fuzzy.txt" | head -1)" -ge 1 ] || fail "misspelling: no results"

search 0 "$work/json.txt" "daal" --json --from 1,1
grep -q '"status": "found"\|"status": "zone_estimate"' "$work/json.txt" || fail "json status: $(head -5 "$work/json.txt")"
grep -q '"intent": "category"' "$work/json.txt" || fail "json intent"
grep -q '"from_m": \[' "$work/json.txt" || fail "json from"

search 3 "$work/none.txt" "xqzvbnm wqrtp"
grep -q 'not_found' "$work/none.txt" || fail "nothing found not named: $(cat "$work/none.txt")"

big=$(printf 'spicy %.0s' $(seq 1 2000))
search 0 "$work/big.txt" "$big"
grep -q 'note: query truncated to 256' "$work/big.txt" || fail "10 kB query not truncated"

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
expect_error empty-query "empty query" search "$map" ""
expect_error no-letters "no letters" search "$map" "?!%"
expect_error missing-map "nope" search "$work/nope" "dal"
want_exit=2 expect_error bad-top "--top: '0' must be an integer in \[1, 1000\]" search "$map" "dal" --top 0
echo '{"format_version": 1, "zones": []}' >"$work/bad.json"
expect_error bad-ontology "bad.json" search "$map" "dal" --ontology "$work/bad.json"

[ $failures -eq 0 ] || { echo "$failures failure(s)"; exit 1; }
echo "search CLI: all checks passed"
