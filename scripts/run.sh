#!/usr/bin/env bash
# The main job, from a fresh clone on Debian 12 (as root, or with sudo): installs
# what it needs, builds `gist`, and generates the default store (paper-grocery,
# seed 1) with its figures and scenario table into out/paper-grocery/.
# Extra arguments go to `gist generate` (e.g. --seed 7 --out out/s7).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DGIST_BUILD_TESTS=OFF \
  -DGIST_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/release -j "$(nproc)" --target gist
build/release/bin/gist generate --preset paper-grocery --seed 1 --out out/paper-grocery "$@"
echo "scenario table: out/paper-grocery/scenarios.csv; figure: out/paper-grocery/store.png"
column -s, -t < out/paper-grocery/scenarios.csv
