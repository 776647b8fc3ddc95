#!/usr/bin/env bash
# The whole test suite, from a fresh clone on Debian 12 (as root, or with sudo):
#   1. installs the Debian packages it needs (idempotent, fast when present),
#   2. builds everything with warnings as errors and runs every test (ctest),
#   3. builds the unit tests under AddressSanitizer + UndefinedBehaviorSanitizer and runs them,
#   4. checks formatting (clang-format) of every C++ file.
# Build folders: build/ci and build/asan (reused between runs).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
jobs=$(nproc)
# Each phase's wall time, printed as the next begins (bash's SECONDS).
phase_start=$SECONDS
phase() {
  echo "   (took $((SECONDS - phase_start)) s)"
  phase_start=$SECONDS
  echo "== $1"
}
echo "== install"

bash scripts/install-deps.sh
bash scripts/install-node-deps.sh

phase "release build (warnings as errors)"
# One ctest test per GoogleTest suite (cmake/GistTestSuites.cmake): each suite
# runs in one process, as `./binary` runs them all, so process start-up and
# the shared fixtures (tests/common/cached_store.h) are paid per suite.
# Precompiled third-party headers per target (cmake/GistCompileOptions.cmake).
# Test binaries as unity builds (cmake/GistCompileOptions.cmake); the
# libraries and `gist` one source at a time.
cmake -S . -B build/ci -G Ninja -DCMAKE_BUILD_TYPE=Release -DGIST_WERROR=ON -DGIST_TEST_PER_SUITE=ON \
  -DGIST_PRECOMPILE_HEADERS=ON -DGIST_UNITY_TESTS=ON >/dev/null
cmake --build build/ci -j "$jobs"
phase "tests"
(cd build/ci && ctest -j "$jobs" --output-on-failure --timeout 900)

phase "unit tests under ASan + UBSan"
# -O1 with line tables only: all the sanitizers need for their reports, and a
# faster build than -O2 with full debug info; every target a unity build.
cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" \
  -DGIST_WERROR=ON \
  -DGIST_SANITIZE=address,undefined -DGIST_BUILD_BENCHMARKS=OFF \
  -DGIST_TEST_PER_SUITE=ON -DGIST_GTEST_EXCLUDE='*FramesPerSecond*' -DGIST_PRECOMPILE_HEADERS=ON \
  -DGIST_UNITY_BUILD=ON >/dev/null
# Only the unit test binaries (and what they link): the `gist` binary and the
# integration tests are the Release step's.
cmake --build build/asan -j "$jobs" --target gist_unit_tests
(cd build/asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  LSAN_OPTIONS=suppressions=$root/tests/lsan.supp \
  ctest -j "$jobs" -L unit --output-on-failure --timeout 900)

phase "formatting"
bash "$root/scripts/format.sh" --check
phase "all checks passed in $SECONDS s"
