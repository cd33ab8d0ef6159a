#!/usr/bin/env bash
# The longer stress run (README, "Reliability"): what ctest runs briefly, for longer.
#   bash tests/stress/run.sh [BUILD_DIR] [MINUTES]
# BUILD_DIR defaults to build (configured with the tests and SELECTIVE_FUZZ on, and built);
# MINUTES (default 5) is each fuzz target's time (0 skips the fuzzing). It then kills an animation render 50 times at
# random moments, resuming each time, fails each write of a frame in turn as a full disk would,
# and runs the numerical stress tests and the malformed corpus. Exits non-zero at the first failure; a fuzzer's crashing input is left in
# BUILD_DIR/fuzz/artifacts-<target>/.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
minutes="${2:-5}"
seconds=$((minutes * 60))
step() { printf '\n== %s\n' "$*"; }

for target in fuzz_scene fuzz_obj; do
  [ "$seconds" -gt 0 ] || break
  step "$target for $minutes min"
  log="$build/fuzz/stress-$target.log"
  if ! bash "$root/tests/fuzz/run.sh" "$build/fuzz" "$target" "$seconds" > "$log" 2>&1; then
    tail -n 40 "$log"
    echo "stress: $target failed (log: $log)" >&2
    exit 1
  fi
  grep -E "^(Done|stat::number_of_executed_units|stat::peak_rss_mb)" "$log" || true
done

step "kill -9 at 50 random moments of an animation render, resumed each time"
SELECTIVE_STRESS_KILLS=50 "$build/tests/app_cli_test" --gtest_filter='Cli.RenderSurvivesKillsAtRandomMoments'

step "SIGTERM and SIGKILL at 50 random moments of --force over frames of another seed"
SELECTIVE_STRESS_KILLS=50 "$build/tests/app_frames_test" \
  --gtest_filter='Frames.ForceInterruptedAnywhereNeverLeavesAMixedFrame'

step "disk full at each write of a frame (every write, flush, sync and close), and temporaries"
if [ -x "$build/tests/fault_disk_full_test" ]; then
  "$build/tests/fault_disk_full_test"
else
  echo "skipped: fault_disk_full_test is built only on Linux with GCC"
fi
"$build/tests/fault_temporaries_test"

step "numerical stress: tracer, snapshot, saliency"
"$build/tests/tracer_stress_test"
"$build/tests/cross_stress_test"
"$build/tests/saliency_stress_test"

step "malformed scenes and OBJ files"
"$build/tests/core_scene_load_test" --gtest_filter='SceneLoad.Malformed*:SceneLoad.TriangleLimit*'
"$build/tests/app_cli_test" --gtest_filter='Cli.MalformedScenesReportTheirPath:Cli.ExistingOutputsAreKeptWithoutForce'

step "stress: all passed"
