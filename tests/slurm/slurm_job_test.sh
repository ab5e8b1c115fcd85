#!/usr/bin/env bash
# Slurm.SmokeClusterRunsAsOneJob: runs the smoke cluster as one Slurm job on this machine and
# checks that it trained. It starts its own munged, slurmctld and slurmd on loopback (127.0.0.1,
# node "localhost", two free ports from 20000 to 32000) with a config, munge key and state
# directories it makes in a temporary directory, submits deploy/slurm/socnav.sbatch with 7 tasks
# (replay, monitor, learner, model server, robot, two actors) on DDS domain 90 with the smoke
# world and small networks (tests/support/cluster_config.h) and learner.max_updates 24, waits
# for the job (bounded), and checks: the job completed with exit 0, stopped by the learner
# finishing; ranks 5 and 6 ran actor-0 and actor-1; the learner published policy version 2 or
# later and each actor ran such a version; the replay stored transitions (log and directory);
# the robot swapped weights in; the monitor wrote its log and CSV; no sanitizer reports. A
# second job on the same run directory (max_updates 36) must continue the run: the learner
# resumes from its checkpoint and its policy versions go on. Every daemon and process it started
# is stopped by PID at the end (the job's processes too, from the run's pids file; any left
# after a job is a failure); the temporary directory is removed when the test passes (unless
# SOCNAV_TEST_KEEP is set) and kept when it fails.
#
# Usage: tests/slurm/slurm_job_test.sh BUILD_DIR SOURCE_DIR
# Needs Debian's slurm-wlm and munge (deploy/setup.sh installs them) and root (slurmd runs each
# job as its user): exit 77, skipped, without it.
set -euo pipefail
export LC_NUMERIC=C

build_dir=$(readlink -f "${1:?usage: slurm_job_test.sh BUILD_DIR SOURCE_DIR}")
source_dir=$(readlink -f "${2:?usage: slurm_job_test.sh BUILD_DIR SOURCE_DIR}")
domain=90
# Seconds for the whole test (ctest's TIMEOUT is 300). Each job ends when its learner reaches
# learner.max_updates (about 25 s here, idle); its --duration-s, at most 110 s and what the
# budget leaves, ends it should the learner not get there, and the test waits 25 s more.
budget_s=270
started=$SECONDS

say() { echo "slurm_job_test: $*"; }
die() {
  echo "slurm_job_test: FAIL: $*" >&2
  exit 1
}

if [[ "$(id -u)" != 0 ]]; then
  say "SKIPPED: needs root (slurmd runs each job as its user)"
  exit 77
fi
for tool in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel srun; do
  command -v "$tool" >/dev/null || [[ -x "/usr/sbin/$tool" ]] ||
    die "no $tool: install slurm-wlm and munge (deploy/setup.sh)"
done
export PATH="$PATH:/usr/sbin"

tmp=$(mktemp -d "${TMPDIR:-/tmp}/socnav-slurm-test.XXXXXX")
chmod 755 "$tmp"
mkdir -p "$tmp"/{munge,state,spool,logs}
chmod 711 "$tmp/munge"
run_dir="$tmp/run"
daemon_names=()
daemon_pids=()
jobs_submitted=()
passed=0

# Stops process $2 (named $1) by PID: SIGTERM, SIGKILL after 10 s.
stop_pid() {
  local name=$1 p=$2 i
  kill -0 "$p" 2>/dev/null || return 0
  kill -TERM "$p" 2>/dev/null || true
  for ((i = 0; i < 100; ++i)); do
    kill -0 "$p" 2>/dev/null || return 0
    sleep 0.1
  done
  say "$name (pid $p) still running after 10 s; SIGKILL"
  kill -KILL "$p" 2>/dev/null || true
}

# PIDs from the run's pids file ("<name> <node> <pid>" lines) still alive as socnav processes.
job_processes_alive() {
  local name p
  [[ -f "$run_dir/pids" ]] || return 0
  while read -r name _ p _; do
    [[ "$p" =~ ^[0-9]+$ ]] || continue
    if kill -0 "$p" 2>/dev/null && tr '\0' ' ' <"/proc/$p/cmdline" 2>/dev/null |
      grep -q -e socnav -e deploy/slurm; then
      echo "$name $p"
    fi
  done <"$run_dir/pids"
}

cleanup() {
  local status=$? job name p i
  set +e
  for job in "${jobs_submitted[@]}"; do
    if [[ -n "$(squeue -h -j "$job" -o %T 2>/dev/null)" ]]; then
      say "cancelling job $job"
      scancel "$job"
      for ((i = 0; i < 300; ++i)); do
        [[ -n "$(squeue -h -j "$job" -o %T 2>/dev/null)" ]] || break
        sleep 0.1
      done
    fi
  done
  while read -r name p; do
    [[ -n "$p" ]] && stop_pid "$name" "$p"
  done < <(job_processes_alive)
  for ((i = ${#daemon_pids[@]} - 1; i >= 0; --i)); do
    stop_pid "${daemon_names[i]}" "${daemon_pids[i]}"
    wait "${daemon_pids[i]}" 2>/dev/null
  done
  if [[ "$passed" == 1 && "$status" == 0 ]]; then
    [[ -n "${SOCNAV_TEST_KEEP:-}" ]] || rm -rf "$tmp"
  else
    echo "slurm_job_test: kept $tmp (slurm and job logs: $tmp/logs, run: $run_dir)" >&2
    for f in "$tmp"/logs/job-*.out; do
      [[ -f "$f" ]] && { echo "---- $f (last 40 lines)"; tail -n 40 "$f"; } >&2
    done
  fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Starts daemon $1 with command "${@:2}" (in the foreground, so $! is its PID).
start_daemon() {
  local name=$1
  shift
  "$@" >>"$tmp/logs/$name.stdout" 2>&1 &
  daemon_names+=("$name")
  daemon_pids+=($!)
  say "started $name (pid $!)"
}

# Waits up to $1 s for command "${@:2}" to succeed; false when it does not.
wait_for() {
  local limit=$1 i
  shift
  for ((i = 0; i < limit * 10; ++i)); do
    "$@" >/dev/null 2>&1 && return 0
    sleep 0.1
  done
  return 1
}

port_free() {
  [[ -z "$(ss -Htan "( sport = :$1 )" 2>/dev/null)" ]]
}

# munge: its own key and socket.
mungekey --create --keyfile="$tmp/munge/munge.key" --bits=1024
chmod 400 "$tmp/munge/munge.key"
socket="$tmp/munge/munge.socket"
start_daemon munged munged --foreground --force --key-file="$tmp/munge/munge.key" \
  --socket="$socket" --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/logs/munged.log" \
  --seed-file="$tmp/munge/munged.seed"
wait_for 10 munge --socket="$socket" --no-input || die "munged did not start; see $tmp/logs"

# Slurm on loopback: two free ports.
ctld_port=0
for ((try = 0; try < 50; ++try)); do
  p=$((20000 + (RANDOM % 6000) * 2))  # below the ephemeral ports (32768 up)
  if port_free "$p" && port_free "$((p + 1))"; then
    ctld_port=$p
    break
  fi
done
[[ "$ctld_port" != 0 ]] || die "no two free ports from 20000 up"
slurmd_port=$((ctld_port + 1))
export SLURM_CONF="$tmp/slurm.conf"
cat >"$SLURM_CONF" <<EOF
# slurm_job_test.sh: one node, this machine, on loopback.
ClusterName=socnavtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/logs/slurmctld.log
SlurmdLogFile=$tmp/logs/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
MinJobAge=600
KillWait=15
SlurmdParameters=config_overrides
NodeName=localhost NodeAddr=127.0.0.1 NodeHostname=localhost CPUs=8 State=UNKNOWN
PartitionName=socnav Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
start_daemon slurmctld slurmctld -D -i -f "$SLURM_CONF"
start_daemon slurmd slurmd -D -N localhost -f "$SLURM_CONF"
node_idle() {
  sinfo -h -n localhost -o %t | grep -q idle
}
wait_for 30 node_idle || die "node localhost not idle after 30 s: $(sinfo -h -o '%n %t' 2>&1)"
say "slurm up (slurmctld port $ctld_port, slurmd port $slurmd_port) after $((SECONDS - started)) s"

# The smoke cluster's config (tests/support/cluster_config.h's SmokeClusterConfigText), and a
# learner.max_updates overlay per job (run_job).
config="$tmp/smoke-cluster.textproto"
cat "$source_dir/deploy/configs/smoke.textproto" "$source_dir/tests/support/smoke_cluster.textproto" \
  >"$config"

# Submits the cluster with learner.max_updates $1 (an overlay over $config), waits (bounded)
# until it left the queue and sets job to its id.
job=""
run_job() {
  local max_updates=$1 state deadline duration_s job_config="$tmp/smoke-cluster-$1.textproto"
  duration_s=$((budget_s - (SECONDS - started) - 25))
  [[ "$duration_s" -le 110 ]] || duration_s=110
  [[ "$duration_s" -ge 30 ]] || die "no time left for a job (${duration_s} s)"
  {
    cat "$config"
    printf '\n# socnav-overlay: slurm_job_test.sh\nlearner { max_updates: %s }\n' "$max_updates"
  } >"$job_config"
  job=$(sbatch --parsable --ntasks=7 --time=5 --chdir="$tmp" --output="$tmp/logs/job-%j.out" \
    "$source_dir/deploy/slurm/socnav.sbatch" --config "$job_config" --run-dir "$run_dir" \
    --build-dir "$build_dir" --domain "$domain" --duration-s "$duration_s")
  jobs_submitted+=("$job")
  say "submitted job $job (learner.max_updates $max_updates, --duration-s $duration_s)"
  deadline=$((SECONDS + duration_s + 25))
  while :; do
    state=$(squeue -h -j "$job" -o %T 2>/dev/null || true)
    [[ -n "$state" ]] || break
    [[ "$SECONDS" -lt "$deadline" ]] || die "job $job still $state after $((duration_s + 25)) s"
    sleep 1
  done
}

job_field() {  # job_field JOB FIELD: a field of scontrol show job
  scontrol -o show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"
}

# The highest number N in "<text> N" lines of file $2 for the extended regex $1 ("" for none).
highest() {
  grep -oE "$1 [0-9]+" "$2" 2>/dev/null | grep -oE '[0-9]+$' | sort -n | tail -n 1 || true
}

check_job() {
  local job=$1 state exit_code out="$tmp/logs/job-$1.out"
  state=$(job_field "$job" JobState)
  exit_code=$(job_field "$job" ExitCode)
  [[ "$state" == COMPLETED && "$exit_code" == 0:0 ]] ||
    die "job $job ended $state with exit code $exit_code"
  local roles="replay monitor learner modelserver robot and 2 actors"
  grep -qF "7 tasks on 1 node(s) (localhost): $roles" "$out" ||
    die "job $job: no role mapping line in $out"
  for rank in 5 6; do  # ranks 5 and 6 are actor-0 and actor-1, with those --actor-id
    grep -qE "^$rank: task actor-$((rank - 5))@localhost: started .* --actor-id $((rank - 5)) " \
      "$out" || die "job $job: rank $rank did not start actor-$((rank - 5))"
  done
  grep -q "node-config localhost: one node: loopback DDS" "$out" ||
    die "job $job: node-config.sh did not report"
  grep -q "socnav.sbatch: DDS Security on, identities in " "$out" ||
    die "job $job: the Slurm path did not turn DDS Security on"
  local bad
  bad=$(grep -l -e "ERROR: AddressSanitizer" -e "runtime error:" "$run_dir"/logs/*.log || true)
  [[ -z "$bad" ]] || die "sanitizer reports in: $bad"
}

# --- the first job: train from scratch ---
t0=$SECONDS
run_job 24
job1=$job
say "job $job1 ended after $((SECONDS - t0)) s"
check_job "$job1"
logs="$run_dir/logs"
grep -q "task learner@localhost: finished (pid [0-9]*): learner.max_updates" \
  "$tmp/logs/job-$job1.out" || die "job $job1 did not end by the learner finishing"
version1=$(highest "policy version" "$logs/learner.log")
[[ "${version1:-0}" -ge 2 ]] || die "learner reached policy version '${version1:-none}', not 2"
for actor in actor-0 actor-1; do
  v=$(highest "running policy version" "$logs/$actor.log")
  [[ "${v:-0}" -ge 2 ]] || die "$actor ran policy version '${v:-none}', not 2 or later"
  say "$actor ran policy version $v"
done
grep -qE "stopped: [1-9][0-9]* batches stored" "$logs/replay.log" ||
  die "the replay stored no batches: $(grep stopped "$logs/replay.log")"
[[ -n "$(find "$run_dir/replay" -type f -size +0 -print -quit 2>/dev/null)" ]] ||
  die "no non-empty file in $run_dir/replay"
robot=$(highest "robot: policy version" "$logs/robot.log")
grep -q "policy version [0-9]* in charge" "$logs/robot.log" ||
  die "the robot never swapped weights in"
[[ -s "$logs/monitor.log" && -s "$run_dir/monitor.csv" ]] || die "the monitor wrote nothing"
say "job 1: learner policy version $version1, robot swapped up to version $robot," \
  "$(grep -oE "stopped: [0-9]+ batches stored" "$logs/replay.log" | tail -n 1)"
left=$(job_processes_alive)
[[ -z "$left" ]] || die "processes outlived job $job1: $left"

# --- the second job, same run directory: it continues the run ---
t0=$SECONDS
run_job 36
job2=$job
say "job $job2 ended after $((SECONDS - t0)) s"
check_job "$job2"
grep -q "resumed from .*ckpt-" "$logs/learner.log" || die "the learner did not resume"
version2=$(highest "policy version" "$logs/learner.log")
[[ "${version2:-0}" -gt "$version1" ]] ||
  die "policy version did not go on from $version1 after the resume (now ${version2:-none})"
left=$(job_processes_alive)
[[ -z "$left" ]] || die "processes outlived job $job2: $left"
say "job 2: $(grep -o "resumed from .*" "$logs/learner.log" | tail -n 1); policy version" \
  "$version1 -> $version2"
passed=1
say "PASS in $((SECONDS - started)) s"
