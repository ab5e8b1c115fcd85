#!/usr/bin/env bash
# Runs one libFuzzer target as a test: first every kept regression input (each must pass), then
# fuzzing for SECONDS from a scratch corpus seeded with the SEED_DIRs (the committed corpus,
# tests/fuzz/corpus/<name>/). Every seed directory must hold inputs, and the run fails unless
# libFuzzer reports having read at least that many ("INFO: seed corpus: files: N"), so a corpus
# that silently stopped loading shows. A crash leaves its input as crash-* in the scratch folder
# and fails the test; keep it under tests/fuzz/regressions/<name>/ once fixed.
# Usage: run_fuzzer.sh FUZZER SECONDS REGRESSIONS_DIR SEED_DIR...
set -euo pipefail
[[ $# -ge 4 ]] || { echo "usage: $0 FUZZER SECONDS REGRESSIONS_DIR SEED_DIR..." >&2; exit 2; }
fuzzer=$1 seconds=$2 regressions=$3
shift 3
seed_dirs=("$@")

scratch=$(mktemp -d "${TMPDIR:-/tmp}/socnav_fuzz.XXXXXX")
trap 'rm -rf "$scratch"' EXIT

if [[ -d "$regressions" ]] && compgen -G "$regressions/*" >/dev/null; then
  "$fuzzer" -runs=1 "$regressions"/*
fi

seeds=0
for dir in "${seed_dirs[@]}"; do
  count=$(find "$dir" -type f 2>/dev/null | wc -l)
  if [[ $count -eq 0 ]]; then
    echo "run_fuzzer.sh: no seed inputs in $dir (tests/fuzz/make_corpus.sh writes them)" >&2
    exit 1
  fi
  seeds=$((seeds + count))
done

# The first corpus directory is where libFuzzer adds what it finds: a scratch one, so the
# committed seeds stay as they are.
mkdir -p "$scratch/corpus"
cd "$scratch"
status=0
"$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$scratch/" "$scratch/corpus" "${seed_dirs[@]}" 2>&1 | tee "$scratch/log" ||
  status=$?
if [[ $status -ne 0 ]]; then
  for crash in "$scratch"/crash-* "$scratch"/leak-* "$scratch"/timeout-*; do
    [[ -e "$crash" ]] && echo "run_fuzzer.sh: failing input (base64): $(base64 -w0 "$crash")"
  done
  exit "$status"
fi
loaded=$(sed -n 's/^INFO: seed corpus: files: \([0-9]*\).*/\1/p' "$scratch/log" | head -n 1)
echo "run_fuzzer.sh: $(basename "$fuzzer") read ${loaded:-no} seed files of the $seeds in ${seed_dirs[*]}"
if [[ -z $loaded || $loaded -lt $seeds ]]; then
  echo "run_fuzzer.sh: FAIL: the seed corpus was not loaded" >&2
  exit 1
fi
