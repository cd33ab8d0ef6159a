#!/usr/bin/env bash
# The includes follow the layers: a part includes only itself and the parts below it, so no
# header can pull a higher part into a lower one (the CMake link lines catch a call, not an
# include of an inline header). Lists every include that breaks the rule and exits 1 if any.
#   core  <-  eval, tracer, snapshot, saliency, denoise  <-  selective  <-  app
# snapshot and tracer never include each other; saliency knows nothing of GL or Embree.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
declare -A allowed=(
  [core]="core"
  [eval]="core eval"
  [tracer]="core tracer"
  [snapshot]="core snapshot"
  [saliency]="core saliency"
  [denoise]="core denoise"
  [selective]="core eval tracer snapshot saliency denoise selective"
  [app]="core eval tracer snapshot saliency denoise selective app"
)
# System headers a part may not include: OpenGL is the snapshot's, Embree the tracer's.
declare -A banned=(
  [saliency]="GL/ embree3/"
  [core]="GL/ embree3/"
  [eval]="GL/ embree3/"
  [denoise]="GL/ embree3/"
  [tracer]="GL/"
  [snapshot]="embree3/"
)
bad=0
while IFS= read -r file; do
  case "$file" in
    src/*) part="${file#src/}"; part="${part%%/*}" ;;
    *) part="${file%%/*}" ;;
  esac
  [ -n "${allowed[$part]:-}" ] || { echo "$file: part '$part' is not in the layer table"; bad=1; continue; }
  while IFS=: read -r line inc; do
    inc="${inc#*\"}"; inc="${inc%%\"*}"
    target="${inc%%/*}"
    case " ${allowed[$part]} " in
      *" $target "*) ;;
      *) echo "$file:$line: $part includes \"$inc\" ($target is not below $part)"; bad=1 ;;
    esac
  done < <(grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[a-z_]+/' "$file" || true)
  for b in ${banned[$part]:-}; do
    if hit="$(grep -nE "^[[:space:]]*#[[:space:]]*include[[:space:]]*<$b" "$file")"; then
      echo "$file:${hit%%:*}: $part includes <$b...>"; bad=1
    fi
  done
done < <(find src saliency snapshot tracer -name '*.cpp' -o -name '*.h' | sort)
[ "$bad" = 0 ] || { echo "includes that break the layers, above"; exit 1; }
echo "every include follows the layers"
