#!/usr/bin/env bash
# Starts a local socnav cluster from one config on one DDS domain: socnav-replay, N socnav-actor
# processes and socnav-monitor, plus socnav-learner, socnav-modelserver and socnav-robot when asked.
#
# Usage: deploy/launch.sh [--config F] [--method NAME] [--actors N] [--learner] [--modelserver]
#          [--robot] [--all] [--build-dir D] [--run-dir D] [--duration-s S] [--domain N]
#          [--no-monitor] [--max-restarts K] [--grace-s S] [--hang-timeout-s S] [--secure [DIR]]
#          [--insecure] [--dry-run]
#
# --method NAME picks one of the paper's methods on top of --config (the base preset): ours,
# ours-wo-1, ours-wo-20, fdmca or mnds, from deploy/configs/methods/NAME.textproto. The run's
# config.textproto is then the base text, a "# socnav-overlay" line and the method's text, which
# common::LoadConfig merges (the method's fields override the base's). A model-free method (its
# file says "# launch: no-modelserver") runs without socnav-modelserver, even with --all.
# --secure runs every process with DDS Security by role (docs/security.md): with DIR, the
# identities deploy/security/make-identities.sh made there; without, it makes them once in the
# run directory's identities/ (kept for a relaunch). The run's config gets a
# "dds { security { directory: ... } }" overlay. A config with dds.peers (several hosts) and no
# dds.security.directory turns --secure on by itself; --insecure keeps it off.
# Weights and checkpoints are signed on every run, secured or not: a config that names no
# signing.key_directory (and no dds.security.directory) gets the run directory's keys/ (made by
# deploy/security/make-weights-keys.sh, private keys 0600, kept for a relaunch) as an overlay.
# --dry-run writes the run directory's config.textproto, prints what would start and exits 0.
#
# The run directory gets config.textproto (the config every process reads), logs/<process>.log,
# logs/launch.log, the monitor's monitor.csv and episodes.csv, the replay's segment log and `pids`
# ("<process> <pid>" per start, restarts appended; the first line is launch.sh itself). The
# replay starts first and must serve (its log recovered) before the monitor starts, and the
# monitor must have opened its CSVs before the rest start. The monitor's table goes to this
# terminal; with --no-monitor or without a terminal it is written (--plain) to logs/monitor.log.
# A crashed process (any of them) is restarted, at most --max-restarts times each, 1 s, 2 s, ...
# later: the replay recovers its log and the actors send again what it had not acknowledged; the
# learner resumes from its newest checkpoint (policy versions keep increasing) and the model
# server reloads its ensemble. A hung process (one whose once-a-second stats the monitor has not
# seen for --hang-timeout-s, default 30, 0: off; the monitor shows it STALE after 2 s) is
# SIGKILLed and restarted the same way. A process that fails to start, exits 2 (bad config) or 3
# (no DDS domain), or dies with no restarts left stops the cluster, and launch.sh exits non-zero
# naming it (2 or 3 for those exits; else 1). --run-dir naming a directory of an earlier launch
# continues that run the same way: its replay log, checkpoints and ensemble are reused.
# --duration-s (0: until Ctrl-C), Ctrl-C / SIGTERM and a learner that finished (exit 0 at
# learner.max_updates or max_env_steps) stop everything: SIGTERM to each child by PID (actors,
# learner, modelserver and robot first, then the replay, the monitor last), SIGKILL to what is
# left after --grace-s. Exit status 0 after such a stop.
set -euo pipefail
export LC_NUMERIC=C  # $EPOCHREALTIME with a '.'

root="$(dirname "$(readlink -f "$0")")/.."
root="$(readlink -f "$root")"
# shellcheck source=deploy/lib.sh
source "$root/deploy/lib.sh"

config="$root/deploy/configs/quickstart.textproto"
build_dir="$root/build/release"
run_dir=""
actors=2
duration_s=0
domain=""
with_learner=0
with_modelserver=0
with_robot=0
monitor_on_terminal=1
method=""
dry_run=0
secure=0
insecure=0
identities=""
max_restarts=3
grace_s=10
hang_timeout_s=30
ready_timeout_s=60

usage() {
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
}

# Prints a command-line error and exits 2.
bad_usage() {
  echo "launch.sh: $*" >&2
  echo "run 'deploy/launch.sh --help' for the options" >&2
  exit 2
}

# The value of option $1 given as $2; exits 2 when it is missing.
need_value() {
  [[ $# -ge 2 && -n "$2" ]] || bad_usage "$1 needs a value"
  printf '%s' "$2"
}

while [[ $# -gt 0 ]]; do
  case "$1" in
    --config) config="$(need_value "$@")"; shift 2 ;;
    --method) method="$(need_value "$@")"; shift 2 ;;
    --actors) actors="$(need_value "$@")"; shift 2 ;;
    --build-dir) build_dir="$(need_value "$@")"; shift 2 ;;
    --run-dir) run_dir="$(need_value "$@")"; shift 2 ;;
    --duration-s) duration_s="$(need_value "$@")"; shift 2 ;;
    --domain) domain="$(need_value "$@")"; shift 2 ;;
    --max-restarts) max_restarts="$(need_value "$@")"; shift 2 ;;
    --grace-s) grace_s="$(need_value "$@")"; shift 2 ;;
    --hang-timeout-s) hang_timeout_s="$(need_value "$@")"; shift 2 ;;
    --learner) with_learner=1; shift ;;
    --modelserver) with_modelserver=1; shift ;;
    --robot) with_robot=1; shift ;;
    --all) with_learner=1; with_modelserver=1; with_robot=1; shift ;;
    --no-monitor) monitor_on_terminal=0; shift ;;
    --dry-run) dry_run=1; shift ;;
    --secure)
      secure=1
      if [[ $# -ge 2 && "$2" != --* ]]; then identities="$2"; shift; fi
      shift ;;
    --insecure) insecure=1; shift ;;
    -h | --help) usage; exit 0 ;;
    *) bad_usage "unknown option '$1'" ;;
  esac
done

[[ "$actors" =~ ^[0-9]+$ && "$actors" -ge 1 && "$actors" -le 256 ]] ||
  bad_usage "--actors must be a whole number from 1 to 256, not '$actors'"
[[ "$duration_s" =~ ^[0-9]+([.][0-9]+)?$ ]] ||
  bad_usage "--duration-s must be a number of seconds (0: until Ctrl-C), not '$duration_s'"
[[ -z "$domain" || ("$domain" =~ ^[0-9]+$ && "$domain" -le 232) ]] ||
  bad_usage "--domain must be a DDS domain id from 0 to 232, not '$domain'"
[[ "$max_restarts" =~ ^[0-9]+$ ]] || bad_usage "--max-restarts must be a whole number"
[[ "$hang_timeout_s" =~ ^[0-9]+$ ]] ||
  bad_usage "--hang-timeout-s must be a whole number of seconds (0: off), not '$hang_timeout_s'"
[[ "$grace_s" =~ ^[0-9]+$ && "$grace_s" -ge 1 ]] ||
  bad_usage "--grace-s must be a whole number of seconds, at least 1"
[[ -f "$config" ]] || bad_usage "no config file '$config'"
[[ -t 1 ]] || monitor_on_terminal=0

config="$(readlink -f "$config")"
overlay=""
if [[ -n "$method" ]]; then
  overlay="$root/deploy/configs/methods/$method.textproto"
  if [[ ! "$method" =~ ^[A-Za-z0-9_-]+$ || ! -f "$overlay" ]]; then
    known="$(find "$root/deploy/configs/methods" -name '*.textproto' -printf '%f\n' |
      sed 's/[.]textproto$//' | sort | tr '\n' ' ')"
    bad_usage "unknown --method '$method' (one of: ${known% })"
  fi
  if grep -q '^# launch: no-modelserver' "$overlay" && [[ "$with_modelserver" == 1 ]]; then
    echo "launch: --method $method is model-free: socnav-modelserver is left out"
    with_modelserver=0
  fi
fi
build_dir="$(readlink -m "$build_dir")"

# The binary of each process kind.
declare -A binary=(
  [replay]="$build_dir/replay/socnav-replay"
  [actor]="$build_dir/actors/socnav-actor"
  [monitor]="$build_dir/monitor/socnav-monitor"
  [learner]="$build_dir/learner/socnav-learner"
  [modelserver]="$build_dir/modelserver/socnav-modelserver"
  [robot]="$build_dir/actors/socnav-robot"
)
kinds=(replay actor monitor)
[[ "$with_learner" == 1 ]] && kinds+=(learner)
[[ "$with_modelserver" == 1 ]] && kinds+=(modelserver)
[[ "$with_robot" == 1 ]] && kinds+=(robot)
for kind in "${kinds[@]}"; do
  bin="${binary[$kind]}"
  if [[ "$dry_run" == 0 && ! -x "$bin" ]]; then
    echo "launch.sh: socnav-$kind is not built: no executable $bin" >&2
    echo "launch.sh: build it with: cmake --build $build_dir --target socnav-$kind" >&2
    exit 1
  fi
done

# Prints field $2 of config $1 (socnav-config, which must be built: it is needed only without
# --run-dir and for the multi-host check below).
config_field() {
  local tool="$build_dir/common/socnav-config"
  if [[ ! -x "$tool" ]]; then
    echo "launch.sh: socnav-config is not built: no executable $tool" >&2
    echo "launch.sh: build it with: cmake --build $build_dir --target socnav-config" >&2
    exit 1
  fi
  "$tool" --config "$1" --print-field "$2"
}

# Without --run-dir: runs/<run.name of the config (its default when unset)>[-<method>]-<UTC time>.
if [[ -z "$run_dir" ]]; then
  run_name="$(config_field "$config" run.name)"
  [[ -z "$method" ]] || run_name="$run_name-$method"
  run_name="${run_name//[^A-Za-z0-9._-]/_}"
  run_dir="$root/$(run_dir_name "$run_name")"
fi
run_dir="$(readlink -m "$run_dir")"
logs="$run_dir/logs"
mkdir -p "$logs"
run_config="$run_dir/config.textproto"
if [[ -z "$overlay" ]]; then
  cp "$config" "$run_config"
else
  with_overlay "$config" \
    "deploy/configs/methods/$method.textproto (launch.sh --method $method)" "$(cat "$overlay")" \
    >"$run_config"
fi
[[ "$secure" == 0 || "$insecure" == 0 ]] || bad_usage "--secure and --insecure contradict each other"
# Several hosts: DDS Security unless --insecure (a config naming its identities keeps them).
if [[ "$secure" == 0 && "$insecure" == 0 ]]; then
  peers="$(config_field "$run_config" dds.peers)"
  security_dir="$(config_field "$run_config" dds.security.directory)"
  if [[ -n "$peers" && -z "$security_dir" ]]; then
    echo "launch.sh: dds.peers names other hosts: DDS Security on (--insecure runs without)" >&2
    secure=1
  fi
fi
if [[ "$secure" == 1 ]]; then
  if [[ -z "$identities" ]]; then
    identities="$run_dir/identities"
    ensure_identities "$identities" "$logs/launch.log" || {
      echo "launch.sh: deploy/security/make-identities.sh failed; see $logs/launch.log" >&2
      exit 1
    }
  fi
  identities="$(readlink -m "$identities")"
  [[ -f "$identities/ca.pem" ]] ||
    bad_usage "--secure $identities: no ca.pem there (make it with deploy/security/make-identities.sh)"
  secured="$(secure_config "$run_config" "$identities" "launch.sh --secure")"
  printf '%s\n' "$secured" >"$run_config"
fi
# Weights are signed on every run: with the run's own key pair in keys/ (kept for a relaunch)
# unless the config names a key directory or DDS Security's identities (which hold theirs).
config_field "$run_config" signing.key_directory >/dev/null  # says so when socnav-config is missing
signed="$(signed_config "$run_config" "$run_dir/keys" "launch.sh" "$build_dir")"
printf '%s\n' "$signed" >"$run_config"
echo "launch $$" >"$run_dir/pids"
# launch.sh's own messages go to fd 3 (the original stderr) and logs/launch.log; what bash itself
# reports (such as a child "Killed" by a signal) goes to logs/launch.log only.
exec 3>&2 2>>"$logs/launch.log"

domain_args=()
[[ -z "$domain" ]] || domain_args=(--domain "$domain")

# Appends a timestamped line to logs/launch.log and prints it on launch.sh's stderr.
say() {
  local line
  line="launch: $*"
  printf '%s %s\n' "$(date -u +%H:%M:%S)" "$line" >>"$logs/launch.log"
  echo "$line" >&3
}

# Sets now_ms to the wall clock in milliseconds.
now_ms=0
tick() {
  local us="${EPOCHREALTIME/./}"
  now_ms=$((10#$us / 1000))
}

# "exit status N" or "killed by signal N" for a wait status.
describe_status() {
  if [[ "$1" -gt 128 ]]; then
    echo "killed by signal $(($1 - 128))"
  else
    echo "exit status $1"
  fi
}

declare -A pid=()          # process name -> PID ("" while an actor waits for its restart)
declare -A restarts=()     # actor name -> restarts so far
declare -A restart_due=()  # actor name -> when to restart it (ms)
declare -A started_ms=()   # process name -> when it was last started (ms)
declare -A published=()    # process name -> 1 once its stats since that start were seen
names=()                   # every process name, in start order

# Starts process $1 (replay, monitor, actor-<id>, learner, modelserver or robot) in a session of
# its own, so a Ctrl-C at the terminal reaches only launch.sh, which stops the children in order.
start() {
  local name="$1" kind="${1%%-*}" log="$logs/$1.log"
  process_command "${binary[$kind]}" "$name" "$run_config" "$run_dir"
  local argv=("${process_argv[@]}" "${domain_args[@]}")
  echo "=== $(date -u +%Y-%m-%dT%H:%M:%SZ) ${argv[*]}" >>"$log"
  # SOCNAV_RESTARTS: the process reports it in its stats (the monitor's RESTARTS column).
  export SOCNAV_RESTARTS="${restarts[$name]:-0}"
  if [[ "$kind" == monitor && "$monitor_on_terminal" == 1 ]]; then
    setsid "${argv[@]}" 2>>"$log" 3>&- &
  elif [[ "$kind" == monitor ]]; then
    setsid "${argv[@]}" --plain >>"$log" 2>&1 3>&- &
  else
    setsid "${argv[@]}" >>"$log" 2>&1 3>&- &
  fi
  pid[$name]=$!
  tick
  started_ms[$name]=$now_ms
  unset "published[$name]"
  echo "$name $!" >>"$run_dir/pids"
}

# SIGKILLs every process (the supervision then restarts it) whose stats the monitor's liveness
# file says are older than --hang-timeout-s after it had published since its start, or that has
# published nothing 4 x that long after its start; and the monitor when its liveness file is
# that old. A stopped (SIGSTOP) or hung process stops publishing its once-a-second stats; the
# monitor marks it STALE after 2 s.
kill_hung() {
  local name age age_ms p file="$run_dir/liveness" limit_ms=$((hang_timeout_s * 1000))
  [[ "$hang_timeout_s" != 0 && -f "$file" ]] || return 0
  tick
  p="${pid[monitor]:-}"
  if [[ -n "$p" ]] && ((now_ms - ${started_ms[monitor]:-$now_ms} > limit_ms)) &&
    (($(date +%s) - $(stat -c %Y "$file") > hang_timeout_s)); then
    say "monitor (pid $p) hung: its liveness file is older than ${hang_timeout_s} s; SIGKILL"
    kill -KILL "$p" 2>/dev/null || true
    return 0
  fi
  while read -r name age; do
    [[ "$name" != "#" && "$name" != monitor ]] || continue
    p="${pid[$name]:-}"
    [[ -n "$p" && "$age" =~ ^([0-9]+)[.]([0-9]) ]] || continue
    age_ms=$((10#${BASH_REMATCH[1]} * 1000 + 10#${BASH_REMATCH[2]} * 100))
    # Stats younger than the process: this run of it has published (an older run's stats stay
    # listed until then, and a slow start is not a hang).
    ((age_ms >= now_ms - ${started_ms[$name]:-$now_ms})) || published[$name]=1
    if [[ -n "${published[$name]:-}" ]] && ((age_ms >= limit_ms)); then
      say "$name (pid $p) hung: no stats for $age s (--hang-timeout-s $hang_timeout_s); SIGKILL"
      kill -KILL "$p" 2>/dev/null || true
    fi
  done <"$file"
  # One that has not published at all within 4 x the timeout of its start hung while starting.
  for name in "${names[@]}"; do
    p="${pid[$name]:-}"
    [[ -n "$p" && "$name" != monitor && -z "${published[$name]:-}" ]] || continue
    if ((now_ms - ${started_ms[$name]:-$now_ms} > 4 * limit_ms)); then
      say "$name (pid $p) hung: no stats $((4 * hang_timeout_s)) s after its start; SIGKILL"
      kill -KILL "$p" 2>/dev/null || true
    fi
  done
}

# Sends SIGTERM to the running processes named in $@, waits up to --grace-s for them to exit,
# then SIGKILLs the rest; reaps them all and logs how each ended.
stop_group() {
  local name p status deadline alive
  for name in "$@"; do
    p="${pid[$name]:-}"
    [[ -z "$p" ]] || kill -TERM "$p" 2>/dev/null || true
  done
  tick
  deadline=$((now_ms + grace_s * 1000))
  while :; do
    alive=()
    for name in "$@"; do
      p="${pid[$name]:-}"
      [[ -n "$p" ]] && kill -0 "$p" 2>/dev/null && alive+=("$name")
    done
    [[ ${#alive[@]} -gt 0 ]] || break
    tick
    if [[ "$now_ms" -ge "$deadline" ]]; then
      for name in "${alive[@]}"; do
        say "$name (pid ${pid[$name]}) still running after ${grace_s} s; sending SIGKILL"
        kill -KILL "${pid[$name]}" 2>/dev/null || true
      done
    fi
    sleep 0.1
  done
  for name in "$@"; do
    p="${pid[$name]:-}"
    [[ -n "$p" ]] || continue
    status=0
    wait "$p" 2>/dev/null || status=$?
    say "$name (pid $p) stopped: $(describe_status "$status")"
    pid[$name]=""
  done
}

# Stops every process: producers and consumers first, then the replay, the monitor last.
stop_all() {
  local name first=()
  for name in "${names[@]}"; do
    [[ "$name" == replay || "$name" == monitor ]] || first+=("$name")
  done
  [[ ${#first[@]} -eq 0 ]] || stop_group "${first[@]}"
  stop_group replay
  stop_group monitor
}

stop_reason=""
trap 'stop_reason="${stop_reason:-SIGINT}"' INT
trap 'stop_reason="${stop_reason:-SIGTERM}"' TERM

failed=""
failed_status=0
# Records that process $1 failed with wait status $2 because of "$3"; the cluster then stops.
fail() {
  failed="$1"
  failed_status="$2"
  say "FAILED: $3; see $logs/$1.log"
  if [[ -s "$logs/$1.log" ]]; then
    tail -n 5 "$logs/$1.log" | sed 's/^/  | /' >&3
  fi
}

# Finishes: stops everything and exits with the status the header describes.
finish() {
  stop_all
  if [[ -n "$failed" ]]; then
    say "cluster stopped because $failed failed; logs in $logs"
    case "$failed_status" in
      2 | 3) exit "$failed_status" ;;
      *) exit 1 ;;
    esac
  fi
  say "cluster stopped ($stop_reason); results in $run_dir"
  exit 0
}

actor_names=()
for ((i = 0; i < actors; ++i)); do actor_names+=("actor-$i"); done
names=(replay monitor)
[[ "$with_learner" == 1 ]] && names+=(learner)
[[ "$with_modelserver" == 1 ]] && names+=(modelserver)
names+=("${actor_names[@]}")
[[ "$with_robot" == 1 ]] && names+=(robot)

echo "launch: config $config${method:+ + method $method}, DDS domain ${domain:-from the config}"
if [[ "$dry_run" == 1 ]]; then
  echo "launch: --dry-run: would start ${names[*]}; wrote $run_config"
  exit 0
fi
echo "launch: starting ${names[*]} from $build_dir"
if [[ "$duration_s" =~ ^0*([.]0*)?$ ]]; then
  echo "launch: running until Ctrl-C or SIGTERM (pid $$)"
else
  echo "launch: running for $duration_s s (Ctrl-C or SIGTERM to stop sooner; pid $$)"
fi
echo "launch: results in $run_dir (config.textproto, logs/, monitor.csv, episodes.csv, pids)"

# Starts process $1 and waits until the command "${@:2}" succeeds: the process is ready. Fails the
# launch (and finishes) when it exits first or is not ready within ready_timeout_s.
start_and_await() {
  local name="$1" status deadline
  shift
  start "$name"
  tick
  deadline=$((now_ms + ready_timeout_s * 1000))
  until "$@"; do
    if ! kill -0 "${pid[$name]}" 2>/dev/null; then
      status=0
      wait "${pid[$name]}" 2>/dev/null || status=$?
      pid[$name]=""
      fail "$name" "$status" "$name could not start ($(describe_status "$status"))"
      finish
    fi
    tick
    if [[ "$now_ms" -ge "$deadline" ]]; then
      fail "$name" 1 "$name was not ready after ${ready_timeout_s} s"
      finish
    fi
    [[ -z "$stop_reason" ]] || finish
    sleep 0.1
  done
  say "$name (pid ${pid[$name]}) ready"
}

# The replay first (it recovers its log, then serves: a new "serving" line, since an earlier
# launch on this run directory wrote some), then the monitor (it has opened its CSVs), so that
# both see everything the others do.
serving_before="$(serving_lines "$logs/replay.log")"
start_and_await replay replay_serves "$logs/replay.log" "$serving_before"
start_and_await monitor test -e "$run_dir/monitor.csv"
for name in "${names[@]}"; do
  [[ "$name" == replay || "$name" == monitor ]] || start "$name"
done
say "started ${names[*]}; pids in $run_dir/pids"

# --duration-s in milliseconds (0: no limit).
duration_whole="${duration_s%%.*}"
duration_frac="000"
[[ "$duration_s" != *.* ]] || duration_frac="${duration_s#*.}000"
duration_ms=$((10#$duration_whole * 1000 + 10#${duration_frac:0:3}))
tick
end_ms=0
[[ "$duration_ms" == 0 ]] || end_ms=$((now_ms + duration_ms))

# Supervision: restarts crashed (and hung) processes, stops on a failure, the duration or a
# signal.
next_hang_check_ms=0
while [[ -z "$stop_reason" && -z "$failed" ]]; do
  tick
  if [[ "$now_ms" -ge "$next_hang_check_ms" ]]; then
    kill_hung
    next_hang_check_ms=$((now_ms + 1000))
  fi
  if [[ "$end_ms" -gt 0 && "$now_ms" -ge "$end_ms" ]]; then
    stop_reason="--duration-s $duration_s reached"
    break
  fi
  for name in "${names[@]}"; do
    p="${pid[$name]:-}"
    if [[ -z "$p" ]]; then
      if [[ -n "${restart_due[$name]:-}" && "$now_ms" -ge "${restart_due[$name]}" ]]; then
        unset "restart_due[$name]"
        start "$name"
        say "$name restarted (pid ${pid[$name]})"
      fi
      continue
    fi
    kill -0 "$p" 2>/dev/null && continue
    status=0
    wait "$p" 2>/dev/null || status=$?
    pid[$name]=""
    how="$(describe_status "$status")"
    if [[ "$name" == learner && "$status" == 0 ]]; then
      say "learner (pid $p) finished (learner.max_updates or max_env_steps reached)"
      stop_reason="the learner finished"
      break
    fi
    if [[ "$status" == 2 || "$status" == 3 ]]; then
      fail "$name" "$status" "$name (pid $p) could not start: $how"
      break
    fi
    n=$((${restarts[$name]:-0} + 1))
    if [[ "$n" -gt "$max_restarts" ]]; then
      fail "$name" "$status" \
        "$name (pid $p) died: $how; no restarts left (--max-restarts $max_restarts)"
      break
    fi
    restarts[$name]=$n
    restart_due[$name]=$((now_ms + n * 1000))
    say "$name (pid $p) died: $how; restart $n/$max_restarts in $n s"
  done
  sleep 0.2
done
finish
