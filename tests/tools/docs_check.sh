#!/usr/bin/env bash
# The documentation's house rules: the README is a front door (at most 400 lines), no page
# carries issue numbers (history is in git log), every relative link in a page resolves, and no
# source or page cites a design file that is not in the repository. Lists what breaks a rule and
# exits 1 if anything does.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
bad=0
pages=(README.md $(git ls-files '*.md' 2>/dev/null || find . -name '*.md' -not -path './build*'))
mapfile -t pages < <(printf '%s\n' "${pages[@]}" | sed 's|^\./||' | grep -v -e '^build' -e node_modules | sort -u)

lines=$(wc -l < README.md)
[ "$lines" -le 400 ] || { echo "README.md: $lines lines (at most 400: move the detail to docs/)"; bad=1; }

for page in "${pages[@]}"; do
  # "issue 12", "issue #12", "(#12)": what happened when belongs in git log.
  if hits="$(grep -nEi '(issues? #?[0-9]+|\(#[0-9]+\)|^#[0-9]+ |[[:space:]]#[0-9]+\b)' "$page")"; then
    echo "$page: issue numbers:"; echo "$hits" | sed 's/^/  /'; bad=1
  fi
  dir="$(dirname "$page")"
  # Markdown links [text](target) that are not a URL or an anchor in the same page.
  while IFS= read -r target; do
    path="${target%%#*}"
    [ -n "$path" ] || continue
    [ -e "$dir/$path" ] || { echo "$page: link to '$target' does not resolve"; bad=1; }
  done < <(grep -oE '\]\([^)[:space:]]+\)' "$page" | sed -E 's/^\]\(//; s/\)$//' |
           grep -vE '^(https?:|mailto:|#)' || true)
done

# Design files cited by name (an upper-case .md name) must be in the repository.
while IFS=: read -r file line name; do
  [ -n "$(find . -path ./build -prune -o -name "$name" -print -quit)" ] ||
    { echo "$file:$line: cites $name, which is not in the repository"; bad=1; }
done < <(grep -rnoE --include='*.cpp' --include='*.h' --include='*.txt' --include='*.cmake' \
           --include='*.md' --include='*.sh' --include='*.py' '\b[A-Z][A-Z_]+\.md\b' \
           src saliency snapshot tracer scenes tests docs CMakeLists.txt README.md .ci 2>/dev/null |
         grep -v node_modules || true)

[ "$bad" = 0 ] || { echo "documentation rules broken, above"; exit 1; }
echo "README ${lines} lines; ${#pages[@]} pages: no issue numbers, every relative link resolves"
