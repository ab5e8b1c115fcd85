#!/usr/bin/env bash
# One task of deploy/slurm/socnav.sbatch (srun --multi-prog runs one per rank): runs one socnav
# process with the command line deploy/launch.sh gives it and restarts it when it crashes.
#
# Usage: task.sh replay|monitor|learner|modelserver|robot
#        task.sh actor ID
# The rest comes from the environment socnav.sbatch exports: SOCNAV_BUILD_DIR, SOCNAV_RUN_DIR,
# SOCNAV_DOMAIN (empty: the config's dds.domain_id), SOCNAV_END_MS (when the run ends, ms since
# the epoch; 0: at scancel or the job's time limit) and SOCNAV_MAX_RESTARTS.
#
# The process reads RUN_DIR/slurm/node-<node>.textproto when deploy/slurm/node-config.sh wrote
# one for this node (jobs on several nodes), else RUN_DIR/config.textproto, and logs to
# RUN_DIR/logs/<process>.log; "<process> <node> <pid>" lines go to RUN_DIR/pids. As in
# launch.sh the replay starts first (the others wait for it to serve, at most 60 s), the monitor
# next (the rest wait for its monitor.csv), the learner gets --resume when the run has a
# checkpoint and the model server always (it restores its ensemble when there is one). With
# SOCNAV_END_MS each start of a process but the replay and the monitor gets --duration-s up to
# that time, so that a restarted one ends with the rest; the replay stops once they all have
# ended (their RUN_DIR/slurm/done-<job>-* markers; at most 60 s after that time), the monitor
# after the replay, as under launch.sh, so that the replay acknowledges the actors' last
# batches. A crash is restarted 1 s, 2 s, ... later, at most SOCNAV_MAX_RESTARTS times. An
# exit 2 (bad config) or 3 (no DDS domain), a crash with no restarts left and a learner that
# finished (exit 0 at learner.max_updates or max_env_steps) stop the whole cluster: SIGTERM to
# every task of this job step (scancel --signal=TERM), which each task passes to its process.
# Exit status 0 after a stop, else the failure's (2, 3 or 1).
set -euo pipefail
export LC_NUMERIC=C  # $EPOCHREALTIME with a '.'
# shellcheck source=deploy/lib.sh
source "$(dirname "$(readlink -f "$0")")/../lib.sh"

kind=${1:?usage: task.sh ROLE [ACTOR_ID]}
name=$kind
case "$kind" in
  actor) name="actor-${2:?usage: task.sh actor ID}" ;;
  replay | monitor | learner | modelserver | robot) ;;
  *) echo "task.sh: unknown role '$kind'" >&2; exit 2 ;;
esac
build_dir=${SOCNAV_BUILD_DIR:?}
run_dir=${SOCNAV_RUN_DIR:?}
domain=${SOCNAV_DOMAIN:-}
end_ms=${SOCNAV_END_MS:-0}
max_restarts=${SOCNAV_MAX_RESTARTS:-3}
node=${SLURMD_NODENAME:-$(hostname -s)}
job=${SLURM_JOB_ID:-0}
step="$job.${SLURM_STEP_ID:-${SLURM_STEPID:-0}}"
logs="$run_dir/logs"
log="$logs/$name.log"
ready="$run_dir/slurm/ready-$job"
ready_timeout_s=60

config="$run_dir/slurm/node-$node.textproto"
[[ -f "$config" ]] || config="$run_dir/config.textproto"
binary="$build_dir/$kind/socnav-$kind"
case "$kind" in
  actor | robot) binary="$build_dir/actors/socnav-$kind" ;;
  monitor) binary="$build_dir/monitor/socnav-monitor" ;;
esac

say() { echo "task $name@$node: $*" >&2; }

now_ms=0
tick() {
  local us="${EPOCHREALTIME/./}"
  now_ms=$((10#$us / 1000))
}

describe_status() {
  if [[ "$1" -gt 128 ]]; then echo "killed by signal $(($1 - 128))"; else echo "exit status $1"; fi
}

child=""
stopping=0
on_signal() {
  stopping=1
  [[ -z "$child" ]] || kill -TERM "$child" 2>/dev/null || true
}
trap on_signal TERM INT

# Stops every task of this step (this one included, which is on its way out) and exits $1.
stop_cluster() {
  trap '' TERM INT
  scancel --signal=TERM "$step" 2>/dev/null || say "scancel --signal=TERM $step failed"
  exit "$1"
}

# Records the failure "$2" (exit status $1) and stops the cluster.
fail() {
  say "FAILED: $2; see $log"
  [[ ! -s "$log" ]] || tail -n 5 "$log" | sed "s/^/task $name@$node:   | /" >&2
  echo "$name@$node: $2" >>"$run_dir/slurm/failed-$job"
  case "$1" in
    2 | 3) stop_cluster "$1" ;;
    *) stop_cluster 1 ;;
  esac
}

# This task's end, for the replay's and the monitor's stop (stop_after_others).
trap ': >"$run_dir/slurm/done-$job-$name"' EXIT

# Stops process $1 (SIGTERM) once the run's end has passed and $2 other tasks of this step have
# ended, or ready_timeout_s after the end; in the background. For the replay and the monitor.
stop_after_others() {
  local p=$1 others=$2 n
  (
    trap - TERM INT EXIT
    while kill -0 "$p" 2>/dev/null; do
      tick
      if [[ "$now_ms" -ge "$end_ms" ]]; then
        n=$(find "$run_dir/slurm" -maxdepth 1 -name "done-$job-*" | wc -l)
        if [[ "$n" -ge "$others" || "$now_ms" -ge $((end_ms + ready_timeout_s * 1000)) ]]; then
          kill -TERM "$p" 2>/dev/null
          exit 0
        fi
      fi
      sleep 0.5
    done
  ) &
}

# Waits (at most ready_timeout_s) until marker file $1 exists; false on a stop signal.
await() {
  local deadline
  tick
  deadline=$((now_ms + ready_timeout_s * 1000))
  until [[ -e "$1" ]]; do
    [[ "$stopping" == 0 ]] || return 1
    tick
    if [[ "$now_ms" -ge "$deadline" ]]; then
      say "no $1 after ${ready_timeout_s} s; starting anyway (is RUN_DIR on a shared file system?)"
      return 0
    fi
    sleep 0.2
  done
}

# True once the replay started last serves: its log has a new "serving on DDS domain" line.
replay_started_serves() {
  replay_serves "$log" "$lines_before"
}

# True once the monitor has opened its CSVs.
monitor_writes() {
  [[ -e "$run_dir/monitor.csv" ]]
}

# Writes the marker $ready-$name once process $1 is ready (command $2 succeeds), in the
# background, so that the task goes on supervising.
mark_ready_when() {
  local p=$1 ready_test=$2
  (
    trap - TERM INT EXIT
    for ((i = 0; i < ready_timeout_s * 5; ++i)); do
      if "$ready_test"; then
        : >"$ready-$name"
        exit 0
      fi
      kill -0 "$p" 2>/dev/null || exit 0
      sleep 0.2
    done
  ) &
}

case "$kind" in
  replay) ;;
  monitor) await "$ready-replay" || exit 0 ;;
  *) { await "$ready-replay" && await "$ready-monitor"; } || exit 0 ;;
esac

echo "task-$name $node $$" >>"$run_dir/pids"
restarts=0
while :; do
  process_command "$binary" "$name" "$config" "$run_dir"
  argv=("${process_argv[@]}")
  [[ -z "$domain" ]] || argv+=(--domain "$domain")
  [[ "$kind" != monitor ]] || argv+=(--plain)
  if [[ "$end_ms" -gt 0 ]]; then
    tick
    left_ms=$((end_ms - now_ms))
    if [[ "$left_ms" -le 0 ]]; then
      say "the run's end passed; not starting"
      exit 0
    fi
    if [[ "$kind" != replay && "$kind" != monitor ]]; then
      argv+=(--duration-s "$((left_ms / 1000)).$(printf '%03d' $((left_ms % 1000)))")
    fi
  fi
  [[ "$stopping" == 0 ]] || exit 0
  lines_before=$(serving_lines "$log")
  echo "=== $(date -u +%Y-%m-%dT%H:%M:%SZ) $node ${argv[*]}" >>"$log"
  SOCNAV_RESTARTS=$restarts "${argv[@]}" >>"$log" 2>&1 &  # in its stats: the monitor's RESTARTS
  child=$!
  echo "$name $node $child" >>"$run_dir/pids"
  say "started (pid $child): ${argv[*]}"
  case "$kind" in
    replay) mark_ready_when "$child" replay_started_serves ;;
    monitor) mark_ready_when "$child" monitor_writes ;;
  esac
  if [[ "$end_ms" -gt 0 ]]; then
    tasks=${SLURM_NTASKS:-1}
    case "$kind" in
      replay) stop_after_others "$child" $((tasks - 2)) ;;  # all but the replay and the monitor
      monitor) stop_after_others "$child" $((tasks - 1)) ;;  # all but the monitor
    esac
  fi
  # wait returns early when a signal arrives (the trap passes it on): wait again until the
  # process has exited.
  while :; do
    status=0
    wait "$child" || status=$?
    kill -0 "$child" 2>/dev/null || break
  done
  p=$child
  child=""
  how=$(describe_status "$status")
  if [[ "$stopping" == 1 ]]; then
    say "stopped (pid $p): $how"
    exit 0
  fi
  tick
  if [[ "$status" == 0 && "$end_ms" -gt 0 && "$now_ms" -ge "$end_ms" ]]; then
    say "finished (pid $p): the run's duration is over"
    exit 0
  fi
  if [[ "$kind" == learner && "$status" == 0 ]]; then
    say "finished (pid $p): learner.max_updates or max_env_steps reached; stopping the cluster"
    stop_cluster 0
  fi
  if [[ "$status" == 2 || "$status" == 3 ]]; then
    fail "$status" "$name (pid $p) could not start: $how"
  fi
  restarts=$((restarts + 1))
  if [[ "$restarts" -gt "$max_restarts" ]]; then
    fail "$status" "$name (pid $p) died: $how; no restarts left (SOCNAV_MAX_RESTARTS $max_restarts)"
  fi
  say "died (pid $p): $how; restart $restarts/$max_restarts in $restarts s"
  sleep "$restarts" &
  wait $! || true
  [[ "$stopping" == 0 ]] || exit 0
done
