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
  libtinyobjloader-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
