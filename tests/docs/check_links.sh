#!/usr/bin/env bash
# ctest Docs.RelativeLinksResolve: every relative link of README.md and docs/*.md, [text](path)
# or [text](path#anchor) and images alike, names a file or folder that exists, taken from the
# linking file's folder; an #anchor must be the GitHub anchor of a heading of the .md it names
# (lower case, punctuation dropped, spaces as hyphens). Links inside fenced blocks and inline
# code are not links; http(s) and mailto links are not checked. Prints each broken link with its
# file and line and exits 1.
# Usage: tests/docs/check_links.sh [SOURCE_DIR]   (default: the checkout holding this script)
set -euo pipefail
src=$(readlink -f "${1:-$(dirname "$(readlink -f "$0")")/../..}")

# The GitHub anchors of the headings of markdown file $1, one a line.
anchors() {
  awk '/^ *(```|~~~)/ { fence = !fence; next }
       !fence && /^#+ / {
         sub(/^#+ +/, ""); sub(/[ \t#]+$/, ""); s = tolower($0)
         gsub(/[^a-z0-9 _-]/, "", s); gsub(/ /, "-", s); print s
       }' "$1"
}

# "LINE TARGET" for every link of markdown file $1 outside fenced blocks and inline code.
links() {
  awk '/^ *(```|~~~)/ { fence = !fence; next }
       fence { next }
       {
         line = $0
         gsub(/`[^`]*`/, "", line)
         while (match(line, /\]\([^) ]+\)/)) {
           print FNR " " substr(line, RSTART + 2, RLENGTH - 3)
           line = substr(line, RSTART + RLENGTH)
         }
       }' "$1"
}

broken=0
count=0
for file in "$src/README.md" "$src"/docs/*.md; do
  dir=$(dirname "$file")
  while read -r line target; do
    case $target in http://* | https://* | mailto:*) continue ;; esac
    count=$((count + 1))
    path=${target%%#*}
    anchor=""
    [[ $target == *"#"* ]] && anchor=${target#*#}
    if [[ -z $path ]]; then resolved=$file; else resolved=$dir/$path; fi
    if [[ ! -e $resolved ]]; then
      echo "${file#"$src"/}:$line: link to $target: no such file or folder" >&2
      broken=$((broken + 1))
    elif [[ -n $anchor ]] && ! anchors "$resolved" | grep -Fxq -- "$anchor"; then
      echo "${file#"$src"/}:$line: link to $target: ${resolved#"$src"/} has no heading" \
        "with the anchor #$anchor" >&2
      broken=$((broken + 1))
    fi
  done < <(links "$file")
done
if ((broken > 0)); then
  echo "check_links: $broken of $count relative links are broken" >&2
  exit 1
fi
echo "check_links: all $count relative links resolve"
