#!/usr/bin/env bash
# Makes docs/images/cornell_strip.png, the README's picture: the default render of the Cornell
# box at 240x240, its attention map, and where its samples went (white: 16 per pixel).
#   docs/images/make_strip.sh BUILD_DIR
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
exe="$1/selective"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$exe" render "$root/scenes/cornell.json" --width 240 --height 240 --out "$work/cornell.exr" --quiet
"$exe" saliency "$root/scenes/cornell.json" --width 240 --height 240 --out "$work/sal" --quiet
oiiotool "$work/cornell.png" --ch R,G,B "$work/sal/cornell.0000.saliency.png" --ch 0,0,0 \
  "$work/cornell.spp.png" --ch 0,0,0 --mosaic:pad=4 3x1 -o "$root/docs/images/cornell_strip.png"
