#!/usr/bin/env bash
# Transitions/s into the replay over the multi-host DDS path against all on one host. Multi-host:
# ACTORS socnav-actor processes on two network-namespace hosts (tests/support/netns_hosts.sh;
# actor i on host 1 + i % 2), socnav-replay and socnav-monitor on a third, over veths and a
# bridge with `dds { peers: [the three addresses] interface: "eth0" }`. One host: the same
# processes all in one namespace with the loopback config (no peers). Both read CONFIG plus
# `mbpo { schedule: FREE_RUNNING }` (no learner runs: under the quickstart preset's STRICT the
# replay would hold inserts back for one) on DDS domain 199, without DDS Security, each process
# started with deploy/lib.sh's process_command. Each setup runs DURATION seconds from the actors'
# start; the rate is the mean of the replay's once-a-second inserts_per_s stat (socnav-monitor's
# monitor.csv, the monitor in the replay's host) over the second half of the time the actors
# reported stats. Prints both rates, their ratio and `figure:` lines, and writes, to commit,
# OUT/summary.md (provenance from bench/provenance.sh and the table) and per setup
# OUT/<multihost|onehost>/ with monitor-extract.csv (the monitor.csv rows the rate is computed
# from), config.textproto and the first and last lines of each process's log; the run
# directories (whole logs, monitor.csv) stay in runs/multihost-throughput-*.
# usage: bench/multihost_throughput.sh [BUILD_DIR]   (default build/release)
#   ACTORS=actor processes (2), DURATION=seconds per setup (60),
#   CONFIG=config (deploy/configs/quickstart.textproto), OUT=folder (docs/results/multihost);
#   relative paths are taken from the checkout's root
# Needs root (network namespaces, veths, a bridge); exits 77 without, saying why.
set -euo pipefail
export LC_NUMERIC=C
command_line=""
for var in OPENBLAS_NUM_THREADS ACTORS DURATION CONFIG OUT; do
  [[ -z "${!var:-}" ]] || command_line+="$var=${!var} "
done
command_line+="bench/multihost_throughput.sh${*:+ $*}"
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
# shellcheck source=bench/provenance.sh
source bench/provenance.sh
# shellcheck source=tests/support/netns_hosts.sh
source tests/support/netns_hosts.sh
trap netns_hosts_down EXIT

build=${1:-build/release}
actors=${ACTORS:-2}
duration=${DURATION:-60}
config=${CONFIG:-deploy/configs/quickstart.textproto}
out=${OUT:-docs/results/multihost}
domain=199
[[ "$actors" =~ ^[1-9][0-9]*$ ]] || { echo "ACTORS must be a whole number >= 1" >&2; exit 2; }
[[ "$duration" =~ ^[1-9][0-9]*$ ]] || { echo "DURATION must be whole seconds >= 1" >&2; exit 2; }
declare -A binary=(
  [replay]="$build/replay/socnav-replay"
  [monitor]="$build/monitor/socnav-monitor"
  [actor]="$build/actors/socnav-actor"
)
for kind in "${!binary[@]}"; do
  [[ -x "${binary[$kind]}" ]] || {
    echo "missing ${binary[$kind]}: build socnav-$kind" >&2
    exit 1
  }
done

netns_hosts_up 3 "$domain" || exit
addresses=("${netns_hosts_addresses[@]}")
peers=$(printf '"%s", ' "${addresses[@]}")
runs="$(run_dir_name multihost-throughput)"

# Starts process $1 (replay, monitor or actor-N) in host $2 of setup directory $3, with its
# config.textproto, its output in $3/logs/$1.log; adds its PID to `started`.
start() {
  local name=$1 kind=${1%%-*} dir=$3
  process_command "$(readlink -f "${binary[$kind]}")" "$name" "$dir/config.textproto" "$dir"
  [[ "$kind" != monitor ]] || process_argv+=(--plain)
  netns_host_spawn "$2" "$dir/logs/$name.log" "${process_argv[@]}"
  started+=("$netns_spawned_pid")
}

# Waits up to 120 s for the command "${@:3}"; exits saying "$2" did not happen when it does not
# or when the process just started, named $1, exits first (its log's last lines printed).
await() {
  local name=$1 what=$2 i
  shift 2
  for ((i = 0; i < 1200; ++i)); do
    "$@" && return 0
    if ! kill -0 "${started[-1]}" 2>/dev/null; then
      echo "multihost_throughput: $name exited before $what; $dir/logs/$name.log ends:" >&2
      tail -n 5 "$dir/logs/$name.log" >&2
      exit 1
    fi
    sleep 0.1
  done
  echo "multihost_throughput: no $what within 120 s; see $dir/logs" >&2
  exit 1
}

# Runs setup $1 (multihost or onehost): the replay and the monitor in host 0, the actors in
# hosts 1 and 2 (multihost) or host 0 (onehost), for DURATION s; sets rate to the replay's mean
# inserts/s over the second half. (Not in $(...): the PIDs it records must stay in this shell.)
run_setup() {
  local setup=$1 dds i host
  dir="$(readlink -m "$runs/$setup")"
  mkdir -p "$dir/logs"
  dds="dds { domain_id: $domain }"
  [[ "$setup" == onehost ]] ||
    dds="dds { domain_id: $domain peers: [${peers%, }] interface: \"eth0\" }"
  with_overlay "$config" "bench/multihost_throughput.sh ($setup)" \
    "mbpo { schedule: FREE_RUNNING }
$dds" >"$dir/unsigned.textproto"
  # The actors take weights, so they need the run's keys (signed on every run, as in launch.sh).
  signed_config "$dir/unsigned.textproto" "$dir/keys" "bench/multihost_throughput.sh" "$build" \
    >"$dir/config.textproto"
  started=()
  start replay 0 "$dir"
  await replay "serving" grep -qs "serving on DDS domain $domain" "$dir/logs/replay.log"
  start monitor 0 "$dir"
  await monitor "writing monitor.csv" test -f "$dir/monitor.csv"
  for ((i = 0; i < actors; ++i)); do
    host=$((1 + i % 2))
    [[ "$setup" == multihost ]] || host=0
    start "actor-$i" "$host" "$dir"
  done
  sleep "$duration"
  # The actors first, then the replay, the monitor last.
  netns_hosts_stop "${started[@]:2}"
  netns_hosts_stop "${started[0]}"
  netns_hosts_stop "${started[1]}"
  # The rows the rate is computed from, to commit beside the summary: the replay's inserts_per_s,
  # the actors' env_steps, and the actor rows at the earliest and latest time any actor reported
  # (the window's ends), so the rate from this extract is the rate from the whole monitor.csv.
  awk -F, '
    NR == FNR { if (FNR > 1 && $3 == "actor") { t = $1 + 0; if (lo == "" || t < lo) lo = t; if (hi == "" || t > hi) hi = t }; next }
    FNR == 1 { print; next }
    ($2 == "replay" && $4 == "inserts_per_s") || ($3 == "actor" && $4 == "env_steps") { print; next }
    $3 == "actor" && !first && $1 + 0 == lo { print; first = 1; next }
    $3 == "actor" && !last && $1 + 0 == hi { print; last = 1 }' \
    "$dir/monitor.csv" "$dir/monitor.csv" >"$dir/monitor-extract.csv"
  rate=$(awk -F, '
    NR > 1 && $3 == "actor" { t = $1 + 0; if (!a0 || t < a0) a0 = t; if (t > a1) a1 = t }
    NR > 1 && $2 == "replay" && $4 == "inserts_per_s" { n++; at[n] = $1 + 0; v[n] = $5 + 0 }
    END {
      from = a0 + (a1 - a0) / 2
      for (i = 1; i <= n; i++) if (at[i] >= from && at[i] <= a1) { s += v[i]; k++ }
      printf "%.1f\n", k ? s / k : 0
    }' "$dir/monitor-extract.csv")
}

# Copies setup $1's results small enough to commit to $out/$1: monitor-extract.csv, the config
# and, per process, the first and last lines of its log (its version line first; how it ended).
keep_setup() {
  local setup=$1 log name
  mkdir -p "$out/$setup"
  cp "$runs/$setup/monitor-extract.csv" "$runs/$setup/config.textproto" "$out/$setup/"
  for log in "$runs/$setup"/logs/*.log; do
    name=$(basename "$log" .log)
    if (($(wc -l <"$log") > 20)); then
      { head -n 10 "$log"; echo "[... $(($(wc -l <"$log") - 20)) lines ...]"; tail -n 10 "$log"; }
    else
      cat "$log"
    fi >"$out/$setup/$name.log"
  done
}

dir=""
rate=""
started=()
run_setup multihost
multi=$rate
run_setup onehost
one=$rate
for rate in "$multi" "$one"; do
  awk -v r="$rate" 'BEGIN { exit !(r > 0) }' || {
    echo "multihost_throughput: no inserts in a setup (multi-host $multi, one host $one);" \
      "see $runs/*/logs" >&2
    exit 1
  }
done
vs=$(awk -v a="$multi" -v b="$one" 'BEGIN { printf "%.3f\n", a / b }')
table="| setup | replay inserts/s (mean, second half) |
|---|---|
| $actors actors on 2 namespace hosts, replay on a third (dds.peers, eth0 over a bridge) | $multi |
| all on one host (loopback config) | $one |
| multi-host / one host | **$vs ×** |"
printf '%-56s %12s\n' "setup ($actors actors, ${duration} s each)" "inserts/s"
printf '%-56s %12s\n' "multi-host (actors on 2 hosts, replay on a third)" "$multi"
printf '%-56s %12s\n' "one host (loopback)" "$one"
printf '%-56s %12s\n' "multi-host / one host" "$vs"
echo "figure: multihost_${actors}_actors inserts_per_s=$multi"
echo "figure: onehost_${actors}_actors inserts_per_s=$one"
echo "figure: multihost_vs_onehost_inserts $vs x"

mkdir -p "$out"
keep_setup multihost
keep_setup onehost
cat >"$out/summary.md" <<EOF
# Transitions into the replay: multi-host DDS path vs one host

$(provenance "$build" "$command_line")

Build \`$build\`, config \`$config\` + \`mbpo { schedule: FREE_RUNNING }\`, DDS domain $domain, no
DDS Security (weights signed with the run's keys).
Multi-host: network namespaces as hosts (\`tests/support/netns_hosts.sh\`), the replay and the
monitor on ${addresses[0]}, the actors on ${addresses[1]} and ${addresses[2]}
(\`dds { peers: [...] interface: "eth0" }\`, veths joined by a bridge); one host: every process
in one namespace with the loopback config. $duration s each; the rate is the mean of the
replay's \`inserts_per_s\` over the second half of the actors' time, computed from
\`<setup>/monitor-extract.csv\` here (the monitor.csv rows it reads); beside it each setup's
config and the first and last lines of each process's log. The whole runs: \`$runs\`.

$table
EOF
echo "wrote $out/summary.md"
