#!/usr/bin/env bash
# Start-up time of the selective binary: starts each command N times (default 20) and prints the
# median and the range of the wall time, the median CPU time (user + system), the largest peak RSS, and how many shared libraries the
# binary loads. Public tools only (bash's EPOCHREALTIME, /usr/bin/time, ldd). Run on an idle machine, from
# the repository root:
#   bash tests/bench/startup_bench.sh [BINARY] [N]        (BINARY defaults to build/selective)
#   bash tests/bench/startup_bench.sh --deps [BINARY] [N]
# --deps instead times an empty C program (int main(){return 0;}) linked to none of the
# binary's direct dependencies, to each of them alone, then to all of them: what each one costs at start-up
# whatever the program does (needs cc).
# Not run by ctest: the numbers go to docs/benchmarks.md ("Start-up"), never into a test.
set -euo pipefail
deps=0
if [ "${1:-}" = --deps ]; then deps=1; shift; fi
bin="${1:-build/selective}"
runs="${2:-20}"
[ -x "$bin" ] || { echo "startup_bench: $bin is not an executable (build first)" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "startup_bench: needs /usr/bin/time (Debian package time)" >&2; exit 1; }

# One command, `runs` times: median and range of the wall time (ms, from bash's EPOCHREALTIME, in
# microseconds, around each start: no process of its own), largest "Maximum resident set size" /usr/bin/time reports (MB).
measure() {
  local label="$1"; shift
  local times=() cpus=() rss_max=0 i start end rss user sys
  local tmp
  tmp="$(mktemp)"
  "$@" > /dev/null 2>&1 || { echo "startup_bench: '$*' failed" >&2; rm -f "$tmp"; exit 1; }  # warm cache
  for ((i = 0; i < runs; i++)); do
    start=${EPOCHREALTIME/./}
    "$@" > /dev/null 2>&1
    end=${EPOCHREALTIME/./}
    times+=($(( end - start )))
    /usr/bin/time -f '%M %U %S' -o "$tmp" "$@" > /dev/null 2>&1
    read -r rss user sys < <(tail -n 1 "$tmp")
    cpus+=($(( 10#${user/./} * 10 + 10#${sys/./} * 10 )))  # ms (time prints seconds to 2 decimals)
    (( rss > rss_max )) && rss_max=$rss
  done
  rm -f "$tmp"
  local sorted cpu_sorted
  sorted=($(printf '%s\n' "${times[@]}" | sort -n))
  cpu_sorted=($(printf '%s\n' "${cpus[@]}" | sort -n))
  local n=${#sorted[@]}
  local median
  if (( n % 2 )); then median=${sorted[n / 2]}; else median=$(( (sorted[n / 2 - 1] + sorted[n / 2]) / 2 )); fi
  printf '%-36s wall median %4d.%01d ms (range %d.%01d to %d.%01d)  CPU median %d ms  max RSS %d MB  (%d starts)\n' \
    "$label" $((median / 1000)) $((median % 1000 / 100)) \
    $((sorted[0] / 1000)) $((sorted[0] % 1000 / 100)) \
    $((sorted[n - 1] / 1000)) $((sorted[n - 1] % 1000 / 100)) "${cpu_sorted[n / 2]}" \
    $((rss_max / 1024)) "$runs"
}

if (( deps )); then
  dir="$(mktemp -d)"
  trap 'rm -rf "$dir"' EXIT
  echo 'int main(void) { return 0; }' > "$dir/empty.c"
  cc -O2 "$dir/empty.c" -o "$dir/none"
  measure "no library" "$dir/none"
  all=()
  for lib in $(readelf -d "$bin" | sed -n 's/.*Shared library: \[\(.*\)\]/\1/p'); do
    case "$lib" in libc.so.*|libm.so.*|libgcc_s.so.*) continue ;; esac
    all+=("-l:$lib")
    cc -O2 "$dir/empty.c" -o "$dir/one" -Wl,--no-as-needed "-l:$lib"
    measure "$lib ($(ldd "$dir/one" | wc -l) libraries)" "$dir/one"
  done
  cc -O2 "$dir/empty.c" -o "$dir/all" -Wl,--no-as-needed "${all[@]}"
  measure "all of them ($(ldd "$dir/all" | wc -l) libraries)" "$dir/all"
  exit 0
fi

echo "binary: $bin ($(ldd "$bin" | wc -l) shared libraries at start-up per ldd;" \
     "$(readelf -d "$bin" | grep -c NEEDED) direct)"
measure "selective --version" "$bin" --version
measure "selective info scenes/cornell.json" "$bin" info scenes/cornell.json
