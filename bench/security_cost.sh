#!/usr/bin/env bash
# What DDS Security by role costs, side by side in one run on loopback: TransitionBatch throughput
# between two processes (socnav_dds_perf pub as the actor role | sub as the replay role) without
# security, with signed submessages (governance.p7s) and with encrypted payloads
# (governance-encrypted.p7s), next to ddsperf (no security) at the same sample size; then the
# PolicyWeights broadcast (bench/weights_broadcast.sh: publish -> robot swapped in, next to
# ddsperf's ping-pong) without and with signed security. Identities are made for the run by
# deploy/security/make-identities.sh in a temporary directory. Domains 194-197 and 155-157.
# usage: bench/security_cost.sh [BUILD_DIR]   (default build/release)
#   DUR=seconds per throughput run (3), ROUNDS=alternated rounds (3), SECS=weights run (12).
set -euo pipefail

build=${1:-build/release}
dur=${DUR:-3}
rounds=${ROUNDS:-3}
root="$(readlink -f "$(dirname "$0")/..")"
perf=$build/bench/socnav_dds_perf
for exe in "$perf" "$build/bench/socnav_weights_perf"; do
  [[ -x $exe ]] || { echo "missing $exe: build socnav_dds_perf and socnav_weights_perf" >&2; exit 1; }
done
command -v ddsperf > /dev/null || { echo "ddsperf not found: apt-get install cyclonedds-tools" >&2; exit 1; }

# shellcheck source=bench/lib.sh
source "$(dirname "$(readlink -f "$0")")/lib.sh"

bash "$root/deploy/security/make-identities.sh" "$tmp/ids" > "$tmp/identities.log" 2>&1 ||
  { cat "$tmp/identities.log" >&2; exit 1; }

# One socnav_dds_perf pub | sub pair on domain $1 with the extra options $2...; prints the
# subscriber's samples/s.
pair() {
  local domain=$1
  shift
  timeout $((dur + 30)) "$perf" sub --domain "$domain" -s "$dur" "$@" > "$tmp/sub.txt" &
  pids+=($!)
  timeout $((dur + 30)) "$perf" pub --domain "$domain" -s $((dur + 2)) "$@" > /dev/null
  wait "${pids[-1]}"
  awk '/^rate_samples_per_s/ { printf "%.0f\n", $2 }' "$tmp/sub.txt"
}


export CYCLONEDDS_URI
CYCLONEDDS_URI=$("$perf" xml --domain 197)
for round in $(seq "$rounds"); do
  pair 194 >> "$tmp/plain"
  pair 195 --security-dir "$tmp/ids" >> "$tmp/signed"
  pair 196 --security-dir "$tmp/ids" --encrypt >> "$tmp/encrypted"
  bytes=$(awk '/^sample_bytes/ { print $2 }' "$tmp/sub.txt")
  timeout $((dur + 20)) ddsperf -i 197 -D $((dur + 3)) sub > "$tmp/ddsperf_sub.txt" 2>&1 &
  pids+=($!)
  sleep 0.5
  timeout $((dur + 20)) ddsperf -i 197 -D $((dur + 1)) pub size "$bytes" > /dev/null 2>&1 || true
  wait "${pids[-1]}" || true
  ddsperf_rate "$tmp/ddsperf_sub.txt" >> "$tmp/ddsperf"
  ratio "$(tail -1 "$tmp/signed")" "$(tail -1 "$tmp/plain")" >> "$tmp/ratio_signed"
  ratio "$(tail -1 "$tmp/encrypted")" "$(tail -1 "$tmp/plain")" >> "$tmp/ratio_encrypted"
  echo "round $round: plain $(tail -1 "$tmp/plain") signed $(tail -1 "$tmp/signed")" \
    "encrypted $(tail -1 "$tmp/encrypted") ddsperf $(tail -1 "$tmp/ddsperf") samples/s"
done
printf '%-48s %12s\n' "TransitionBatch (${bytes} B, reliable; medians)" "samples/s"
printf '%-48s %12s\n' "socnav_dds_perf, no security" "$(median < "$tmp/plain")"
printf '%-48s %12s\n' "socnav_dds_perf, signed (governance.p7s)" "$(median < "$tmp/signed")"
printf '%-48s %12s\n' "socnav_dds_perf, encrypted payloads" "$(median < "$tmp/encrypted")"
printf '%-48s %12s\n' "ddsperf pub | sub, no security" "$(median < "$tmp/ddsperf")"
printf 'figure: dds_security_signed_vs_plain_transitions %.2f x\n' "$(median < "$tmp/ratio_signed")"
printf 'figure: dds_security_encrypted_vs_plain_transitions %.2f x\n' \
  "$(median < "$tmp/ratio_encrypted")"

# The weights broadcast at the quickstart blob size, without and with (signed) security.
config=${CONFIG:-$root/deploy/configs/quickstart.textproto}
source "$root/deploy/lib.sh"
with_overlay "$config" "DDS Security (bench/security_cost.sh)" \
  "dds { security { directory: \"$tmp/ids\" } }" > "$tmp/secure.textproto"
CONFIG=$config bash "$root/bench/weights_broadcast.sh" "$build" | grep '^figure:' |
  sed 's/^figure: /figure: plain_/' | tee "$tmp/weights_plain.txt"
CONFIG=$tmp/secure.textproto bash "$root/bench/weights_broadcast.sh" "$build" | grep '^figure:' |
  sed 's/^figure: /figure: signed_/' | tee "$tmp/weights_signed.txt"
