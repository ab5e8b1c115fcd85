#!/usr/bin/env bash
# MultiHost.ActorsOnTwoHostsReachTheReplayAndWeightsReachThem: the multi-host DDS path (dds.peers
# and dds.interface, unicast discovery, multicast off) across three network-namespace hosts on
# 10.193.0.0/24 (tests/support/netns_hosts.sh): host 0 runs socnav-replay, socnav-learner and
# socnav-monitor, hosts 1 and 2 one socnav-actor each (actor ids 0 and 1), every process started
# directly (no launch.sh, so no DDS Security) with the command line deploy/lib.sh's
# process_command gives it, on DDS domain 193, with deploy/configs/smoke.textproto plus an
# overlay: the small networks and learner / replay settings of launch_test.cc's supervise test
# (and learner.eval_every 0: no last evaluation as the learner stops), launch_test.cc's 2 MB
# receive buffer and `dds { peers: [the three addresses] interface: "eth0" }`. Checks, with a
# deadline: each process runs in its host's namespace; the replay stored batches from both
# actors (the monitor, on host 0, sees the replay's watermarks cover two actors and each actor
# report an acknowledged_sequence of 1 or more: the replay's watermark for it reached its
# host); each actor logs "running policy version N" with N >= 2 (trained weights from the
# learner reached both hosts). Then every process must stop on SIGTERM with exit 0, the
# replay's last line counting the batches it stored, and no sanitizer report in any log. Every
# process it started is ended by PID and its namespaces deleted at exit; the temporary directory
# is removed when the test passes (unless SOCNAV_TEST_KEEP is set) and kept, logs printed, when
# it fails.
#
# Usage: tests/multihost/multihost_test.sh SOURCE_DIR BUILD_DIR
# Needs root (network namespaces, veths, a bridge): exit 77, skipped, without.
set -euo pipefail
export LC_NUMERIC=C

source_dir=$(readlink -f "${1:?usage: multihost_test.sh SOURCE_DIR BUILD_DIR}")
build_dir=$(readlink -f "${2:?usage: multihost_test.sh SOURCE_DIR BUILD_DIR}")
domain=193
# Seconds the hosts have to get there from the first start: about 10 s on two busy cores under
# AddressSanitizer. With three stops of at most netns_hosts_grace_s each after it, that stays
# within ctest's TIMEOUT of 240.
deadline_s=120
started=$SECONDS

say() { echo "multihost_test: $*"; }
die() {
  echo "multihost_test: FAIL: $*" >&2
  exit 1
}

# shellcheck source=deploy/lib.sh
source "$source_dir/deploy/lib.sh"
# shellcheck source=tests/support/netns_hosts.sh
source "$source_dir/tests/support/netns_hosts.sh"

declare -A binary=(
  [replay]="$build_dir/replay/socnav-replay"
  [learner]="$build_dir/learner/socnav-learner"
  [monitor]="$build_dir/monitor/socnav-monitor"
  [actor]="$build_dir/actors/socnav-actor"
)
for kind in "${!binary[@]}"; do
  [[ -x "${binary[$kind]}" ]] || die "socnav-$kind is not built: no executable ${binary[$kind]}"
done

tmp=$(mktemp -d "${TMPDIR:-/tmp}/socnav-multihost-test.XXXXXX")
run_dir="$tmp/run"
logs="$run_dir/logs"
mkdir -p "$logs"
passed=0
declare -A pid=()   # process name -> PID
declare -A host=()  # process name -> host index

cleanup() {
  local status=$? f
  set +e
  netns_hosts_down
  if [[ "$status" == 77 || ("$passed" == 1 && "$status" == 0) ]]; then
    [[ -n "${SOCNAV_TEST_KEEP:-}" ]] || rm -rf "$tmp"
  else
    echo "multihost_test: kept $tmp (logs: $logs)" >&2
    for f in "$logs"/*.log; do
      [[ -f "$f" ]] && { echo "---- $f (last 25 lines)"; tail -n 25 "$f"; } >&2
    done
  fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
netns_hosts_grace_s=20  # the learner writes a checkpoint as it stops

netns_hosts_up 3 "$domain" || {
  status=$?
  [[ "$status" != 77 ]] ||
    say "SKIPPED: cannot make network namespace hosts here (netns_hosts says why)"
  exit "$status"
}
addresses=("${netns_hosts_addresses[@]}")
say "hosts ${netns_hosts_names[*]} at ${addresses[*]}"

peers=$(printf '"%s", ' "${addresses[@]}")
config="$tmp/multihost.textproto"
with_overlay "$source_dir/deploy/configs/smoke.textproto" "multihost_test.sh: three hosts" "\
map { rows: 20 cols: 40 resolution_m: 0.2 frames: 4 dilation_px: 1 }
policy { conv_channels: [4, 8] trunk_hidden: 32 embed: 8 head_hidden: 16 }
td3 { batch_size: 8 }
learner { publish_every: 5 eval_every: 0 }
replay { min_size_to_sample: 64 }
mbpo { real_ratio: 1.0 }
dds { domain_id: $domain receive_buffer_mb: 2 peers: [${peers%, }] interface: \"eth0\" }
signing { key_directory: \"$tmp/keys\" }" \
  >"$config"
# The weights are signed on every run, as launch.sh would sign them.
bash "$source_dir/deploy/security/make-weights-keys.sh" "$tmp/keys"

# Starts process $1 (replay, learner, monitor or actor-N) in host $2, its output in logs/$1.log.
start() {
  local name=$1 kind=${1%%-*}
  process_command "${binary[$kind]}" "$name" "$config" "$run_dir"
  [[ "$kind" != monitor ]] || process_argv+=(--plain)
  echo "=== ${process_argv[*]}" >>"$logs/$name.log"
  netns_host_spawn "$2" "$logs/$name.log" "${process_argv[@]}"
  pid[$name]=$netns_spawned_pid
  host[$name]=$2
  say "started $name (pid ${pid[$name]}) in host $2 (${addresses[$2]})"
}

# Fails naming the first started process that is no longer running, with its exit status.
check_running() {
  local name p
  for name in "${!pid[@]}"; do
    p=${pid[$name]}
    kill -0 "$p" 2>/dev/null && continue
    netns_hosts_stop "$p"  # reaps it
    die "$name (pid $p) exited early: exit status ${netns_hosts_status[$p]}"
  done
}

# Waits until the command "${@:2}" succeeds, failing with "$1" when a process exits first or
# the deadline passes.
await() {
  local what=$1
  shift
  until "$@"; do
    check_running
    [[ $((SECONDS - started)) -lt "$deadline_s" ]] ||
      die "$what: not yet ${deadline_s} s after the start"
    sleep 0.5
  done
}

# The newest value of stat $3 of process $1 with role $2 in monitor.csv ("none" before one).
stat_value() {
  awk -F, -v p="$1" -v r="$2" -v n="$3" '$2 == p && $3 == r && $4 == n { v = $5 }
    END { print v == "" ? "none" : v }' "$run_dir/monitor.csv"
}

# True when the newest value of stat $3 of process $1 with role $2 is at least $4.
stat_at_least() {
  awk -F, -v p="$1" -v r="$2" -v n="$3" -v min="$4" '$2 == p && $3 == r && $4 == n { v = $5 }
    END { exit !(v != "" && v + 0 >= min) }' "$run_dir/monitor.csv"
}

# True once monitor.csv shows the replay with watermarks for two actors and each actor with an
# acknowledged sequence of 1 or more.
both_actors_acknowledged() {
  stat_at_least replay replay watermarks 2 &&
    stat_at_least actor-0 actor acknowledged_sequence 1 &&
    stat_at_least actor-1 actor acknowledged_sequence 1
}

# The highest N of the "running policy version N" lines in process $1's log (nothing: none).
policy_version() {
  grep -oE "running policy version [0-9]+" "$logs/$1.log" 2>/dev/null | grep -oE '[0-9]+$' |
    sort -n | tail -n 1 || true
}

both_actors_run_version_2() {
  [[ "$(policy_version actor-0)" -ge 2 && "$(policy_version actor-1)" -ge 2 ]] 2>/dev/null
}

replay_serves() { grep -q "serving on DDS domain $domain" "$logs/replay.log"; }
monitor_writes() { [[ -f "$run_dir/monitor.csv" ]]; }
actors_step() { grep -q "actor-0: 2 worlds" "$logs/actor-0.log" &&
  grep -q "actor-1: 2 worlds" "$logs/actor-1.log"; }

start replay 0
await "the replay serving on domain $domain" replay_serves
start monitor 0
await "the monitor writing monitor.csv" monitor_writes
start learner 0
start actor-0 1
start actor-1 2
await "both actors stepping" actors_step
for name in "${!pid[@]}"; do
  in=$(ip netns identify "${pid[$name]}")
  [[ "$in" == "${netns_hosts_names[${host[$name]}]}" ]] ||
    die "$name runs in namespace '$in', not ${netns_hosts_names[${host[$name]}]}"
done
say "every process up in its host after $((SECONDS - started)) s"

await "the replay storing batches of both actors" both_actors_acknowledged
say "replay watermarks $(stat_value replay replay watermarks), acknowledged sequences:" \
  "actor-0 $(stat_value actor-0 actor acknowledged_sequence)," \
  "actor-1 $(stat_value actor-1 actor acknowledged_sequence) after $((SECONDS - started)) s"
await "both actors running policy version 2 or later" both_actors_run_version_2
say "actor-0 runs policy version $(policy_version actor-0), actor-1 version" \
  "$(policy_version actor-1) after $((SECONDS - started)) s"

# Stop as launch.sh does: the actors and the learner, then the replay, the monitor last.
for group in "actor-0 actor-1 learner" replay monitor; do
  pids=()
  for name in $group; do pids+=("${pid[$name]}"); done
  netns_hosts_stop "${pids[@]}"
  for name in $group; do
    status=${netns_hosts_status[${pid[$name]}]}
    [[ "$status" == 0 ]] || die "$name (pid ${pid[$name]}) stopped with exit status $status"
  done
done
stored=$(grep -oE "stopped: [0-9]+ batches stored" "$logs/replay.log" | grep -oE '[0-9]+' || true)
[[ "${stored:-0}" -ge 2 ]] || die "the replay's last line counts ${stored:-no} stored batches"
bad=$(grep -l -e "ERROR: AddressSanitizer" -e "runtime error:" "$logs"/*.log || true)
[[ -z "$bad" ]] || die "sanitizer reports in: $bad"
passed=1
say "PASS in $((SECONDS - started)) s (the replay stored $stored batches)"
