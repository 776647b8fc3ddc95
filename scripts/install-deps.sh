#!/usr/bin/env bash
# Installs exactly the Debian 12 packages this project needs. Idempotent: when
# every package is already installed it returns in well under a second without
# touching the network.
#
#   scripts/install-deps.sh          build + test dependencies
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git clang-format
  libeigen3-dev libopencv-dev libopencv-contrib-dev nlohmann-json3-dev
  # gist_core's pose refinement: the SE(2) pose graph (Ceres Solver, as Cartographer uses).
  libceres-dev
  libembree-dev libosmesa6-dev libassimp-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev
  # onnx_models_test writes its tiny ONNX models with these.
  python3-onnx python3-numpy
  # models/: the OpenAI-compatible endpoint client.
  libcurl4-openssl-dev
  # gist serve's browser test (tests/web: Chromium, Node.js).
  chromium nodejs
  # gist sweep's runners and their tests: GNU parallel, a single-node Slurm.
  parallel slurm-wlm munge
)

# One dpkg-query for all packages; anything not "install ok installed" is missing.
installed=$(dpkg-query -W -f='${Package} ${Status}\n' "${packages[@]}" 2>/dev/null |
  awk '$NF == "installed" && $(NF-1) == "ok" {print $1}' || true)
missing=()
for p in "${packages[@]}"; do
  grep -qx "$p" <<<"$installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
