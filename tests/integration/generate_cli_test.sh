#!/usr/bin/env bash
# `gist generate` end to end: presets, determinism, the paper's scenarios, and
# bad specs (one-line error naming the field, non-zero exit, no output left).
set -uo pipefail
gist=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gist" --version | grep -q '^gist ' || fail "--version"
"$gist" --help | grep -q generate || fail "--help lists generate"
"$gist" generate --help | grep -q -- '--seed' || fail "generate --help"
"$gist" frobnicate >/dev/null 2>&1; [ $? -eq 2 ] || fail "unknown subcommand must exit 2"

presets=$("$gist" generate --list-presets)
for p in paper-grocery ci-small warehouse; do
  grep -q "^$p " <<<"$presets" || fail "--list-presets lacks $p"
done

# Same seed: byte-identical folders. Different seed: a different layout.
"$gist" -q generate --preset ci-small --seed 3 --out "$work/a" || fail "generate ci-small"
"$gist" -q generate --preset ci-small --seed 3 --out "$work/b" || fail "generate ci-small again"
diff -r "$work/a" "$work/b" >/dev/null || fail "same seed gave different output"
"$gist" -q generate --preset ci-small --seed 4 --out "$work/c" || fail "generate seed 4"
cmp -s "$work/a/scene.json" "$work/c/scene.json" && fail "different seeds gave the same scene"
# Never replace what generate did not write: a user's folder is refused (and
# left as it was, no staging folder beside it) unless --force; a rerun over
# its own output is fine.
mkdir -p "$work/mine" && echo keep >"$work/mine/keep.txt"
"$gist" -q generate --preset ci-small --seed 3 --out "$work/mine" 2>"$work/err.txt"
[ $? -eq 1 ] || fail "generate over a user's folder: exit code not 1"
grep -q -- "--force" "$work/err.txt" || fail "no --force hint: $(cat "$work/err.txt")"
[ -f "$work/mine/keep.txt" ] || fail "a user's folder was replaced"
ls -d "$work"/mine.partial-* >/dev/null 2>&1 && fail "a staging folder was left"
"$gist" -q generate --preset ci-small --seed 3 --out "$work/mine" --force || fail "generate --force"
[ -f "$work/mine/scene.json" ] && [ ! -e "$work/mine/keep.txt" ] || fail "--force did not replace"
"$gist" -q generate --preset ci-small --seed 3 --out "$work/a" || fail "generate over its own output"
"$gist" -q render "$work/a" --out "$work/a" --every 600 2>"$work/err.txt"
[ $? -eq 1 ] && grep -q "is the input" "$work/err.txt" || fail "render over its store: $(cat "$work/err.txt")"
[ -f "$work/a/scene.json" ] || fail "render replaced its input"
"$gist" -q generate --preset ci-small --seed 3 --out / 2>"$work/err.txt"
[ $? -eq 1 ] && grep -q "root" "$work/err.txt" || fail "generate --out /: $(cat "$work/err.txt")"
# A staging folder of a process that is gone (a crash, kill -9) is removed
# by the next run; SIGTERM removes the run's own and exits 143.
sh -c 'exit 0' & dead=$!
wait $dead
mkdir -p "$work/st.partial-$dead-0/junk"
"$gist" -q generate --preset ci-small --seed 3 --out "$work/st" || fail "generate st"
[ ! -e "$work/st.partial-$dead-0" ] || fail "a dead run's staging folder was left"
"$gist" -q render "$work/st" --out "$work/cap" --every 6 2>"$work/err.txt" &
pid=$!
for _ in $(seq 200); do
  ls -d "$work"/cap.partial-* >/dev/null 2>&1 && break
  sleep 0.1
done
kill -TERM $pid
wait $pid
code=$?
[ $code -eq 143 ] || fail "render after SIGTERM: exit $code"
grep -q "interrupted" "$work/err.txt" || fail "no interrupt message: $(cat "$work/err.txt")"
ls -d "$work"/cap.partial-* >/dev/null 2>&1 && fail "SIGTERM left a staging folder"
[ ! -e "$work/cap" ] || fail "SIGTERM left an output"
for f in scene.json catalogue.json scenarios.csv products.csv aisle_graph.json occupancy.pgm \
         occupancy.yaml zones.png zones.json store.png; do
  [ -s "$work/a/$f" ] || fail "missing $f"
done
# Piped: no progress bar control characters on stderr.
"$gist" generate --preset ci-small --seed 3 --out "$work/d" 2>"$work/stderr.txt" >/dev/null
grep -q $'\r' "$work/stderr.txt" && fail "progress drawn while piped"

# The paper's store: 15 scenarios, all within tolerance for seed 1.
"$gist" -q generate --preset paper-grocery --seed 1 --out "$work/paper" || fail "generate paper-grocery"
rows=$(tail -n +2 "$work/paper/scenarios.csv" | wc -l)
[ "$rows" -eq 15 ] || fail "scenarios.csv has $rows rows, want 15"
bad=$(tail -n +2 "$work/paper/scenarios.csv" | awk -F, '$(NF-2) != "true"' | wc -l)
[ "$bad" -eq 0 ] || fail "$bad scenarios outside tolerance for seed 1"

# Bad specs.
expect_error() {  # name, pattern, then gist args
  local name=$1 pattern=$2
  shift 2
  local out="$work/bad-$name"
  "$gist" generate "$@" --out "$out" >/dev/null 2>"$work/err.txt"
  local rc=$?
  [ $rc -ne 0 ] || fail "$name: exit 0"
  [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "$name: error is not one line: $(cat "$work/err.txt")"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: error does not name '$pattern': $(cat "$work/err.txt")"
  [ ! -e "$out" ] || fail "$name: output folder left behind"
  ls "$work" | grep -q partial && fail "$name: staging folder left behind"
}
printf '{"format_version": 1, "store": {"area_m2": 300, "widht_m": 3}}' >"$work/unknown.json"
expect_error unknown-key "store.widht_m: unknown key" --spec "$work/unknown.json"
printf '{"format_version": 1, "aisles": {"width_min_m": -1}}' >"$work/negative.json"
expect_error negative-width "aisles.width_min_m" --spec "$work/negative.json"
printf '{"format_version": 1, "store": {"area_m2": 25}}' >"$work/small.json"
expect_error too-small "too small for its fixtures" --spec "$work/small.json"
printf '{"format_version": 1, "store": {"area_m2": 300' >"$work/malformed.json"
expect_error malformed "malformed JSON" --spec "$work/malformed.json"
expect_error missing-file "nope.json: no such file" --spec "$work/nope.json"
expect_error bad-override "shelving.levels" --preset ci-small --set shelving.levels=0
expect_error unknown-preset "preset 'nope' does not exist" --preset nope

if [ $failures -eq 0 ]; then echo "generate CLI: all checks passed"; else exit 1; fi
