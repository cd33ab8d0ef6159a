#!/usr/bin/env bash
# Runs one fuzz target for a bounded time, starting from its committed corpus.
#   tests/fuzz/run.sh FUZZ_BUILD_DIR TARGET SECONDS [SEED]
# SEED (default 1, or SELECTIVE_FUZZ_SEED) fixes libFuzzer's random mutations, so that a failing
# run can be run again the same way (with the same work folder; its inputs are read too).
# FUZZ_BUILD_DIR is build/fuzz for the main build; TARGET is fuzz_scene, fuzz_obj or fuzz_gltf.
# New inputs go to FUZZ_BUILD_DIR/work-TARGET (the committed corpus is only read); a crash, leak, hang
# (10 s) or an allocation over 2 GB stops the run with a non-zero exit and leaves the input in
# FUZZ_BUILD_DIR/artifacts-TARGET/. The README's "Reliability" section has the rest.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$1"
target="$2"
seconds="$3"
seed="${4:-${SELECTIVE_FUZZ_SEED:-1}}"
case "$target" in
  fuzz_scene) corpus="$here/corpus/scene" ;;
  fuzz_obj) corpus="$here/corpus/obj" ;;
  fuzz_gltf) corpus="$here/corpus/gltf" ;;
  *) echo "run.sh: unknown target '$target' (fuzz_scene, fuzz_obj or fuzz_gltf)" >&2; exit 2 ;;
esac
exe="$build/$target"
[ -x "$exe" ] || { echo "run.sh: $exe is not built" >&2; exit 2; }
work="$build/work-$target"
artifacts="$build/artifacts-$target"
mkdir -p "$work" "$artifacts"
echo "run.sh: $target for $seconds s, -seed=$seed"
exec "$exe" -seed="$seed" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
  -print_final_stats=1 -artifact_prefix="$artifacts/" "$work" "$corpus"
