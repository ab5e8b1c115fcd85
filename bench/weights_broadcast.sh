#!/usr/bin/env bash
# PolicyWeights broadcast at the real blob size (CONFIG's policy, default: the quickstart preset,
# i.e. the default network): publish -> robot swapped in, next to ddsperf's ping/pong latency at
# the same sample size over the same generated loopback Cyclone config; and the robot's missed
# deadlines at 10 Hz and 100 Hz while a new version arrives every second. Two processes per run
# (socnav_weights_perf pub | robot), domains 155-157.
# usage: bench/weights_broadcast.sh [BUILD_DIR]   (default build/release)
#   SECS=robot run length per rate (12), CONFIG=config file; about 2 x SECS + 10 s in all.
set -euo pipefail

build=${1:-build/release}
config=${CONFIG:-deploy/configs/quickstart.textproto}
secs=${SECS:-12}
count=$((secs - 4))
perf=$build/bench/socnav_weights_perf
[[ -x $perf ]] || { echo "missing $perf: build socnav_weights_perf (release)" >&2; exit 1; }
command -v ddsperf > /dev/null || { echo "ddsperf not found: apt-get install cyclonedds-tools" >&2; exit 1; }
export OPENBLAS_NUM_THREADS=1

# shellcheck source=bench/lib.sh
source "$(dirname "$(readlink -f "$0")")/lib.sh"

maximum() { sort -n | tail -1; }

# One robot at RATE Hz on DOMAIN with a publisher sending a version every second.
run_pair() {
  local rate=$1 domain=$2
  "$perf" robot --config "$config" --domain "$domain" --rate-hz "$rate" -s "$secs" \
    > "$tmp/robot_$rate.txt" &
  local robot=$!
  pids+=("$robot")
  "$perf" pub --config "$config" --domain "$domain" --count "$count" --period-s 1 \
    > "$tmp/pub_$rate.txt"
  wait "$robot"
  # Per version: publish -> swapped, publish -> taken from DDS, taken -> swapped (ms).
  awk 'FNR == NR { if ($1 == "publish") t[$2] = $3; next }
       $1 == "swap" && ($2 in t) { printf "%.3f %.3f %.3f\n", ($4 - t[$2]) / 1e6,
                                   ($3 - t[$2]) / 1e6, ($4 - $3) / 1e6 }' \
    "$tmp/pub_$rate.txt" "$tmp/robot_$rate.txt" > "$tmp/lat_$rate.txt"
}

run_pair 10 155
run_pair 100 156
bytes=$(awk '$1 == "publish" { print $4; exit }' "$tmp/pub_10.txt")

# ddsperf ping | pong at the blob size (round trips; one way = half), same Cyclone config.
export CYCLONEDDS_URI
CYCLONEDDS_URI=$("$perf" xml --config "$config" --domain 157)
timeout 20 ddsperf -i 157 -D 8 pong > "$tmp/pong.txt" 2>&1 &
pids+=($!)
sleep 0.5
timeout 20 ddsperf -i 157 -D 6 ping 10Hz size "$bytes" > "$tmp/ping.txt" 2>&1 || true
wait "${pids[-1]}" || true
rtt_us=$(grep -o ' 50% [0-9.]*us' "$tmp/ping.txt" | tr -d 'us%' | awk '{ print $2 }' | median)
rtt_max_us=$(grep -o ' max [0-9.]*us' "$tmp/ping.txt" | tr -d 'us' | awk '{ print $2 }' | maximum)

for rate in 10 100; do
  echo "robot at $rate Hz: $(grep -E '^(ticks|missed_deadlines|max_tick_ms|swaps|rejected) ' \
    "$tmp/robot_$rate.txt" | tr '\n' ' ')"
  echo "  mean ms per tick: $(grep -E '^(sense_ms|policy_ms|actuate_ms) ' \
    "$tmp/robot_$rate.txt" | tr '\n' ' ')"
  echo "  worst tick per phase: $(grep -E '^(max_sense_ms|max_policy_ms|max_actuate_ms) ' \
    "$tmp/robot_$rate.txt" | tr '\n' ' ')"
  echo "  $(grep -E '^(max_wake_late_ms|realtime|memory_locked) ' "$tmp/robot_$rate.txt" |
    tr '\n' ' ')"
done
printf '%-52s %10s %10s\n' "weights broadcast (${bytes} B, reliable, loopback)" "median ms" "max ms"
for rate in 10 100; do
  f=$tmp/lat_$rate.txt
  printf '%-52s %10s %10s\n' "publish -> swapped, robot at $rate Hz ($(wc -l < "$f") versions)" \
    "$(awk '{ print $1 }' "$f" | median)" "$(awk '{ print $1 }' "$f" | maximum)"
  printf '%-52s %10s %10s\n' "  publish -> taken from DDS" \
    "$(awk '{ print $2 }' "$f" | median)" "$(awk '{ print $2 }' "$f" | maximum)"
  printf '%-52s %10s %10s\n' "  taken -> swapped (verify, restore, next tick)" \
    "$(awk '{ print $3 }' "$f" | median)" "$(awk '{ print $3 }' "$f" | maximum)"
done
awk -v r="$rtt_us" -v m="$rtt_max_us" 'BEGIN { printf "%-52s %10.3f %10.3f\n",
  "ddsperf ping/pong, one way (round trip / 2)", r / 2000, m / 2000 }'

echo "figure: weights_blob_bytes $bytes"
for rate in 10 100; do
  f=$tmp/lat_$rate.txt
  echo "figure: weights_publish_to_swap_ms_${rate}hz $(awk '{ print $1 }' "$f" | median)"
  echo "figure: weights_publish_to_receive_ms_${rate}hz $(awk '{ print $2 }' "$f" | median)"
done
awk -v r="$rtt_us" 'BEGIN { printf "figure: ddsperf_one_way_ms %.3f\n", r / 2000 }'
for rate in 10 100; do
  awk -v rate="$rate" '$1 == "ticks" { t = $2 } $1 == "missed_deadlines" { m = $2 }
    END { printf "figure: robot_missed_ticks_%shz %d of %d\n", rate, m, t }' "$tmp/robot_$rate.txt"
done
