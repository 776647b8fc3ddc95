#!/usr/bin/env bash
# The model back ends end to end on ci-small against a local fake
# OpenAI-compatible server (fake_openai_server.py, started and stopped here):
# the defaults stay offline (llm flags alone change nothing and make no
# request), `gist map --labeler llm --zones llm` labels through the server and
# fills the cache beside the map, a rerun makes zero requests and gives the
# same map, --llm-cache-only reproduces it with the server gone, `gist route
# --method llm` (every --visual input) and `gist search --search llm` answer,
# and misuse fails with a clear message.
set -uo pipefail
gist=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
server_pid=""
cleanup() {
  [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
python=python3
[ -x /usr/bin/python3 ] && python=/usr/bin/python3

"$gist" -q generate --preset ci-small --seed 1 --out "$work/store" || fail "generate"
"$gist" -q render "$work/store" --out "$work/cap" --frames 2400 --every 60 || fail "render"

# Defaults: offline, and llm flags without an llm back end change nothing.
"$gist" -q map "$work/cap" --out "$work/m0" --no-metrics || fail "map (defaults)"
"$gist" -q map "$work/cap" --out "$work/m1" --no-metrics --llm-endpoint http://127.0.0.1:1 \
  --llm-model nothing || fail "map with llm flags but no llm back end"
cmp -s "$work/m0/map.json" "$work/m1/map.json" || fail "llm flags alone changed map.json"
ls -d "$work"/*.llm-cache >/dev/null 2>&1 && fail "a cache folder appeared without an llm back end"
grep -q '"llm"' "$work/m0/map.json" && fail "default map.json mentions llm"

# The fake server.
"$python" "$here/fake_openai_server.py" "$work/port" "$work/count" &
server_pid=$!
for _ in $(seq 1 100); do [ -s "$work/port" ] && break; sleep 0.05; done
[ -s "$work/port" ] || fail "fake server did not start"
url="http://127.0.0.1:$(cat "$work/port")"
llm=(--llm-endpoint "$url" --llm-model fake-vlm)

"$gist" -q map "$work/cap" --out "$work/ml" --no-metrics --labeler llm --zones llm "${llm[@]}" ||
  fail "map --labeler llm --zones llm"
grep -q '"llm:fake-vlm/labeler_v1"' "$work/ml/map.json" || fail "map.json does not name the llm labeller"
grep -q 'Fake Masala' "$work/ml/map.json" || fail "no llm labels in map.json"
grep -q '"zone_failures": \[\]' "$work/ml/map.json" || fail "zone failures recorded: $(grep -A3 zone_failures "$work/ml/map.json")"
first=$(cat "$work/count")
[ "$first" -gt 0 ] || fail "the llm map made no requests"
[ "$(find "$work/ml.llm-cache" -name '*.json' | wc -l)" -gt 0 ] || fail "no cache entries beside the map"

# A rerun from the cache: zero requests, the same map.
"$gist" -q map "$work/cap" --out "$work/ml2" --no-metrics --labeler llm --zones llm "${llm[@]}" \
  --llm-cache "$work/ml.llm-cache" || fail "map rerun"
[ "$(cat "$work/count")" -eq "$first" ] || fail "the rerun made requests ($first → $(cat "$work/count"))"
cmp -s "$work/ml/map.json" "$work/ml2/map.json" || fail "rerun map.json differs"

# route and search through the server.
name=$(sed -n '/"products": \[/,$p' "$work/ml/map.json" | grep -m1 '"name":' |
  sed 's/.*"name": "\(.*\)",*/\1/')
for v in full topology_only map_only text_only naive_map; do
  "$gist" route "$work/ml" --to "$name" --method llm --visual "$v" "${llm[@]}" \
    >"$work/route_$v.txt" || fail "route --method llm --visual $v"
  grep -q '^llm: Walk straight ahead' "$work/route_$v.txt" || fail "route $v: $(cat "$work/route_$v.txt")"
done
"$gist" search "$work/ml" "masala" --search llm --json "${llm[@]}" >"$work/search.json" ||
  fail "search --search llm"
grep -q '"fake choice"' "$work/search.json" || fail "search answer: $(head -c 300 "$work/search.json")"

# The instruction scoring with --instructions llm: the visual ablation's
# writers and NavComposer's summariser answer through the server, and the
# summariser's text is judged and followed as "navcomposer_llm" (ci-small's
# drawn scenarios).
"$gist" -q map "$work/cap" --out "$work/mi" --instructions llm "${llm[@]}" ||
  fail "map --instructions llm"
$python - "$work/mi/metrics.json" <<'PY' || fail "metrics.json llm_instructions"
import json, sys
ins = json.load(open(sys.argv[1]))["instructions"]
llm = ins["llm_instructions"]
assert llm["navcomposer_summarizer"] == "llm:fake-vlm/navcomposer_v1", llm["navcomposer_summarizer"]
assert llm["navcomposer_llm"]["scenarios"] == ins["navcomposer"]["scenarios"] > 0, llm["navcomposer_llm"]
texts = [r["navcomposer_llm"]["text"] for r in ins["scenarios"] if r["navcomposer"]["text"]]
assert texts and all(t.startswith("Walk straight ahead") for t in texts), texts
PY

# The server gone: --llm-cache-only reproduces the map; a miss fails clearly.
kill "$server_pid"
wait "$server_pid" 2>/dev/null
server_pid=""
"$gist" -q map "$work/cap" --out "$work/ml3" --no-metrics --labeler llm --zones llm --llm-model fake-vlm \
  --llm-cache "$work/ml.llm-cache" --llm-cache-only || fail "map --llm-cache-only"
cmp -s "$work/ml/map.json" "$work/ml3/map.json" || fail "cache-only map.json differs"
"$gist" -q map "$work/cap" --out "$work/ml4" --no-metrics --labeler llm --llm-model other-model \
  --llm-cache "$work/ml.llm-cache" --llm-cache-only 2>"$work/err.txt"
[ $? -eq 1 ] || fail "cache-only miss: exit code not 1"
grep -q -- '--llm-cache-only' "$work/err.txt" || fail "cache-only miss message: $(cat "$work/err.txt")"
[ -e "$work/ml4" ] && fail "a failed map left output"

"$gist" -q map "$work/cap" --out "$work/ml5" --labeler llm 2>"$work/err.txt"
[ $? -eq 1 ] || fail "--labeler llm without a model: exit code not 1"
grep -q -- '--labeler llm needs --llm-model' "$work/err.txt" || fail "no-model message: $(cat "$work/err.txt")"
if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "llm_cli_test: ok"
