#!/usr/bin/env bash
# Test of check_layering.sh: builds small trees (core/, core/sub/, app/, and decoys in tests/,
# build/ and a dot-directory) under a mktemp -d folder, runs the checker on them and asserts its
# exit status and messages. Prints each failed assertion; exit 0 when all pass, 1 otherwise.
# Usage: check_layering_test.sh <path-to-check_layering.sh>
set -euo pipefail

if (($# != 1)) || [[ ! -f $1 ]]; then
  echo "usage: check_layering_test.sh <path-to-check_layering.sh>" >&2
  exit 2
fi
checker=$1
tmp=$(mktemp -d)
trap 'rm -rf -- "$tmp"' EXIT

failures=0
out=
rc=0
case_name=

fail() {
  echo "FAIL [$case_name]: $*"
  failures=$((failures + 1))
}

# run_checker ARGS...: runs the checker, leaving its combined output in out and status in rc.
run_checker() {
  rc=0
  out=$(bash "$checker" "$@" 2>&1) || rc=$?
}
expect_rc() {
  ((rc == $1)) || fail "expected exit $1, got $rc; output:"$'\n'"$out"
}
expect_out() {
  [[ $out == *"$1"* ]] || fail "output lacks '$1'; output:"$'\n'"$out"
}
expect_no_out() {
  [[ $out != *"$1"* ]] || fail "output has '$1' but should not; output:"$'\n'"$out"
}

# put FILE LINE...: writes the lines to FILE (relative to the current case's tree).
put() {
  local file=$1
  shift
  mkdir -p "$(dirname "$tree/$file")"
  printf '%s\n' "$@" >"$tree/$file"
}

# rules LINE...: writes docs/ARCHITECTURE.md with prose, the given lines as its layers block,
# and a second layers block afterwards that would allow everything (it must be ignored).
rules() {
  put docs/ARCHITECTURE.md "# Architecture" "" "Some prose." "" '```text' "not rules" '```' "" \
    '```layers' "$@" '```' "" '```layers' '* : -' '```'
}

# new_tree NAME: a fresh clean tree; core/sub/* comes before core/* (first rule wins).
new_tree() {
  case_name=$1
  tree=$tmp/$1
  mkdir -p "$tree"
  rules "# comment line" "" "core/sub/* : core/" "core/* : -" "app/* lib/*.h : core/**"
  put core/a.h "#pragma once" '#include "core/b.h"' "#include <vector>" '#include "b.h"'
  put core/b.h "#pragma once" "" "int b();"
  put core/b.cc '#include "core/b.h"' "int b() { return 1; }"
  put core/sub/x.h "#pragma once" '#include "core/a.h"' '#include "core/sub/y.h"'
  put core/sub/y.h "#pragma once"
  put app/main.cc '#include "app/util.h"' '#  include "core/a.h"' '#include "../core/b.h"' \
    '#include "core/sub/x.h"' '#include <app/nothing.h>' '// #include "app/../../x.h"'
  put app/util.h "#pragma once"
  # Decoys the checker must not scan (they match no rule and include across layers).
  put tests/t.cc '#include "app/util.h"'
  put build/gen/g.pb.h '#include "app/util.h"'
  put .hidden/h.h '#include "app/util.h"'
  put app/.cache/c.h '#include "lib/z.h"'
}

# (a) the clean tree passes, with its summary.
new_tree clean
run_checker "$tree"
expect_rc 0
expect_out "layering: 7 files, 9 includes checked, clean"

# (a') the rules file may be given explicitly.
new_tree explicit_rules
mv "$tree/docs/ARCHITECTURE.md" "$tmp/explicit_rules.md"
run_checker "$tree" "$tmp/explicit_rules.md"
expect_rc 0
expect_out ", clean"

# (b) a planted include across the rule fails, naming file:line and the include.
new_tree planted
put core/b.h "#pragma once" "" '#include "app/util.h"'
run_checker "$tree"
expect_rc 1
expect_out 'core/b.h:3: includes "app/util.h", but core/* may include only its own folder'
expect_out "1 violation(s)"
expect_no_out "core/a.h:"

# (c) core/ allows core/a.h but not core/sub/x.h; core/** allows both.
new_tree one_level
rules "core/sub/* : core/" "core/* : -" "app/* lib/*.h : core/"
run_checker "$tree"
expect_rc 1
expect_out 'app/main.cc:4: includes "core/sub/x.h", but app/* lib/*.h may include only core/'
expect_no_out "app/main.cc:2:"
expect_no_out "app/main.cc:3:"
expect_out "1 violation(s)"
rules "core/sub/* : core/" "core/* : -" "app/* lib/*.h : core/**"
run_checker "$tree"
expect_rc 0

# (c') the own folder's subfolders are not allowed: core/a.h including core/sub/y.h.
new_tree own_subfolder
put core/a.h "#pragma once" '#include "core/sub/y.h"'
run_checker "$tree"
expect_rc 1
expect_out 'core/a.h:2: includes "core/sub/y.h"'

# (d) a file matching no rule fails with the message; a second glob of a rule line counts.
new_tree unruled
put lib/z.h "#pragma once" '#include "core/a.h"'
put lib/z.cc '#include "lib/z.h"'
run_checker "$tree"
expect_rc 1
expect_out "lib/z.cc: no layering rule matches; add one to docs/ARCHITECTURE.md's layers block"
expect_no_out "lib/z.h:"
expect_out "1 violation(s)"

# (e) no layers block, an unclosed block or a malformed rule line: exit 2, naming the line.
new_tree no_block
put docs/ARCHITECTURE.md "# Architecture" '```text' "core/* : -" '```'
run_checker "$tree"
expect_rc 2
expect_out "no \`\`\`layers block"
new_tree unclosed
put docs/ARCHITECTURE.md "# Architecture" '```layers' "core/* : -"
run_checker "$tree"
expect_rc 2
expect_out "ARCHITECTURE.md:2: the \`\`\`layers block is never closed"
new_tree malformed
rules "core/sub/* : core/" "core/*: -" "app/* : core/**"
run_checker "$tree"
expect_rc 2
expect_out "ARCHITECTURE.md:11: malformed layering rule"
expect_out "core/*: -"
rules "core/* : core"
run_checker "$tree"
expect_rc 2
expect_out "allowed entry 'core' is not dir/"
run_checker
expect_rc 2
expect_out "usage:"
run_checker "$tmp/no_such_dir"
expect_rc 2

# (f) first matching rule wins: with the general core/* line first, core/sub/x.h gets '-'.
new_tree first_wins
rules "core/* : -" "core/sub/* : core/" "app/* lib/*.h : core/**"
run_checker "$tree"
expect_rc 1
expect_out 'core/sub/x.h:2: includes "core/a.h", but core/* may include only its own folder'
expect_out "1 violation(s)"

if ((failures > 0)); then
  echo "check_layering_test: $failures assertion(s) failed"
  exit 1
fi
echo "check_layering_test: all assertions passed"
