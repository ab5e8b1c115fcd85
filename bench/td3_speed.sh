#!/usr/bin/env bash
# TD3 update speed of two builds side by side in one run, alternating, so that other load on the
# machine falls on both alike: BM_TD3UpdateQuickstart/64 and BM_TD3Update/32 (CPU time, one
# intra-op thread), then socnav-td3-profile's operator profile of each at the quickstart networks.
# Usage: OUT=DIR bench/td3_speed.sh BEFORE_BUILD AFTER_BUILD [ROUNDS]   (build folders with bench/)
set -euo pipefail
here="$(dirname "$(readlink -f "$0")")"
# shellcheck source=bench/provenance.sh
source "$here/provenance.sh"
before=${1:?usage: bench/td3_speed.sh BEFORE_BUILD AFTER_BUILD [ROUNDS]}
after=${2:?usage: bench/td3_speed.sh BEFORE_BUILD AFTER_BUILD [ROUNDS]}
rounds=${3:-3}
out=${OUT:-runs/td3-speed-$(date -u +%Y%m%dT%H%M%SZ)}
mkdir -p "$out"
export OPENBLAS_NUM_THREADS=1 SOCNAV_THREADS=1
config="$here/../deploy/configs/quickstart.textproto"
"$here/cpu_share.sh" "$out/cpu_share.txt" "$out/.stop" 2 &
sampler=$!
started=$(date +%s)
for round in $(seq 1 "$rounds"); do
  for side in before after; do
    build=$before
    [[ $side == after ]] && build=$after
    "$build/bench/socnav_bench_learn" --benchmark_filter='BM_TD3Update(Quickstart)?/(64|32)/min_time:[0-9.]+$' \
      --benchmark_format=csv 2> /dev/null | awk -F, -v side="$side" -v round="$round" \
      '/^"BM_TD3Update/ { gsub(/"/, "", $1); sub(/\/min_time:[0-9.]+/, "", $1)
        print side "," round "," $1 "," $7 }' \
      >> "$out/benchmarks.csv"
  done
done
ended=$(date +%s)
touch "$out/.stop"
wait "$sampler"
for side in before after; do
  build=$before
  [[ $side == after ]] && build=$after
  "$build/bench/socnav-td3-profile" --config "$config" --updates 300 --rows 30 > "$out/profile-$side.md"
done
{
  echo "- command: \`bench/td3_speed.sh $before $after $rounds\`"
  echo "- before: $(binary_versions "$before" bench/socnav-td3-profile | sed 's/^- //')"
  echo "- after: $(binary_versions "$after" bench/socnav-td3-profile | sed 's/^- //')"
  echo "- machine: $(nproc) cores, $(awk -F': ' '/^model name/ { print $2; exit }' /proc/cpuinfo)"
  echo "- date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "- other load while the benchmarks ran: $("$here/cpu_share.sh" --summarize "$out/cpu_share.txt" \
    "$started" "$ended")"
} > "$out/provenance.md"
awk -F, '{ sum[$1 "," $3] += $4; n[$1 "," $3]++ }
  END { for (k in sum) printf "%s,%.2f\n", k, sum[k] / n[k] }' "$out/benchmarks.csv" | sort > "$out/mean.csv"
for name in BM_TD3UpdateQuickstart/64 BM_TD3Update/32; do
  b=$(awk -F, -v k="before,$name" '$1 "," $2 == k { print $3 }' "$out/mean.csv")
  a=$(awk -F, -v k="after,$name" '$1 "," $2 == k { print $3 }' "$out/mean.csv")
  echo "figure: ${name}_speedup $(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.2f", a / b }') x ($b -> $a samples/s)"
done | tee "$out/figures.txt"
