#!/usr/bin/env bash
# Functions in the product's code (src/, saliency/, snapshot/, tracer/) longer than a limit:
# lists them and exits 1 if there is any, 77 (skipped) without Universal Ctags.
#   tests/tools/long_functions.sh [LIMIT]     (default 150 lines)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
limit="${1:-150}"
command -v ctags > /dev/null && ctags --version 2>/dev/null | grep -q "Universal Ctags" ||
  { echo "skipped: needs Universal Ctags (Debian universal-ctags)"; exit 77; }
cd "$root"
long="$(ctags -R --languages=C++ --kinds-C++=f --fields=+ne -o - src saliency snapshot tracer |
  awk -F'\t' -v limit="$limit" '{
    s = ""; e = ""
    for (i = 4; i <= NF; i++) { if ($i ~ /^line:/) s = substr($i, 6); if ($i ~ /^end:/) e = substr($i, 5) }
    if (s != "" && e != "" && e - s + 1 > limit) printf "%s:%s %s: %d lines\n", $2, s, $1, e - s + 1
  }')"
if [ -n "$long" ]; then
  echo "functions longer than $limit lines (split them by stage):"
  echo "$long"
  exit 1
fi
echo "no function longer than $limit lines"
