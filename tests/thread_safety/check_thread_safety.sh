#!/usr/bin/env bash
# Thread-safety check: runs clang's -Wthread-safety analysis (as errors, syntax only) over every
# .cc under actors/ common/ learner/ modelserver/ replay/ monitor/ of <repo-root> that includes
# common/thread_annotations.h, directly or through the project headers it includes, with the
# -I/-isystem/-iquote/-D/-U flags <build-dir>/compile_commands.json gives that file (the rest of
# the GCC build's flags, sanitizers and precompiled headers among them, are left out). Files run
# two at a time.
# A file the build does not compile (not in compile_commands.json) is skipped, saying so.
# Exit 0 clean, 1 on a thread-safety error or a file clang cannot compile (the diagnostics are
# printed), 2 on usage error or a missing compile_commands.json, 77 when clang++ is missing.
#
# Usage: check_thread_safety.sh <repo-root> <build-dir>
#        check_thread_safety.sh --expect-violation <file.cc> <repo-root>
#   The second form compiles <file.cc> alone with -I<repo-root> and exits 0 only if clang reports
#   a thread-safety error in it (tests/thread_safety/violation.cc: proof that the check can fail).
# CLANGXX names the compiler (default clang++).
set -euo pipefail
export LC_ALL=C

usage() {
  echo "usage: check_thread_safety.sh <repo-root> <build-dir>" >&2
  echo "       check_thread_safety.sh --expect-violation <file.cc> <repo-root>" >&2
  exit 2
}
die() {
  echo "check_thread_safety.sh: $*" >&2
  exit 2
}
require_clang() {
  if ! command -v "$clangxx" >/dev/null 2>&1; then
    echo "check_thread_safety.sh: $clangxx not found; the thread-safety check is skipped" >&2
    exit 77
  fi
}

clangxx=${CLANGXX:-clang++}
analysis_flags=(-std=c++17 -fsyntax-only -Wthread-safety -Werror=thread-safety)
# How clang tags a diagnostic that -Werror=thread-safety turned into an error.
marker='[-Werror,-Wthread-safety'

# ---- --expect-violation <file.cc> <repo-root> ------------------------------------------------
if (($# >= 1)) && [[ $1 == --expect-violation ]]; then
  (($# == 3)) || usage
  file=$2
  root=${3%/}
  [[ -n $root ]] || root=/
  [[ -f $file ]] || die "$file: no such file"
  [[ -d $root ]] || die "$3: not a directory"
  require_clang
  if out=$("$clangxx" "${analysis_flags[@]}" "-I$root" "$file" 2>&1); then
    echo "check_thread_safety.sh: expected a thread-safety error in $file; clang found none" >&2
    exit 1
  fi
  if grep -qF -- "$marker" <<<"$out"; then
    echo "check_thread_safety.sh: $file: the thread-safety error was reported, as expected"
    exit 0
  fi
  printf '%s\n' "$out" >&2
  echo "check_thread_safety.sh: $file failed to compile without a thread-safety error" >&2
  exit 1
fi

# ---- <repo-root> <build-dir> -----------------------------------------------------------------
(($# == 2)) || usage
root=${1%/}
build=${2%/}
[[ -n $root ]] || root=/
[[ -d $root ]] || die "$1: not a directory"
db=$build/compile_commands.json
[[ -f $db ]] || die "$db: not found (configure with -DCMAKE_EXPORT_COMPILE_COMMANDS=ON)"
command -v python3 >/dev/null 2>&1 || die "python3 is needed to read $db"
require_clang

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Writes $tmp/files (one "<n> <path relative to the root>" line per file to check) and, per
# file, $tmp/<n>.rsp, the clang response file that checks it.
python3 - "$root" "$db" "$tmp" "${analysis_flags[@]}" <<'PY'
import json
import os
import re
import shlex
import sys

root, db, tmp = (os.path.realpath(p) for p in sys.argv[1:4])
analysis_flags = sys.argv[4:]
dirs = ["actors", "common", "learner", "modelserver", "replay", "monitor"]
target = "common/thread_annotations.h"
include = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.M)


def includes(path):
    """The existing project files `path` (relative to the root) includes with "...", as paths
    relative to the root (the build's -I<root>, else the including file's folder)."""
    try:
        with open(os.path.join(root, path), errors="replace") as f:
            text = f.read()
    except OSError:
        return []
    found = []
    for name in include.findall(text):
        for candidate in (name, os.path.join(os.path.dirname(path), name)):
            candidate = os.path.normpath(candidate)
            if os.path.isfile(os.path.join(root, candidate)):
                found.append(candidate)
                break
    return found


reaches_memo = {}


def reaches(path, seen=frozenset()):
    """Whether `path` includes the target, directly or through project headers."""
    if path == target:
        return True
    if path in reaches_memo:
        return reaches_memo[path]
    if path in seen:
        return False
    result = any(reaches(i, seen | {path}) for i in includes(path))
    reaches_memo[path] = result
    return result


sources = []
for d in dirs:
    for dirpath, dirnames, filenames in os.walk(os.path.join(root, d)):
        dirnames.sort()
        for name in sorted(filenames):
            if name.endswith(".cc"):
                sources.append(os.path.relpath(os.path.join(dirpath, name), root))
checked = [s for s in sorted(sources) if reaches(s)]
if not checked:
    print(f"check_thread_safety.sh: no .cc file under {' '.join(dirs)} includes {target}",
          file=sys.stderr)
    sys.exit(2)

with open(db) as f:
    entries = {}
    for entry in json.load(f):
        path = os.path.realpath(os.path.join(entry["directory"], entry["file"]))
        entries.setdefault(path, entry)

# Flags kept from the build's command (with their value, joined or the next argument).
kept = ("-I", "-isystem", "-iquote", "-idirafter", "-D", "-U")
with open(os.path.join(tmp, "files"), "w") as listing:
    for n, source in enumerate(checked):
        entry = entries.get(os.path.join(root, source))
        if entry is None:
            print(f"check_thread_safety.sh: {source}: not in {db} (not built in this "
                  "configuration); skipped", file=sys.stderr)
            continue
        args = entry.get("arguments") or shlex.split(entry["command"])
        flags = []
        i = 1
        while i < len(args):
            arg = args[i]
            i += 1
            flag = next((k for k in kept if arg.startswith(k)), None)
            if flag is None:
                continue
            value = arg[len(flag):]
            if not value and i < len(args):
                value = args[i]
                i += 1
            if flag in ("-I", "-isystem", "-iquote", "-idirafter"):
                value = os.path.join(entry["directory"], value)
            flags += [flag, value]
        rsp = analysis_flags + flags + [os.path.join(root, source)]
        with open(os.path.join(tmp, f"{n}.rsp"), "w") as f:
            f.write(" ".join(shlex.quote(a) for a in rsp) + "\n")
        listing.write(f"{n} {source}\n")
PY

# Checks file <n>: its diagnostics go to $tmp/<n>.log, clang's exit status to $tmp/<n>.rc.
check_one() {
  local rc=0
  "$clangxx" "@$tmp/$1.rsp" >"$tmp/$1.log" 2>&1 || rc=$?
  echo "$rc" >"$tmp/$1.rc"
}
export -f check_one
export clangxx tmp
# shellcheck disable=SC2016 # $1 is expanded by the bash -c that xargs runs
cut -d' ' -f1 "$tmp/files" | xargs -P 2 -n 1 bash -c 'check_one "$1"' check_one

failed=0
total=0
while read -r n source; do
  total=$((total + 1))
  rc=$(<"$tmp/$n.rc")
  ((rc == 0)) && continue
  failed=$((failed + 1))
  if grep -qF -- "$marker" "$tmp/$n.log"; then
    echo "== $source: thread-safety errors"
  else
    echo "== $source: clang could not compile it (exit $rc)"
  fi
  cat "$tmp/$n.log"
done <"$tmp/files"

if ((failed > 0)); then
  echo "check_thread_safety.sh: $failed of $total files failed" >&2
  exit 1
fi
echo "check_thread_safety.sh: $total files clean"
