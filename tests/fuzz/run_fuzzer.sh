#!/usr/bin/env bash
# Runs one libFuzzer target as a test: first every kept regression input (each must pass), then
# fuzzing for SECONDS from a scratch corpus seeded with SEEDS. A crash leaves its input as
# crash-* in the working directory's scratch folder and fails the test; keep it under
# tests/fuzz/regressions/<name>/ once fixed.
# Usage: run_fuzzer.sh FUZZER SECONDS SEEDS_DIR REGRESSIONS_DIR
set -euo pipefail
[[ $# -eq 4 ]] || { echo "usage: $0 FUZZER SECONDS SEEDS_DIR REGRESSIONS_DIR" >&2; exit 2; }
fuzzer=$1 seconds=$2 seeds=$3 regressions=$4

scratch=$(mktemp -d "${TMPDIR:-/tmp}/socnav_fuzz.XXXXXX")
trap 'rm -rf "$scratch"' EXIT

if [[ -d "$regressions" ]] && compgen -G "$regressions/*" >/dev/null; then
  "$fuzzer" -runs=1 "$regressions"/*
fi
corpora=("$scratch/corpus")
mkdir -p "${corpora[0]}"
[[ -d "$seeds" ]] && corpora+=("$seeds")
cd "$scratch"
"$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$scratch/" "${corpora[@]}" || {
  status=$?
  for crash in "$scratch"/crash-* "$scratch"/leak-* "$scratch"/timeout-*; do
    [[ -e "$crash" ]] && echo "run_fuzzer.sh: failing input (base64): $(base64 -w0 "$crash")"
  done
  exit "$status"
}
