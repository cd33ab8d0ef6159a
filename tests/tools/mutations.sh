#!/usr/bin/env bash
# Breaks the product on purpose, one way at a time, and checks that the test written to catch
# that way fails: a test that passes on a broken build proves nothing.
#
#   bash tests/tools/mutations.sh [WORKDIR] [NAME...]
#
# Works in a detached git worktree of HEAD under WORKDIR (default: a new folder in /tmp) with its
# own Release build, so the checkout you work in and its build are never touched (uncommitted
# changes are not in HEAD: commit first). Builds once, runs every listed test unbroken (each must
# pass), then for each mutation (or only the NAMEs given): applies it (a sed that must change
# the file), rebuilds the targets it needs, runs its tests with ctest -R (at least one must
# fail), and puts the file back. Prints one line per mutation, caught or MISSED, and exits 1 if
# any was missed, did not apply, or the unbroken build failed its tests. Takes 20 to 40 minutes
# on two cores (the headline gate's two minutes and the header mutations' rebuilds are most of
# it). docs/testing.md, "Mutations", says what each one shows.
set -euo pipefail

root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
base=${1:-$(mktemp -d /tmp/selective-mutations.XXXXXX)}
shift || true
only=("$@")
work=$base/tree
build=$work/build

# name :: file :: sed script :: build targets :: ctest -R regex
mutations=(
  "top-up-dropped :: src/selective/adaptive.cpp :: s#const float all = a0 + b0 + c0;#const float all = a0 + b0;#; s#if (c0 > 0.f) sum += c0 \* last.pixels\[i\];#(void)c0;# :: app_adaptive_test :: app_adaptive_test\.AdaptiveRender\.TheImageIsOneRenderOfTheFinalCounts"
  "metal-lobe-halved :: tracer/bsdf.h :: s#s->weight = bsdf_eval(m, wo, s->wi) \* (1.f / s->pdf);#s->weight = bsdf_eval(m, wo, s->wi) * ((m.type == MaterialType::Metal ? 0.5f : 1.f) / s->pdf);# :: tracer_bsdf_test :: tracer_bsdf_test\.BsdfSampling\.(AlbedoEqualsTheGgxDirectionalAlbedo|WhiteMetalFurnace)"
  "cosine-twice :: tracer/integrator.h :: s#const float light_pdf = lpdf\[k\] \* dist2 / (cos_l \* larea\[k\]);#const float light_pdf = lpdf[k] * dist2 / (cos_g * larea[k]);# :: tracer_render_test :: tracer_render_test\.AnalyticDirectLight\."
  "nee-weight-low :: tracer/integrator.h :: s#float scale = power_heuristic(light_pdf, f.pdf) / light_pdf;#float scale = 0.9f * power_heuristic(light_pdf, f.pdf) / light_pdf;# :: tracer_render_test :: tracer_render_test\.Estimators\.NeeMisAgreesWithBsdfSamplingOnly"
  "point-light-0.3% :: tracer/lights.cpp :: s#l.emission = v.intensity;#l.emission = v.intensity * 1.003f;# :: tracer_punctual_test :: tracer_punctual_test\.PunctualLights\.TexturedPlaneUnderAPointLight"
  "seed-ignored :: src/eval/fixations.cpp :: s#const std::vector<double> jitter = jitter_for(map.size(), seed);#const std::vector<double> jitter = jitter_for(map.size(), 0 * seed);# :: eval_fixations_test :: eval_fixations_test\.FixationMetrics\.DeterministicForASeed"
  "depth-factor-one :: saliency/features.cpp :: s#const float kk = falloff_k(o.depth_a, o.depth_d);#const float kk = 0.f;# :: saliency_attention_test :: saliency_attention_test\.Attention\.DepthAndHabituationMultiplyTheMap"
  "no-sigint-handler :: src/core/image_io.cpp :: s#for (int sig : {SIGTERM, SIGINT, SIGHUP})#for (int sig : {SIGTERM, SIGHUP})# :: io_image_test selective_image_io :: io_image_test\.ImageIo/TerminationSignal"
  "frame-files-not-in-flight :: src/app/cmd_render.cpp :: s#unfinished.push_back(std::make_unique<InFlightTemporary>(\*file));#(void)file;# :: app_frames_test :: app_frames_test\.Frames\.ForceInterruptedAnywhereNeverLeavesAMixedFrame"
  "bench-ratio-inverted :: src/eval/bench_report.cpp :: s#return u \&\& u->e.weighted > 0 ? r.e.weighted / u->e.weighted#return u \&\& u->e.weighted > 0 ? u->e.weighted / r.e.weighted# :: app_cli_test :: app_cli_test\.Cli\.BenchComparesEveryStrategyAndCachesTheReference"
  "model-without-centre-prior :: saliency/attention_model.cpp :: s#const float wc = o.weights\[size_t(Channel::kCentre)\];#const float wc = 0.f;# :: app_headline_test :: app_headline_test\.Headline\."
  "allocation-inverted :: src/selective/allocation.cpp :: s#s.pixels\[i\] = v > 0.f ? std::min(v, 1.f) : 0.f;  // NaN -> 0#s.pixels[i] = v > 0.f ? 1.f - std::min(v, 1.f) : 1.f;#; s#const float w = weights.pixels\[i\], v = variance.pixels\[i\];#const float w = 1.f - weights.pixels[i], v = variance.pixels[i];# :: app_headline_test :: app_headline_test\.Scenes/EqualWork\."
  "resume-trusts-an-exr :: src/app/common.cpp :: s#return fs::exists(p.stats_json, ec) \&\& fs::exists(p.exr, ec) \&\&#return fs::exists(p.exr, ec) || #; s#^         fs::exists(p.spp_png, ec);#         fs::exists(p.spp_png, ec) || fs::exists(p.stats_json, ec);# :: app_cli_test :: app_cli_test\.Cli\.RenderResumesAfterAKill"
  "page-frame-twice :: src/app/experiment_page.h :: s#for (const f of files) {#for (const f of files.flatMap((x, k) => k === 1 ? [x, x] : [x])) {# :: selective :: experiment_page_test\."
  "page-still-halved :: src/app/experiment_page.h :: s#await sleep(SHOW_MS);#await sleep(SHOW_MS / 2);# :: selective :: experiment_page_test\."
)

field() { awk -F ' :: ' -v k="$2" '{ print $k }' <<<"$1"; }
# Sets run, failed and skipped from a ctest log: its "N% tests passed, F tests failed out of M"
# line (none when nothing matched -R: run=0) and its "(Skipped)" lines.
summary() {
  run=0 failed=0
  if [[ $(grep -E 'tests? failed out of' "$1" | tail -1) =~ ([0-9]+)\ tests?\ failed\ out\ of\ ([0-9]+) ]]; then
    failed=${BASH_REMATCH[1]} run=${BASH_REMATCH[2]}
  fi
  skipped=$(grep -c '(Skipped)$' "$1" || true)
}
wanted() {
  [ ${#only[@]} -eq 0 ] && return 0
  local n
  for n in "${only[@]}"; do [ "$n" = "$1" ] && return 0; done
  return 1
}

cleanup() { git -C "$root" worktree remove --force "$work" >/dev/null 2>&1 || true; }
trap cleanup EXIT
git -C "$root" worktree add --detach "$work" HEAD >/dev/null
# The experiment page's browser test needs playwright-core; borrow the checkout's.
[ -d "$root/tests/page/node_modules" ] && ln -s "$root/tests/page/node_modules" "$work/tests/page/node_modules"
# The data the headline gate reads in place (SELECTIVE_SOURCE_DIR/../shared), where it is.
[ -d "$root/../shared" ] && [ ! -e "$base/shared" ] && ln -s "$(cd "$root/../shared" && pwd)" "$base/shared"
echo "mutations: worktree $work at $(git -C "$work" rev-parse --short HEAD), build $build"
echo "mutations: building HEAD (several minutes; log $base/build.log), then ${#mutations[@]} mutations"
cmake -S "$work" -B "$build" -DCMAKE_BUILD_TYPE=Release >"$base/cmake.log"
cmake --build "$build" -j2 >"$base/build.log" 2>&1 || { echo "mutations: the unbroken build failed ($base/build.log)"; exit 1; }

regexes=()
for m in "${mutations[@]}"; do wanted "$(field "$m" 1)" && regexes+=("$(field "$m" 5)"); done
all=$(IFS='|'; echo "${regexes[*]}")
ctest --test-dir "$build" -j2 -R "$all" --output-on-failure >"$base/unbroken.log" 2>&1 || true
summary "$base/unbroken.log"
if [ "$run" -eq 0 ] || [ "$failed" -ne 0 ] || [ "$skipped" -ne 0 ]; then
  echo "mutations: unbroken, $run tests ran, $failed failed, $skipped skipped: each must run and pass ($base/unbroken.log)"
  exit 1
fi
echo "mutations: unbroken, the $run tests pass"

missed=0
for m in "${mutations[@]}"; do
  name=$(field "$m" 1) file=$(field "$m" 2) script=$(field "$m" 3) targets=$(field "$m" 4) re=$(field "$m" 5)
  wanted "$name" || continue
  sed -i "$script" "$work/$file"
  if git -C "$work" diff --quiet -- "$file"; then
    echo "DID NOT APPLY  $name ($file: the line it changes has moved or changed)"
    missed=1
    continue
  fi
  log=$base/$name.log
  # shellcheck disable=SC2086  # targets is a list
  if ! cmake --build "$build" -j2 --target $targets >"$log" 2>&1; then
    echo "caught         $name (it no longer builds: $log)"
  else
    ctest --test-dir "$build" -j2 -R "$re" --output-on-failure >>"$log" 2>&1 || true
    summary "$log"
    if [ "$run" -eq 0 ] || [ "$skipped" -ne 0 ]; then
      echo "NOT RUN        $name: $run tests of $re ran, $skipped skipped ($log)"
      missed=1
    elif [ "$failed" -eq 0 ]; then
      echo "MISSED         $name: the $run tests of $re passed on the broken build ($log)"
      missed=1
    else
      echo "caught         $name: $failed of $run tests fail ($log)"
    fi
  fi
  git -C "$work" checkout -q -- "$file"
done
exit $missed
