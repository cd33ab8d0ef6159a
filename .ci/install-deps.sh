#!/usr/bin/env bash
# Installs the Debian packages Selective builds against. Idempotent: packages
# already present are left alone, and apt is only asked when one is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libembree-dev libtbb-dev libosmesa6-dev libglm-dev libopenimageio-dev
  # OpenImageIO's CMake config refers to files from these two; without them find_package fails.
  openimageio-tools libopencv-core-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # glTF 2.0 import (tinygltf), and the Khronos sample and malformed files its tests read in
  # place from /usr/share/assimp/models/glTF2.
  libtinygltf-dev assimp-testmodels
  # The fuzz targets (tests/fuzz): clang with libFuzzer and the sanitizer runtimes.
  clang libclang-rt-14-dev
  # The experiment page's test: Debian's chromium, driven from Node by playwright-core. npm is
  # not listed: some machines' nodejs package (NodeSource's) bundles it and conflicts with
  # Debian's npm, which is installed below only when no npm command exists.
  chromium nodejs
  # The fixation metrics' cross-check against their reference Python scripts (where present).
  python3-numpy python3-scipy python3-opencv
  # The check that no function grows past 150 lines (tests/tools/long_functions.sh).
  universal-ctags
  # selective farm's tests on a one-node Slurm cluster on loopback (tests/slurm/cluster.sh):
  # slurmctld, slurmd and the client commands, and munge for their authentication.
  slurm-wlm munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

if ! command -v npm >/dev/null; then
  echo "install-deps: installing npm"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends npm
fi

# playwright-core for the page test, pinned by tests/page/package-lock.json, into
# tests/page/node_modules (not in git) from the npm registry.
page="$(cd "$(dirname "$0")/.." && pwd)/tests/page"
if [ ! -f "$page/node_modules/playwright-core/package.json" ]; then
  echo "install-deps: npm ci in tests/page (playwright-core)"
  (cd "$page" && npm ci --no-audit --no-fund --loglevel=error)
fi
