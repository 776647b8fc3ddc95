#!/usr/bin/env bash
# Runs every libFuzzer target of fuzz/ (or the ones named) for SECONDS each,
# two at a time (one per core), under ASan + UBSan; not part of CI.
#
#   scripts/fuzz.sh                 # 600 s per target
#   scripts/fuzz.sh 60 posemap web_app
#
# Builds the GIST_FUZZ configuration in build/fuzz (Clang 16, Debian's
# clang-16; installed when missing). Each target starts from its committed
# corpus fuzz/corpus/<target>/ (read only) and a working corpus
# build/fuzz/corpus/<target>/ (kept between runs); a crash, timeout (10 s)
# or out-of-memory input (2 GiB) is written to fuzz/crashes/<target>/,
# which the replay tests (ctest -L unit, fuzz.<target>) run from then on.
# libFuzzer runs in fork mode with crashes ignored, so a target keeps going
# for all of SECONDS after its first crash. With GIST_FUZZ_MERGE=1 the
# working corpus is then merged, minimised (-merge=1), into
# fuzz/corpus/<target>/: the seeds and the merge's smallest inputs up to
# 16 KB (GIST_FUZZ_CORPUS_KB) and 300 files per target (30 for
# capture_folder), so
# the committed corpora stay small and fuzz.replay fast
# (GIST_FUZZ_MERGE=1 scripts/fuzz.sh 0 merges only). A table
# prints per target the executions per second and the coverage reached
# (libFuzzer's cov: edges and ft: features). Logs: build/fuzz/logs/.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
seconds=${1:-600}
shift || true
build=build/fuzz
jobs=${GIST_FUZZ_JOBS:-2}

if [ $# -gt 0 ]; then
  targets=("$@")
else
  targets=()
  for f in fuzz/*_fuzz.cc; do
    n=$(basename "$f" _fuzz.cc)
    targets+=("$n")
  done
fi

# Longest input each target is given: a few frames of a CSV, a small image,
# a scene or spec of a few fixtures.
max_len() {
  case $1 in
    camera_matrix_csv) echo 512 ;;
    odometry_csv | search_query | instruction) echo 4096 ;;
    capture_folder | map_bundle | posemap | web_app) echo 16384 ;;
    scene_json | store_spec_json) echo 32768 ;;
    *) echo 4096 ;;
  esac
}

# KB and files of fuzzer-found inputs (beyond the seeds) the merge keeps per
# target: fuzz.replay runs them all in the CI, and a capture_folder input (a
# whole capture opened, its images decoded) costs ~25 ms under ASan.
corpus_kb() { echo "${GIST_FUZZ_CORPUS_KB:-16}"; }
corpus_files() {
  case $1 in
    capture_folder) echo 30 ;;
    *) echo 300 ;;
  esac
}

if ! command -v clang++-16 >/dev/null || [ ! -e /usr/lib/llvm-16/lib/clang/16/lib/linux/libclang_rt.fuzzer-x86_64.a ]; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get install -y -qq --no-install-recommends clang-16 libclang-rt-16-dev >/dev/null
fi

echo "== build ($build)"
CC=clang-16 CXX=clang++-16 cmake -S . -B $build -G Ninja -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DGIST_FUZZ=ON \
  -DGIST_BUILD_BENCHMARKS=OFF -DGIST_UNITY_BUILD=ON -DGIST_PRECOMPILE_HEADERS=ON >/dev/null
cmake --build $build -j "$jobs" --target gist_fuzz_targets

mkdir -p $build/logs
symbolizer=$(command -v llvm-symbolizer-16 || command -v llvm-symbolizer || true)
run_one() {
  local t=$1
  local work=$root/$build/corpus/$t
  local crashes=$root/fuzz/crashes/$t
  local tmp=$root/$build/tmp/$t
  mkdir -p "$work" "$crashes" "$root/fuzz/corpus/$t"
  rm -rf "$tmp" && mkdir -p "$tmp"
  # Each run's scratch folders (fuzz/fuzz_support.h) go under $tmp, so a
  # worker that died leaves nothing in /tmp.
  [ "$seconds" -gt 0 ] &&
  TMPDIR=$tmp ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ASAN_SYMBOLIZER_PATH=$symbolizer \
    "$root/$build/fuzz/${t}_fuzz" -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len="$(max_len "$t")" \
    -artifact_prefix="$crashes/" -print_final_stats=1 \
    "$work" "$root/fuzz/corpus/$t" >"$root/$build/logs/$t.log" 2>&1 || true
  if [ "${GIST_FUZZ_MERGE:-0}" = 1 ]; then
    local merged=$root/$build/merged/$t
    rm -rf "$merged" && mkdir -p "$merged"
    TMPDIR=$tmp ASAN_OPTIONS=detect_leaks=0 "$root/$build/fuzz/${t}_fuzz" -merge=1 \
      -max_len="$(max_len "$t")" -timeout=10 -rss_limit_mb=2048 \
      "$merged" "$root/fuzz/corpus/$t" "$work" >"$root/$build/logs/$t.merge.log" 2>&1 || true
    # The committed corpus stays small: the seeds, then the merge's inputs
    # smallest first up to corpus_kb (above).
    local budget=$(($(corpus_kb "$t") * 1024)) used=0 files=0 f size
    find "$root/fuzz/corpus/$t" -type f ! -name 'seed-*' -delete
    # The merge names its inputs by their SHA-1: the seeds are there already.
    local seeds
    seeds=$(sha1sum "$root/fuzz/corpus/$t"/seed-* 2>/dev/null | cut -d' ' -f1 || true)
    while read -r size f; do
      grep -qx "$(basename "$f")" <<<"$seeds" && continue
      [ $((used + size)) -gt "$budget" ] || [ "$files" -ge "$(corpus_files "$t")" ] && break
      cp "$f" "$root/fuzz/corpus/$t/"
      used=$((used + size))
      files=$((files + 1))
    done < <(find "$merged" -type f -printf '%s %p\n' | sort -n)
  fi
  rm -rf "$tmp"
}

echo "== fuzzing ${#targets[@]} targets, ${seconds} s each, $jobs at a time"
start=$(date +%s)
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n
    running=$((running - 1))
  fi
  echo "   $t"
  run_one "$t" &
  running=$((running + 1))
done
wait

# The last status line of each log: "#N: cov: C ft: F corp: ... exec/s: E
# oom/timeout/crash: a/b/c time: Ts ..." in fork mode.
printf '\n%-18s %8s %10s %8s %8s %7s %12s %s\n' target seconds execs exec/s cov ft corpus "oom/timeout/crash"
for t in "${targets[@]}"; do
  log=$build/logs/$t.log
  line=$(grep -E '^#[0-9]+: cov: ' "$log" | tail -1 || true)
  execs=$(sed -nE 's/^#([0-9]+):.*/\1/p' <<<"$line")
  cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$line")
  ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$line")
  eps=$(sed -nE 's/.* exec\/s: ([0-9]+).*/\1/p' <<<"$line")
  time=$(sed -nE 's/.* time: ([0-9]+)s.*/\1/p' <<<"$line")
  found=$(sed -nE 's/.* oom\/timeout\/crash: ([0-9]+\/[0-9]+\/[0-9]+).*/\1/p' <<<"$line")
  files=$(find "fuzz/corpus/$t" "$build/corpus/$t" -type f 2>/dev/null | wc -l)
  printf '%-18s %8s %10s %8s %8s %7s %12s %s\n' "$t" "${time:-?}" "${execs:-?}" "${eps:-?}" \
    "${cov:-?}" "${ft:-?}" "$files" "${found:-?}"
done
echo "wall time: $(($(date +%s) - start)) s; new crash inputs (if any):"
git status --short -- fuzz/crashes | sed 's/^/   /'
