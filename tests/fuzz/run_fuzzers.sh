#!/usr/bin/env bash
# Fuzzes every libFuzzer target longer than CI does, one after another, keeping each target's
# corpus under runs/fuzz/<target>/ between calls (so later calls start where earlier ones ended)
# and reading the committed seeds of tests/fuzz/corpus/<target>/ (config: deploy/configs too).
# Builds the fuzz preset first. A crash stops the run; its input is printed as base64 and left in
# runs/fuzz/ (keep it under tests/fuzz/regressions/<target>/ once fixed).
# Usage: tests/fuzz/run_fuzzers.sh [SECONDS per target, default 300] [TARGET...]
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/../.."
seconds=${1:-300}
shift || true
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$(nproc)"
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  for bin in build/fuzz/tests/fuzz/socnav_fuzz_*; do targets+=("${bin##*/socnav_fuzz_}"); done
fi
for target in "${targets[@]}"; do
  corpus="runs/fuzz/$target"
  mkdir -p "$corpus"
  seeds=()
  [[ -d "tests/fuzz/corpus/$target" ]] && seeds=("tests/fuzz/corpus/$target")
  [[ $target == config ]] && seeds+=(deploy/configs)
  echo "== $target: $seconds s, corpus $corpus"
  "build/fuzz/tests/fuzz/socnav_fuzz_$target" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="runs/fuzz/$target-" "$corpus" \
    "${seeds[@]}"
done
