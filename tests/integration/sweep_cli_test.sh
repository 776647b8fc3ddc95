#!/usr/bin/env bash
# `gist sweep` through GNU parallel: the shipped ci-small sweep (2 x 2 values,
# 4 jobs sharing one rendered capture) planned, run by run-parallel.sh with one
# job made to fail, rerun (only the failed job runs again: --resume-failed),
# merged (one CSV row per job, a figure per moved metric and parameter, a
# summary), merged again byte-identically; bad specs fail at plan time with
# one line. Leaves its sweep in SHARED for cli.sweep_slurm, which runs the
# same sweep as a Slurm job array and compares the CSVs.
set -uo pipefail
gist=$1
shared=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
command -v parallel >/dev/null || { echo "FAIL: GNU parallel is not installed (scripts/install-deps.sh)"; exit 1; }

# Bad specs: exit 1 with one line naming the problem, nothing written.
cat >"$work/typo.json" <<'JSON'
{"format_version": 1, "name": "typo", "presets": ["ci-small"], "seeds": [1],
 "grid": {"topology.turn_treshold_deg": [30, 60]}}
JSON
"$gist" sweep plan "$work/typo.json" --out "$work/typo" 2>"$work/err.txt"
[ $? -eq 1 ] || fail "typo key: exit code"
[ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "typo key: not one line: $(cat "$work/err.txt")"
grep -q 'turn_treshold_deg' "$work/err.txt" || fail "typo key not named: $(cat "$work/err.txt")"
grep -q 'job 0' "$work/err.txt" || fail "typo key: job not named: $(cat "$work/err.txt")"
[ ! -e "$work/typo/jobs.json" ] || fail "typo key: jobs.json written"
cat >"$work/range.json" <<'JSON'
{"format_version": 1, "name": "range", "presets": ["ci-small"], "seeds": [1],
 "grid": {"semantic.keyframes.similarity_threshold": [0.8, 7]}}
JSON
"$gist" sweep plan "$work/range.json" --out "$work/range" 2>"$work/err.txt"
[ $? -eq 1 ] || fail "out of range value: exit code"
grep -q 'similarity_threshold' "$work/err.txt" || fail "range: $(cat "$work/err.txt")"
"$gist" sweep plan no-such-sweep --out "$work/x" 2>"$work/err.txt"
[ $? -eq 1 ] || fail "unknown sweep: exit code"
grep -q 'paper-ablation' "$work/err.txt" || fail "unknown sweep: shipped ones not listed: $(cat "$work/err.txt")"

# The shipped paper ablation plans to 60 jobs over 3 captures.
"$gist" -q sweep plan paper-ablation --out "$work/paper" || fail "plan paper-ablation"
python3 - "$work/paper/jobs.json" <<'PY' || fail "paper-ablation plan"
import json, sys
p = json.load(open(sys.argv[1]))
assert len(p["jobs"]) == 60, len(p["jobs"])
assert len(p["prepare"]) == 3, len(p["prepare"])
assert p["parameters"] == ["semantic.keyframes.similarity_threshold", "topology.turn_threshold_deg"]
assert {j["seed"] for j in p["jobs"]} == {1, 2, 3}
PY

# Plan the ci-small sweep.
rm -rf "$shared"
dir="$shared/par"
"$gist" sweep plan ci-small --out "$dir" 2>"$work/plan.txt" || fail "plan: $(cat "$work/plan.txt")"
grep -q '4 jobs' "$work/plan.txt" || fail "plan summary: $(cat "$work/plan.txt")"
for f in jobs.json jobs.tsv run-parallel.sh sweep.sbatch prepare.sbatch submit-slurm.sh; do
  [ -s "$dir/$f" ] || fail "plan: missing $f"
done
grep -q '^#SBATCH --array=0-3$' "$dir/sweep.sbatch" || fail "sweep.sbatch array"
grep -q '^#SBATCH --array=0-0$' "$dir/prepare.sbatch" || fail "prepare.sbatch array"
[ "$(wc -l <"$dir/jobs.tsv")" -eq 5 ] || fail "jobs.tsv rows"
# Planning again is a no-op; another spec into the same folder is refused.
"$gist" -q sweep plan ci-small --out "$dir" || fail "replanning the same spec"
"$gist" -q sweep plan "$work/range.json" --out "$dir" 2>/dev/null && fail "another spec accepted into a planned folder"
"$gist" sweep job "$dir" 4 2>"$work/err.txt"
[ $? -eq 1 ] || fail "job 4 of 4: exit code"
grep -q 'jobs 0-3' "$work/err.txt" || fail "job 4: $(cat "$work/err.txt")"

# Run: job 2 cannot write its folder (a file stands there), the others finish.
touch "$dir/jobs/0002"
start=$(date +%s)
JOBS=2 bash "$dir/run-parallel.sh" 2>"$work/run1.txt" && fail "run with a broken job exited 0"
for k in 0 1 3; do
  [ -s "$dir/jobs/000$k/results.json" ] || fail "job $k: no results.json ($(tail -3 "$dir/logs/job-$k.log"))"
done
[ ! -e "$dir/jobs/0002/results.json" ] || fail "job 2 should have failed"
# One render for the whole sweep, none in the jobs.
[ "$(ls -d "$dir"/cache/render-*/ | wc -l)" -eq 1 ] || fail "not one capture in the cache"
grep -q 'render: [0-9]* frames' "$dir/logs/prepare-0.log" || fail "prepare did not render"
for k in 0 1 3; do
  grep -q 'render: cached' "$dir/logs/job-$k.log" || fail "job $k rendered: $(cat "$dir/logs/job-$k.log")"
done
# A partial merge works and says what is missing.
"$gist" sweep merge "$dir" 2>"$work/merge0.txt" || fail "partial merge"
grep -q 'warning: 1 of 4 jobs' "$work/merge0.txt" || fail "partial merge warning: $(cat "$work/merge0.txt")"
grep -q 'missing: jobs 2' "$dir/merge/summary.md" || fail "summary names the missing job"

# Rerun after fixing: only job 2 runs again.
rm "$dir/jobs/0002"
JOBS=2 bash "$dir/run-parallel.sh" 2>"$work/run2.txt" || fail "rerun: $(cat "$work/run2.txt")"
[ -s "$dir/jobs/0002/results.json" ] || fail "job 2 after the rerun"
python3 - "$dir/joblog" <<'PY' || fail "joblog: only job 2 should have rerun"
import sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])][1:]
runs = {}
for r in rows:
    runs.setdefault(int(r[0]), []).append(int(r[6]))   # Seq -> exit values
assert runs == {1: [0], 2: [0], 3: [1, 0], 4: [0]}, runs
PY
echo "sweep of 4 jobs (1 render): $(( $(date +%s) - start )) s"

# Merge: one row per job, parameters, metrics; figures; deterministic.
"$gist" sweep merge "$dir" 2>"$work/merge.txt" || fail "merge: $(cat "$work/merge.txt")"
csv="$dir/merge/results.csv"
python3 - "$csv" "$dir/merge" <<'PY' || fail "results.csv"
import csv, os, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert [r["job"] for r in rows] == ["0", "1", "2", "3"], [r["job"] for r in rows]
head = list(rows[0].keys())
assert head[:5] == ["job", "preset", "seed", "semantic.keyframes.similarity_threshold",
                    "topology.turn_threshold_deg"], head[:5]
assert [(r["semantic.keyframes.similarity_threshold"], r["topology.turn_threshold_deg"]) for r in rows] == \
    [("0.75", "30"), ("0.75", "90"), ("0.9", "30"), ("0.9", "90")]
for k in ("keyframes.keyframes", "occupancy.iou_occupied", "semantic_map.sku_recall"):
    assert k in head, k
    assert all(r[k] != "" for r in rows), k
assert not any(k.startswith(("timings_s", "run.", "provenance", "config")) for k in head)
# The keyframe threshold changes the keyframes; the turn threshold does not.
kf = [float(r["keyframes.keyframes"]) for r in rows]
assert kf[0] == kf[1] and kf[2] == kf[3] and kf[0] < kf[2], kf
plots = os.listdir(os.path.join(sys.argv[2], "plots"))
assert "keyframes.keyframes--semantic.keyframes.similarity_threshold.png" in plots, plots
assert all(os.path.getsize(os.path.join(sys.argv[2], "plots", p)) > 5000 for p in plots)
PY
grep -q '^## semantic.keyframes.similarity_threshold' "$dir/merge/summary.md" || fail "summary.md"
cp -r "$dir/merge" "$work/merge1"
"$gist" -q sweep merge "$dir" || fail "merge again"
diff -r "$work/merge1" "$dir/merge" >/dev/null || fail "merging twice differs"

if [ "$failures" -eq 0 ]; then echo "sweep_cli_test: all passed"; else exit 1; fi
