#!/usr/bin/env bash
# ctest Docs.CommandsRun: no shell command in the docs can drift from the code unnoticed. Every
# fenced block of README.md and docs/*.md (not DESIGN.md and NOTES-dds.md, the reference design,
# nor docs/results/, records of what was run) must name its language, and a shell block (sh,
# bash, shell, console) must be one of:
#
#   ```sh runnable     run by this check, from the repository root, in order, under
#                      bash -euo pipefail, each block within BLOCK_TIMEOUT_S (60) seconds. Write
#                      them cheap: the smoke preset, --dry-run, --help, socnav-config.
#   ```sh              preceded, ending at most 2 lines before the fence, by a comment
#                      <!-- not-run: WHY. Covered by: Suite.Name[, Suite.*] -->
#                      naming the ctest tests that run what it shows; each name must be a test
#                      (registered in BUILD_DIR, or defined in tests/). Its blocks are not run,
#                      but every repository path in them (deploy/, bench/, tests/, .ci/) must
#                      exist, each script must parse (bash -n), and each
#                      build/release/<folder>/<binary> must be an executable that
#                      <folder>/CMakeLists.txt defines.
#
# In a runnable block `build/release` stands for BUILD_DIR and a path starting `runs/` for a
# scratch folder (removed after a pass, kept and named after a failure), so the blocks read as a
# user types them and run on the test build without writing into the checkout.
# A failing command is reported with its file and line, the command and the end of its output.
# Usage: tests/docs/run_doc_commands.sh BUILD_DIR [SOURCE_DIR]
set -euo pipefail
[[ $# -ge 1 ]] || { echo "usage: run_doc_commands.sh BUILD_DIR [SOURCE_DIR]" >&2; exit 2; }
build=$(readlink -f "$1")
src=$(readlink -f "${2:-$(dirname "$(readlink -f "$0")")/../..}")
block_timeout_s=${BLOCK_TIMEOUT_S:-60}
[[ -d $build ]] || { echo "run_doc_commands: no build folder $build" >&2; exit 2; }

# A fence line (its marker and info string), and the two parts of a not-run comment.
fence_re='^[[:space:]]*(```+|~~~+)[[:space:]]*(.*)$'
not_run_re='<!--[[:space:]]*not-run:[[:space:]]*[^[:space:]]'
covered_re='covered by:(.*)-->'

scratch=$(mktemp -d "${TMPDIR:-/tmp}/socnav-doc-commands.XXXXXX")
failures=0
ran=0
checked=0

fail() {  # file line message...
  local file=$1 line=$2
  shift 2
  echo "${file#"$src"/}:$line: $*" >&2
  failures=$((failures + 1))
}

# True when "$1" (Suite.Name or Suite.*) is a test: one this build registers (ctest -N), or one
# tests/ defines (TEST/TEST_F/TEST_P, or its name in a tests/ CMakeLists.txt), which a build
# without some tool may leave out.
registered=$(ctest --test-dir "$build" -N 2>/dev/null | sed -n 's/^ *Test *#[0-9]*: //p' || true)
is_test() {
  local suite=${1%%.*} name=${1#*.}
  if [[ $name == "*" ]]; then
    grep -q "^$suite\." <<<"$registered" ||
      grep -rqE "^(TEST|TEST_F|TEST_P)\($suite, " "$src/tests" ||
      grep -rqE --include=CMakeLists.txt "(^|[^A-Za-z0-9_.])$suite\." "$src/tests"
  else
    grep -Fxq "$1" <<<"$registered" ||
      grep -rqE "^(TEST|TEST_F|TEST_P)\($suite, $name\)" "$src/tests" ||
      grep -rqE --include=CMakeLists.txt "(^|[^A-Za-z0-9_.])$suite\.$name([^A-Za-z0-9_]|$)" \
        "$src/tests"
  fi
}

# Checks the not-run comment ending at most 2 lines above the fence at index $2 of lines[] (file
# $1): its reason, and that every test it names exists.
check_not_run() {
  local file=$1 fence=$2 i end=-1 start=-1 text names name
  for ((i = fence - 1; i >= 0 && i >= fence - 2; i--)); do
    if [[ ${lines[i]} == *"-->"* ]]; then end=$i; break; fi
  done
  if ((end >= 0)); then
    for ((i = end; i >= 0; i--)); do
      if [[ ${lines[i]} == *"<!--"* ]]; then start=$i; break; fi
    done
  fi
  if ((start < 0)); then
    fail "$file" $((fence + 1)) "a shell block with neither mark: write \`\`\`sh runnable, or put" \
      "<!-- not-run: WHY. Covered by: TEST --> just above it"
    return
  fi
  text=""
  for ((i = start; i <= end; i++)); do text+=" ${lines[i]}"; done
  if [[ ! $text =~ $not_run_re ]]; then
    fail "$file" $((fence + 1)) "the comment above this shell block is not a <!-- not-run: ... -->"
    return
  fi
  shopt -s nocasematch
  if [[ ! $text =~ $covered_re ]]; then
    shopt -u nocasematch
    fail "$file" $((start + 1)) "not-run comment without \"Covered by: TEST\""
    return
  fi
  shopt -u nocasematch
  names=$(grep -oE '[A-Z][A-Za-z0-9_]*\.([A-Z][A-Za-z0-9_]*|\*)' <<<"${BASH_REMATCH[1]}" || true)
  [[ -n $names ]] || fail "$file" $((start + 1)) "not-run comment names no ctest test (Suite.Name)"
  for name in $names; do
    is_test "$name" || fail "$file" $((start + 1)) "not-run comment names $name, which no test" \
      "in tests/ defines"
  done
}

# Checks that the paths and binaries a not-run block (text $3, starting at line $2 of file $1)
# names exist.
check_paths() {
  local file=$1 first=$2 n=0 line word dir exe
  while IFS= read -r line; do
    line=${line%%[[:space:]]#*}  # its comment
    for word in $line; do
      word=${word#*=}  # VAR=path
      word=${word%%[;,)]}
      case $word in
        deploy/* | bench/* | tests/* | .ci/*)
          if [[ ! -e $src/$word ]]; then
            fail "$file" $((first + n)) "$word does not exist"
          elif [[ $word == *.sh || $word == *.sbatch ]] && ! bash -n "$src/$word" 2>/dev/null; then
            fail "$file" $((first + n)) "$word does not parse (bash -n)"
          fi ;;
        build/release/*/*)
          dir=${word#build/release/}
          exe=${dir##*/}
          dir=${dir%/*}
          grep -qsE "add_executable\($exe( |$)" "$src/$dir/CMakeLists.txt" ||
            fail "$file" $((first + n)) "$word: $dir/CMakeLists.txt defines no executable $exe" ;;
      esac
    done
    n=$((n + 1))
  done <<<"$3"
}

# Runs runnable block $3 of file $1, whose first line is line $2.
run_block() {
  local file=$1 first=$2 script=$scratch/block.sh out=$scratch/block.out where=$scratch/failed rc=0
  local body
  body=$(sed -E "s#(^|[[:space:]\"'=(])build/release#\\1$build#g;
                 s#(^|[[:space:]\"'=(])runs/#\\1$scratch/runs/#g" <<<"$3")
  # Line 1 is the trap: the block's line k is the script's line k + 1.
  printf '%s\n' "trap 'echo \"\$LINENO \$BASH_COMMAND\" > \"$where\"' ERR" \
    "set -Eeuo pipefail" >"$script"
  printf '%s\n' "$body" >>"$script"
  rm -f "$where"
  (cd "$src" && OPENBLAS_NUM_THREADS=1 timeout "$block_timeout_s" bash "$script") >"$out" 2>&1 ||
    rc=$?
  ran=$((ran + 1))
  ((rc == 0)) && return 0
  if [[ -s $where ]]; then
    local at command
    read -r at command <"$where"
    fail "$file" $((first + at - 3)) "exit $rc from: $command"
    echo "  as the doc writes it: $(sed -n "$((first + at - 3))p" "$file")" >&2
  elif ((rc == 124)); then
    fail "$file" "$first" "this block ran past ${block_timeout_s} s"
  else
    fail "$file" "$first" "this block failed (exit $rc)"
  fi
  echo "--- its output (last 30 lines):" >&2
  tail -n 30 "$out" >&2
  echo "---" >&2
}

files=("$src/README.md")
for f in "$src"/docs/*.md; do
  case ${f##*/} in DESIGN.md | NOTES-dds.md) ;; *) files+=("$f") ;; esac
done

mkdir -p "$scratch/runs"
for file in "${files[@]}"; do
  mapfile -t lines <"$file"
  i=0
  while ((i < ${#lines[@]})); do
    if [[ ! ${lines[i]} =~ $fence_re ]]; then
      i=$((i + 1))
      continue
    fi
    marker=${BASH_REMATCH[1]}
    read -r -a info <<<"${BASH_REMATCH[2]}"
    fence=$i
    body=""
    i=$((i + 1))
    while ((i < ${#lines[@]})) && [[ ! ${lines[i]} =~ ^[[:space:]]*${marker}[[:space:]]*$ ]]; do
      body+="${lines[i]}"$'\n'
      i=$((i + 1))
    done
    if ((i >= ${#lines[@]})); then
      fail "$file" $((fence + 1)) "this fenced block is never closed"
      break
    fi
    i=$((i + 1))
    if ((${#info[@]} == 0)); then
      fail "$file" $((fence + 1)) "a fence without a language: \`\`\`sh runnable, \`\`\`sh with a" \
        "not-run comment, or the language of what it shows (textproto, xml, ...)"
      continue
    fi
    case ${info[0]} in
      sh | bash | shell | console) ;;
      *) continue ;;
    esac
    checked=$((checked + 1))
    if [[ ${info[1]:-} == runnable ]]; then
      run_block "$file" $((fence + 2)) "$body"
    else
      check_not_run "$file" "$fence"
      check_paths "$file" $((fence + 2)) "$body"
    fi
  done
done

if ((failures > 0)); then
  echo "run_doc_commands: $failures problem(s) in the docs' shell blocks; scratch kept in $scratch" >&2
  exit 1
fi
rm -rf "$scratch"
echo "run_doc_commands: $checked shell blocks in ${#files[@]} files: $ran run, $((checked - ran))" \
  "not run, each naming its tests"
