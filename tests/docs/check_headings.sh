#!/usr/bin/env bash
# ctest Docs.ReadmeHeadingsLiveOn: every ## and ### heading README.md had when its text moved into
# docs/ (the list in tests/docs/readme_headings_at_split.txt, kept in the tree so that a clone
# without history checks the same) is still a heading, of any level, of README.md or of a guide
# in docs/ (docs/*.md). A section may move; it may not vanish. Lines inside fenced blocks are not
# headings. Prints each heading that is gone and exits 1; exits 0 when all live on.
# Usage: tests/docs/check_headings.sh [SOURCE_DIR]   (default: the checkout holding this script)
set -euo pipefail
src=$(readlink -f "${1:-$(dirname "$(readlink -f "$0")")/../..}")
list="$src/tests/docs/readme_headings_at_split.txt"
[[ -f $list ]] || { echo "check_headings: no $list" >&2; exit 2; }

# The text of every heading of the files "$@", one a line, outside fenced blocks.
headings() {
  awk 'FNR == 1 { fence = 0 }
       /^ *(```|~~~)/ { fence = !fence; next }
       !fence && /^#+ / { sub(/^#+ +/, ""); sub(/[ \t#]+$/, ""); print }' "$@"
}

now=$(headings "$src/README.md" "$src"/docs/*.md)
missing=0
total=0
while IFS= read -r heading; do
  [[ -z $heading || $heading == "#"* ]] && continue
  total=$((total + 1))
  if ! grep -Fxq -- "$heading" <<<"$now"; then
    echo "check_headings: the README's section \"$heading\" is no longer a heading of" \
      "README.md or docs/*.md (moved text keeps its heading; $list lists them)" >&2
    missing=$((missing + 1))
  fi
done <"$list"
if ((missing > 0)); then
  echo "check_headings: $missing of $total headings are gone" >&2
  exit 1
fi
echo "check_headings: all $total headings of the README at its split live on"
