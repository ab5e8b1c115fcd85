#!/usr/bin/env bash
# The replay's malloc, jemalloc (replay/CMakeLists.txt links it), next to glibc's with the
# settings of common/process/malloc_tuning.h, on the replay's hot paths: its tables
# (BM_ReplayInsert/fsync:0/steps:4, BM_ReplayImaginedTurnover/256, BM_ReplaySampleRebuild/32)
# and its DDS ingest (BM_TransitionThroughput/32, a batched writer to a BatchingReader). Each
# round runs every benchmark once under glibc and once with the jemalloc that socnav-replay links
# preloaded (LD_PRELOAD), one after the other, so drift of the machine between rounds cancels;
# the figure per benchmark is the median over rounds of each round's jemalloc/glibc ratio of
# items/s. Prints `figure:` lines.
# usage: bench/replay_allocator.sh [BUILD_DIR]   (default build/release)
#   ROUNDS=rounds (3); about 40 s per round.
set -euo pipefail

build=${1:-build/release}
rounds=${ROUNDS:-3}
replay_bench=$build/bench/socnav_bench_replay
dds_bench=$build/bench/socnav_bench_dds
replay=$build/replay/socnav-replay
for exe in "$replay_bench" "$dds_bench" "$replay"; do
  [[ -x $exe ]] || {
    echo "replay_allocator.sh: missing $exe: build socnav_bench_replay, socnav_bench_dds and" \
      "socnav-replay in $build" >&2
    exit 1
  }
done
jemalloc=$(ldd "$replay" | awk '$1 ~ /^libjemalloc/ { print $3 }')
[[ -n $jemalloc ]] || {
  echo "replay_allocator.sh: $replay is not linked with jemalloc (install libjemalloc-dev and" \
    "configure $build again; sanitizer builds never link it)" >&2
  exit 1
}

# shellcheck source=bench/lib.sh
source "$(dirname "$(readlink -f "$0")")/lib.sh"

benchmarks=(
  "$replay_bench|BM_ReplayInsert/fsync:0/steps:4/"
  "$replay_bench|BM_ReplayImaginedTurnover/256/"
  "$replay_bench|BM_ReplaySampleRebuild/32$"
  "$dds_bench|BM_TransitionThroughput/32/"
)

# Runs benchmark $2 of executable $1 with LD_PRELOAD=$3 (empty: none); prints its items/s. The
# sync first: the insert benchmark writes a log of hundreds of MB, whose writeback would otherwise
# slow whichever run comes next.
rate() {
  sync
  LD_PRELOAD=$3 "$1" --benchmark_filter="$2" --benchmark_format=csv 2> /dev/null |
    awk -F, '$1 ~ /^"BM_/ && $7 != "" { print $7 + 0; exit }'
}

# The median of the space-separated numbers in $1.
median_of() { tr ' ' '\n' <<< "$1" | grep . | median; }

declare -A ratios glibc_rates jemalloc_rates
for ((round = 1; round <= rounds; round++)); do
  for entry in "${benchmarks[@]}"; do
    exe=${entry%%|*}
    filter=${entry#*|}
    g=$(rate "$exe" "$filter" "")
    j=$(rate "$exe" "$filter" "$jemalloc")
    [[ -n $g && -n $j ]] || { echo "replay_allocator.sh: $filter gave no result" >&2; exit 1; }
    glibc_rates[$filter]+="$g "
    jemalloc_rates[$filter]+="$j "
    ratios[$filter]+="$(ratio "$j" "$g") "
    echo "round $round: ${filter%[/$]} glibc $g /s, jemalloc $j /s"
  done
done

echo "jemalloc: $jemalloc; $rounds rounds on $(nproc) cores"
for entry in "${benchmarks[@]}"; do
  filter=${entry#*|}
  name=${filter%[/$]}
  g=$(median_of "${glibc_rates[$filter]}")
  j=$(median_of "${jemalloc_rates[$filter]}")
  r=$(median_of "${ratios[$filter]}")
  printf 'figure: %s jemalloc/glibc %s (medians: glibc %.4g /s, jemalloc %.4g /s)\n' \
    "$name" "$r" "$g" "$j"
done
