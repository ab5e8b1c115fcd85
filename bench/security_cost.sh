#!/usr/bin/env bash
# What DDS Security by role costs, side by side in one run on loopback: TransitionBatch throughput
# between two processes (socnav_dds_perf pub as the actor role | sub as the replay role) without
# security, with signed submessages (governance.p7s) and with encrypted payloads
# (governance-encrypted.p7s), next to ddsperf (no security) at the same sample size; then the
# PolicyWeights broadcast (bench/weights_broadcast.sh: publish -> robot swapped in, next to
# ddsperf's ping-pong) three times: with no security and unsigned weights, with the run's Ed25519
# weights keys only (what every run now does without DDS Security: deploy/lib.sh signed_config)
# and under signed DDS Security (whose identities sign the weights too). Identities and keys are
# made for the run by deploy/security/make-identities.sh and make-weights-keys.sh in a
# temporary directory. Domains 194-197 and 155-157.
# With OUT, the results are written there to commit: summary.md (provenance from
# bench/provenance.sh and every table), rounds.csv (each round's samples/s and ratios) and
# weights-<plain|keys|signed>.txt (weights_broadcast.sh's whole output, its stderr included).
# usage: bench/security_cost.sh [BUILD_DIR]   (default build/release)
#   DUR=seconds per throughput run (3), ROUNDS=alternated rounds (3), SECS=weights run (12),
#   CONFIG=config for the weights (deploy/configs/quickstart.textproto), OUT=folder (none: print
#   only)
set -euo pipefail

# The command as given (the settings that change the figures, then the script), for provenance.
command_line=""
for var in OPENBLAS_NUM_THREADS DUR ROUNDS SECS CONFIG OUT; do
  [[ -z "${!var:-}" ]] || command_line+="$var=${!var} "
done
command_line+="bench/security_cost.sh${*:+ $*}"
build=${1:-build/release}
dur=${DUR:-3}
rounds=${ROUNDS:-3}
out=${OUT:-}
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
echo "round,plain,signed,encrypted,ddsperf,signed_vs_plain,encrypted_vs_plain" > "$tmp/rounds.csv"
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
  printf '%s,%s,%s,%s,%s,%s,%s\n' "$round" "$(tail -1 "$tmp/plain")" "$(tail -1 "$tmp/signed")" \
    "$(tail -1 "$tmp/encrypted")" "$(tail -1 "$tmp/ddsperf")" "$(tail -1 "$tmp/ratio_signed")" \
    "$(tail -1 "$tmp/ratio_encrypted")" >> "$tmp/rounds.csv"
done
{
  printf '%-48s %12s\n' "TransitionBatch (${bytes} B, reliable; medians)" "samples/s"
  printf '%-48s %12s\n' "socnav_dds_perf, no security" "$(median < "$tmp/plain")"
  printf '%-48s %12s\n' "socnav_dds_perf, signed (governance.p7s)" "$(median < "$tmp/signed")"
  printf '%-48s %12s\n' "socnav_dds_perf, encrypted payloads" "$(median < "$tmp/encrypted")"
  printf '%-48s %12s\n' "ddsperf pub | sub, no security" "$(median < "$tmp/ddsperf")"
  printf 'figure: dds_security_signed_vs_plain_transitions %.2f x\n' \
    "$(median < "$tmp/ratio_signed")"
  printf 'figure: dds_security_encrypted_vs_plain_transitions %.2f x\n' \
    "$(median < "$tmp/ratio_encrypted")"
} | tee "$tmp/transitions.txt"

# The weights broadcast at the quickstart blob size: unsigned without security, signed with the
# run's weights keys only, and under signed DDS Security. Each run's whole output is kept (its
# stderr too: Cyclone's warnings under security); the figure lines are printed with a prefix.
config=${CONFIG:-$root/deploy/configs/quickstart.textproto}
source "$root/deploy/lib.sh"
with_overlay "$config" "DDS Security (bench/security_cost.sh)" \
  "dds { security { directory: \"$tmp/ids\" } }" > "$tmp/secure.textproto"
signed_config "$config" "$tmp/keys" "bench/security_cost.sh" "$build" > "$tmp/keys.textproto" \
  2> "$tmp/keys.log" || { cat "$tmp/keys.log" >&2; exit 1; }
for setup in plain keys signed; do
  case $setup in
    plain) weights_config=$config ;;
    keys) weights_config=$tmp/keys.textproto ;;
    signed) weights_config=$tmp/secure.textproto ;;
  esac
  CONFIG=$weights_config bash "$root/bench/weights_broadcast.sh" "$build" \
    > "$tmp/weights-$setup.txt" 2>&1 ||
    { cat "$tmp/weights-$setup.txt" >&2; exit 1; }
  grep '^figure:' "$tmp/weights-$setup.txt" | sed "s/^figure: /figure: ${setup}_/"
done | tee "$tmp/weights-figures.txt"

[[ -n $out ]] || exit 0
mkdir -p "$out"
cp "$tmp/rounds.csv" "$tmp/weights-plain.txt" "$tmp/weights-keys.txt" "$tmp/weights-signed.txt" \
  "$out/"
{
  echo "# What DDS Security costs (loopback)"
  echo
  provenance "$build" "$command_line"
  echo
  echo "Identities (\`deploy/security/make-identities.sh\`) and weights keys"
  echo "(\`deploy/security/make-weights-keys.sh\`) made for the run in a temporary directory."
  echo
  echo "## Transitions: socnav_dds_perf pub | sub (actor -> replay roles), ddsperf beside it"
  echo
  echo "Medians over $rounds alternated rounds of $dur s; each round in \`rounds.csv\`."
  echo
  echo '```'
  cat "$tmp/transitions.txt"
  echo '```'
  echo
  echo "## Weights broadcast: bench/weights_broadcast.sh (learner -> robot roles)"
  echo
  echo "A robot at 10 Hz and at 100 Hz, a version published every second, medians and maxima over"
  echo "the versions. Each setup's whole output (also in \`weights-<setup>.txt\`; its figure lines are"
  echo "printed by this script with the setup as a prefix):"
  for setup in plain keys signed; do
    echo
    case $setup in
      plain) echo "### plain: no DDS Security, weights unsigned" ;;
      keys) echo "### keys: no DDS Security, weights signed with the run's Ed25519 keys (every run now)" ;;
      signed) echo "### signed: signed DDS Security, weights signed with its identities' keys" ;;
    esac
    echo
    echo '```'
    cat "$tmp/weights-$setup.txt"
    echo '```'
  done
} > "$out/summary.md"
echo "wrote $out/summary.md"
