#!/usr/bin/env bash
# TransitionBatch throughput (32 agent-steps x 360 beams, ~25 KB) next to ddsperf at the same
# sample size, reliable, over the same generated loopback Cyclone config, each pair on a domain of
# its own (190-193). Two-process pairs (socnav_dds_perf pub/sub vs ddsperf pub/sub), run one
# after the other in each round, give the figure: the median over rounds of each round's ratio,
# so drift of the machine between rounds cancels (medians of each side are printed too); the
# in-process pair (BM_TransitionThroughput vs ddsperf -L) is printed beside it. Our processes
# tune glibc malloc (common/process/malloc_tuning.h: mmap and trim off); ddsperf runs both as
# shipped and with the same settings through GLIBC_TUNABLES, and both ratios are given.
# usage: bench/dds_vs_ddsperf.sh [BUILD_DIR]   (default build/release)
#   DUR=seconds per run (3), ROUNDS=alternated two-process rounds (5); about 25 s per round.
set -euo pipefail

build=${1:-build/release}
dur=${DUR:-3}
rounds=${ROUNDS:-5}
perf_tool=$build/bench/socnav_dds_perf
bench=$build/bench/socnav_bench_dds
for exe in "$perf_tool" "$bench"; do
  [[ -x $exe ]] || { echo "missing $exe: build socnav_dds_perf and socnav_bench_dds" >&2; exit 1; }
done
command -v ddsperf > /dev/null || { echo "ddsperf not found: apt-get install cyclonedds-tools" >&2; exit 1; }

# shellcheck source=bench/lib.sh
source "$(dirname "$(readlink -f "$0")")/lib.sh"

# One ddsperf pub | sub pair on domain 192 at $bytes per sample with GLIBC_TUNABLES=$1 (empty:
# ddsperf as installed); prints the subscriber's rate (ddsperf_rate).
ddsperf_pair() {
  GLIBC_TUNABLES=$1 timeout $((dur + 20)) ddsperf -i 192 -D $((dur + 3)) sub \
    > "$tmp/ddsperf_sub.txt" 2>&1 &
  pids+=($!)
  sleep 0.5
  GLIBC_TUNABLES=$1 timeout $((dur + 20)) ddsperf -i 192 -D $((dur + 1)) pub size "$bytes" \
    > /dev/null 2>&1 || true
  wait "${pids[-1]}" || true
  ddsperf_rate "$tmp/ddsperf_sub.txt"
}


# Two-process pairs, alternated ROUNDS times (machines shared with other jobs drift); each
# round's ratios are kept for the figure.
# common/process/malloc_tuning.h's settings (mmap off, trim off: 1 TiB) as glibc tunables, for
# ddsperf.
same_malloc=glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=1099511627776
export CYCLONEDDS_URI
CYCLONEDDS_URI=$("$perf_tool" xml --domain 192)
for round in $(seq "$rounds"); do
  # socnav_dds_perf makes its own domain from the same options (CYCLONEDDS_URI is not read).
  timeout $((dur + 20)) "$perf_tool" sub --domain 191 -s "$dur" > "$tmp/socnav_sub.txt" &
  pids+=($!)
  timeout $((dur + 20)) "$perf_tool" pub --domain 191 -s $((dur + 2)) > "$tmp/socnav_pub.txt"
  wait "${pids[-1]}"
  awk '/^rate_samples_per_s/ { printf "%.0f\n", $2 }' "$tmp/socnav_sub.txt" >> "$tmp/socnav_two"
  bytes=$(awk '/^sample_bytes/ { print $2 }' "$tmp/socnav_sub.txt")

  ddsperf_pair "" >> "$tmp/ddsperf_two"
  ddsperf_pair "$same_malloc" >> "$tmp/ddsperf_tuned"
  echo "round $round: socnav $(tail -1 "$tmp/socnav_two") ddsperf $(tail -1 "$tmp/ddsperf_two")" \
    "ddsperf (same malloc) $(tail -1 "$tmp/ddsperf_tuned") samples/s"
  ratio "$(tail -1 "$tmp/socnav_two")" "$(tail -1 "$tmp/ddsperf_two")" >> "$tmp/ratio_two"
  ratio "$(tail -1 "$tmp/socnav_two")" "$(tail -1 "$tmp/ddsperf_tuned")" >> "$tmp/ratio_tuned"
done
socnav_two=$(median < "$tmp/socnav_two")
ddsperf_two=$(median < "$tmp/ddsperf_two")
ddsperf_tuned=$(median < "$tmp/ddsperf_tuned")

# 3. In-process: BM_TransitionThroughput and ddsperf -L (pub and sub in one process).
"$bench" --benchmark_filter=BM_TransitionThroughput --benchmark_format=json \
  --benchmark_out="$tmp/bench.json" --benchmark_out_format=json > /dev/null
socnav_one=$(python3 -c "import json,sys; b=json.load(open(sys.argv[1]))['benchmarks'][0]; print(round(b['samples_per_second']))" "$tmp/bench.json")
socnav_one_steps=$(python3 -c "import json,sys; b=json.load(open(sys.argv[1]))['benchmarks'][0]; print(round(b['items_per_second']))" "$tmp/bench.json")
timeout $((dur + 20)) ddsperf -L -i 193 -D $((dur + 1)) pub size "$bytes" sub > "$tmp/ddsperf_local.txt" 2>&1 || true
ddsperf_one=$(ddsperf_rate "$tmp/ddsperf_local.txt")

steps=$((socnav_two * 32))
printf '%-44s %12s %14s\n' "run (${bytes} B, reliable, loopback; medians)" "samples/s" "agent-steps/s"
printf '%-44s %12s %14s\n' "socnav_dds_perf pub | sub (two processes)" "$socnav_two" "$steps"
printf '%-44s %12s %14s\n' "ddsperf pub | ddsperf sub (two processes)" "$ddsperf_two" "-"
printf '%-44s %12s %14s\n' "ddsperf, same malloc thresholds" "$ddsperf_tuned" "-"
printf '%-44s %12s %14s\n' "BM_TransitionThroughput (one process)" "$socnav_one" "$socnav_one_steps"
printf '%-44s %12s %14s\n' "ddsperf -L pub sub (one process)" "$ddsperf_one" "-"
awk -v a="$socnav_one" -v b="$ddsperf_one" 'BEGIN { printf "in-process ratio: %.2f x\n", (b > 0 ? a / b : 0) }'
echo "per-round ratios, same malloc: $(sort -g "$tmp/ratio_tuned" | tr '\n' ' ')"
printf 'figure: dds_transition_vs_ddsperf %.2f x\n' "$(median < "$tmp/ratio_two")"
printf 'figure: dds_transition_vs_ddsperf_same_malloc %.2f x\n' "$(median < "$tmp/ratio_tuned")"
