#!/usr/bin/env bash
# Include-layering check: every *.h/*.cc under <repo-root> (less build/ tests/ bench/ deploy/ docs/
# and dot-directories) may #include "..." only from its own folder and the folders the first
# matching rule of the ```layers block in [rules-file] (default docs/ARCHITECTURE.md) allows.
# Exit 0 clean, 1 on violations or unruled files, 2 on usage error, missing block or malformed rule.
#
# Usage: check_layering.sh <repo-root> [rules-file]
#
# Rule lines inside the block (blank lines and lines starting with # are skipped):
#   <file-glob> [<file-glob>...] : <allowed> [<allowed>...]
#   file-glob: a bash [[ path == glob ]] pattern on the path relative to the root (* crosses /)
#   allowed:   dir/     includes of files directly in dir/ (not dir/sub/...)
#              dir/**   dir/ and everything below it
#              -        nothing but the file's own folder (always allowed; its subfolders are not)
# Include paths are taken relative to the repo root, as the build's include path has them; a bare
# "name.h" and a "./..." or "../..." path are taken relative to the including file's folder.
set -euo pipefail
export LC_ALL=C

usage() {
  echo "usage: check_layering.sh <repo-root> [rules-file]" >&2
  exit 2
}
die() {
  echo "check_layering.sh: $*" >&2
  exit 2
}

(($# == 1 || $# == 2)) || usage
root=${1%/}
[[ -n $root ]] || root=/
[[ -d $root ]] || die "$1: not a directory"
if (($# == 2)); then
  rules_file=$2
  rules_name=$2
else
  rules_file=$root/docs/ARCHITECTURE.md
  rules_name=docs/ARCHITECTURE.md
fi
[[ -f $rules_file && -r $rules_file ]] || die "$rules_file: no such readable rules file"

# ---- rules: the first ```layers block -------------------------------------------------------
rule_globs=()   # rule i: its file globs, joined by single spaces
rule_allowed=() # rule i: its allowed entries, joined by single spaces
in_block=0
block_line=0
lineno=0
while IFS= read -r line || [[ -n $line ]]; do
  lineno=$((lineno + 1))
  line=${line%$'\r'}
  if ((in_block == 0)); then
    if [[ $line =~ ^[[:space:]]*\`\`\`layers[[:space:]]*$ ]]; then
      in_block=1
      block_line=$lineno
    fi
    continue
  fi
  if [[ $line =~ ^[[:space:]]*\`\`\`[[:space:]]*$ ]]; then
    in_block=2
    break
  fi
  # Trim, then skip blank lines and comments.
  line=${line#"${line%%[![:space:]]*}"}
  line=${line%"${line##*[![:space:]]}"}
  [[ -z $line || $line == \#* ]] && continue
  bad="$rules_file:$lineno: malformed layering rule"
  [[ $line == *" : "* ]] || die "$bad (expected '<file-glob>... : <allowed>...'): $line"
  read -ra globs <<<"${line%% : *}"
  read -ra allowed <<<"${line#* : }"
  ((${#globs[@]} > 0)) || die "$bad (no file glob before ' : '): $line"
  ((${#allowed[@]} > 0)) || die "$bad (nothing allowed after ' : '; write - for nothing): $line"
  for entry in "${allowed[@]}"; do
    case $entry in
      -) ((${#allowed[@]} == 1)) || die "$bad ('-' must stand alone): $line" ;;
      */ | */\*\*) ;;
      *) die "$bad (allowed entry '$entry' is not dir/, dir/** or -): $line" ;;
    esac
  done
  rule_globs+=("${globs[*]}")
  rule_allowed+=("${allowed[*]}")
done <"$rules_file"
((in_block != 0)) || die "$rules_file: no \`\`\`layers block (a fenced code block opening with the line \`\`\`layers)"
((in_block == 2)) || die "$rules_file:$block_line: the \`\`\`layers block is never closed by a \`\`\` line"
nrules=${#rule_globs[@]}

# ---- helpers (no subshells: results in REPLY) -----------------------------------------------
# rule_for PATH: REPLY = index of the first rule with a glob matching PATH, or -1.
rule_for() {
  local i g
  local -a gs
  for ((i = 0; i < nrules; i++)); do
    read -ra gs <<<"${rule_globs[i]}"
    for g in "${gs[@]}"; do
      # shellcheck disable=SC2053 # the rule's glob is meant as a pattern
      if [[ $1 == $g ]]; then
        REPLY=$i
        return 0
      fi
    done
  done
  REPLY=-1
}

# normalize PATH: REPLY = PATH with empty, . and .. components resolved (leading .. kept).
normalize() {
  local IFS=/ part
  local -a parts out=()
  read -ra parts <<<"$1"
  for part in "${parts[@]}"; do
    case $part in
      '' | .) ;;
      ..)
        if ((${#out[@]} > 0)) && [[ ${out[-1]} != .. ]]; then
          unset 'out[-1]'
        else
          out+=(..)
        fi
        ;;
      *) out+=("$part") ;;
    esac
  done
  REPLY="${out[*]}"
}

# include_dir OWN INC: REPLY = folder (relative to the root, "" for the root) INC lives in.
include_dir() {
  local own=$1 inc=$2
  if [[ $inc != */* ]]; then
    REPLY=$own
    return 0
  fi
  if [[ $inc == ./* || $inc == ../* ]]; then
    normalize "$own/$inc"
  elif [[ $inc == *//* || $inc == */./* || $inc == */../* ]]; then
    normalize "$inc"
  else
    REPLY=$inc
  fi
  if [[ $REPLY == */* ]]; then REPLY=${REPLY%/*}; else REPLY=; fi
}

# allowed RULE OWN DIR: status 0 when rule RULE lets a file in folder OWN include from folder DIR.
declare -A verdict=()
allowed() {
  local key="$1|$2|$3" e
  local -a es
  if [[ -n ${verdict[$key]+set} ]]; then
    return "${verdict[$key]}"
  fi
  verdict[$key]=1
  if [[ $3 == "$2" ]]; then
    verdict[$key]=0
  else
    read -ra es <<<"${rule_allowed[$1]}"
    for e in "${es[@]}"; do
      case $e in
        */\*\*)
          if [[ $3 == "${e%/\*\*}" || $3 == "${e%/\*\*}"/* ]]; then verdict[$key]=0; fi
          ;;
        */)
          if [[ $3 == "${e%/}" ]]; then verdict[$key]=0; fi
          ;;
      esac
    done
  fi
  return "${verdict[$key]}"
}

# ---- scan -----------------------------------------------------------------------------------
cd "$root"
mapfile -d '' -t files < <(
  find . -mindepth 1 \
    \( -type d \( -path ./build -o -path ./tests -o -path ./bench -o -path ./deploy \
    -o -path ./docs -o -name '.*' \) -prune \) \
    -o -type f \( -name '*.h' -o -name '*.cc' \) -print0 | sort -z
)
wait "$!" || die "listing the source files under $root failed"
files=("${files[@]#./}")

errors=0
declare -A file_rule=()
ruled=()
for f in "${files[@]}"; do
  rule_for "$f"
  if ((REPLY < 0)); then
    echo "$f: no layering rule matches; add one to $rules_name's layers block"
    errors=$((errors + 1))
  else
    file_rule[$f]=$REPLY
    ruled+=("$f")
  fi
done

checked=0
include_re='^[[:space:]]*#[[:space:]]*include[[:space:]]*"([^"]+)"'
if ((${#ruled[@]} > 0)); then
  while IFS= read -r -d '' f && IFS= read -r rest; do
    [[ $rest =~ ^([0-9]+):(.*)$ ]] || continue
    n=${BASH_REMATCH[1]}
    [[ ${BASH_REMATCH[2]} =~ $include_re ]] || continue
    inc=${BASH_REMATCH[1]}
    checked=$((checked + 1))
    if [[ $f == */* ]]; then own=${f%/*}; else own=; fi
    include_dir "$own" "$inc"
    ri=${file_rule[$f]}
    if ! allowed "$ri" "$own" "$REPLY"; then
      if [[ ${rule_allowed[ri]} == - ]]; then
        only="its own folder"
      else
        only="${rule_allowed[ri]} (and its own folder)"
      fi
      echo "$f:$n: includes \"$inc\", but ${rule_globs[ri]} may include only $only"
      errors=$((errors + 1))
    fi
  done < <(grep -aHnZE -- '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' "${ruled[@]}")
  grep_rc=0
  wait "$!" || grep_rc=$?
  ((grep_rc <= 1)) || die "grep over the source files failed (status $grep_rc)"
fi

if ((errors > 0)); then
  echo "layering: $errors violation(s); ${#files[@]} files, $checked includes checked (rules: $rules_name)"
  exit 1
fi
echo "layering: ${#files[@]} files, $checked includes checked, clean"
