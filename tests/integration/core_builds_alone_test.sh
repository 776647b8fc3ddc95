#!/usr/bin/env bash
# gist_core builds as a project of its own (only Eigen, OpenCV, nlohmann-json
# are found), and a core source that includes simulator code does not compile.
set -euo pipefail
src=$1
build=$2
rm -rf "$build"
# Without optimisation or debug info, and as a unity build (the sources in
# batches of 21, one compiler run per batch: a third of the time): what is
# proved (every core source compiles against only the three packages;
# gist_core/CMakeLists.txt works alone) depends on neither, and the main build
# compiles each source on its own at -O3 with -Werror, which proves each
# includes what it uses.
cmake -S "$src/gist_core" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG=-O0 \
  -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=21 >/dev/null
cmake --build "$build" -j "$(nproc)" >/dev/null
echo "core builds alone: ok"

# Its include root holds no simulator, metrics or harness headers...
probe=$build/probe.cc
for header in gist/generators/store_spec.h gist/scenes/scene.h gist/harness/cli_context.h; do
  printf '#include "%s"\nint main() { return 0; }\n' "$header" > "$probe"
  if c++ -std=c++23 -fsyntax-only -I"$src/gist_core/include" -I/usr/include/eigen3 \
       $(pkg-config --cflags opencv4) "$probe" 2>/dev/null; then
    echo "FAIL: core's include root reaches $header"
    exit 1
  fi
done
echo "simulator headers unreachable from core: ok"

# ...and no core file names one.
if grep -rnE '#include *[<"](gist/(generators|scenes|metrics|harness|reports)|generators/|metrics/|harness/|scenes/)' \
     "$src/gist_core"; then
  echo "FAIL: gist_core includes simulator, metrics or harness code"
  exit 1
fi
