#!/usr/bin/env bash
# The main job, from a fresh clone on Debian 12 (as root, or with sudo): installs
# what it needs, builds `gist`, and runs the benchmark on the paper's store:
# generate paper-grocery (seed 1) → render the whole scanning walk (~8,700
# frames) → map → evaluate → report, into out/bench/ (report.html, report.md,
# results.json, tables/*.csv, figures/). Stages are cached in out/bench/cache/,
# so a second run only redoes what changed.
# Extra arguments go to `gist bench` (e.g. --seed 7, --set topology.merge_radius_m=0.8).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DGIST_BUILD_TESTS=OFF \
  -DGIST_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/release -j "$(nproc)" --target gist
build/release/bin/gist bench --preset paper-grocery --seed 1 --out out/bench "$@"
echo "report: out/bench/report.html (and report.md); figures: out/bench/results.json; tables: out/bench/tables/"
