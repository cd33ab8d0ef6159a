#!/usr/bin/env bash
# The README and --help agree: every option an example in README.md (or a docs page) gives to
# `selective COMMAND` is in that command's --help. Lists the ones that are not and exits 1.
#   tests/tools/readme_options.sh SELECTIVE_BINARY
set -euo pipefail
exe="$1"
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
bad=0
checked=0
declare -A help
while IFS= read -r example; do
  read -r -a words <<< "$example"
  cmd="${words[1]}"
  case " render info snapshot saliency compare bench pairs analyze farm " in
    *" $cmd "*) ;;
    *) continue ;;  # prose that starts with the word, not an example
  esac
  if [ -z "${help[$cmd]+x}" ]; then
    help[$cmd]="$("$exe" "$cmd" --help 2>&1)" || { echo "$example: selective $cmd has no --help"; bad=1; continue; }
  fi
  for w in "${words[@]:2}"; do
    case "$w" in
      --*)
        opt="${w%%=*}"
        checked=$((checked + 1))
        grep -qE -- "(^|[[:space:]])${opt}([[:space:]]|$)" <<< "${help[$cmd]}" ||
          { echo "$example: $opt is not an option of selective $cmd"; bad=1; } ;;
    esac
  done
done < <({
  # Inline examples, and the first line of each in a code block.
  grep -ohE '`(\./build/|build/)?selective [a-z]+ [^`]*`' README.md docs/*.md | tr -d '`'
  grep -hE '^[[:space:]]*(\./build/|build/)?selective [a-z]+ ' README.md docs/usage.md docs/scenes.md \
    docs/testing.md docs/benchmarks.md docs/denoise.md docs/attention.md | sed 's/\\$//'
} | sed -E 's#^[[:space:]]*(\./build/|build/)?##' | grep -v '^selective help' | sort -u)
[ "$bad" = 0 ] || { echo "examples that --help does not know, above"; exit 1; }
echo "$checked options in the examples, each in its command's --help"
