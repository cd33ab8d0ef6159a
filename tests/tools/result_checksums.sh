#!/usr/bin/env bash
# Checksums of what the program computes, for a change that must not change results (a
# refactor): run it before and after, on the same machine, and compare the two files.
#   tests/tools/result_checksums.sh BUILD_DIR OUT_FILE
#   diff before.txt after.txt    # no output: pixel-identical images and maps
# Covers render of cornell, frame 24 of test_room and courtyard, each selective (the default
# pipeline: map, adaptive samples, denoiser) and uniform, and the attention map of a scene and
# of a picture. The SHA-1 of each image's pixels (iinfo --hash, OpenImageIO's; the files' headers
# hold dates) and of nothing else: the stats files hold timings. Checksums are of this machine's
# build (-march=native changes the rounding elsewhere).
set -euo pipefail
build="$1"
out="$2"
root="$(cd "$(dirname "$0")/../.." && pwd)"
exe="$build/selective"
[ -x "$exe" ] || { echo "result_checksums.sh: $exe is not built" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
run() { "$exe" "$@" > /dev/null 2>&1 || { echo "result_checksums.sh: failed: $*" >&2; exit 1; }; }
size=(--width 160 --height 120)
run render "$root/scenes/cornell.json" "${size[@]}" --out "$work/cornell.exr"
run render "$root/scenes/cornell.json" "${size[@]}" --mode uniform --spp 8 --out "$work/cornell_u.exr"
run render "$root/scenes/test_room.json" "${size[@]}" --frames 24 --out "$work/room"
run render "$root/scenes/test_room.json" "${size[@]}" --frames 24 --mode uniform --spp 8 \
  --out "$work/room_u"
run render "$root/scenes/courtyard.glb" "${size[@]}" --frames 0 --out "$work/court"
run render "$root/scenes/courtyard.glb" "${size[@]}" --frames 0 --mode uniform --spp 8 \
  --out "$work/court_u"
run saliency "$root/scenes/test_room.json" "${size[@]}" --frames 24 --out "$work/sal_scene"
run saliency --image "$work/cornell_u.png" --out "$work/sal_image"
(cd "$work" && find . -type f \( -name '*.exr' -o -name '*.png' \) | LC_ALL=C sort |
  while read -r f; do echo "$f $(iinfo --hash "$f" | sed -n 's/.*SHA-1: //p')"; done) > "$out"
echo "result_checksums.sh: $(wc -l < "$out") files -> $out"
