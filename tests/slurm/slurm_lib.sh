# shellcheck shell=bash
# The common part of the Slurm tests (tests/slurm/*_test.sh; source it, it defines functions and
# the variables they share and runs nothing): a munged, a slurmctld and one slurmd per node of
# the test's own, with a config, munge key and state directories in a temporary directory; the
# smoke cluster (deploy/slurm/socnav.sbatch, 7 tasks: replay, monitor, learner, model server,
# robot, two actors) submitted as one job and waited for, bounded; the checks that it ran where
# it should and trained; and a cleanup (the EXIT trap) that stops by PID everything the test and
# its jobs started and removes the temporary directory when the test passed (unless
# SOCNAV_TEST_KEEP is set) or was skipped. Every node is this machine unless the test redefines
# slurm_node_prefix (a command prefix that runs a command on a node, e.g. in its network
# namespace) and slurm_after_daemons (what cleanup does once the daemons are stopped);
# slurm_job_tick runs every second while a job runs.
#
# Usage (the test's arguments are BUILD_DIR SOURCE_DIR):
#   source "$(dirname "$(readlink -f "$0")")/slurm_lib.sh"
#   slurm_init my_test 90 "$@"        # name, DDS domain; tools, temporary directory, EXIT trap
#   slurm_start_munge
#   slurm_pick_ports                  # or set slurm_ctld_port and slurm_slurmd_port
#   slurm_write_conf n0=10.1.0.1:6 n1=10.1.0.2:1   # NAME=ADDR:CPUS; slurmctld runs on the first
#   slurm_start
#   slurm_run_job 24 --nodes=2        # learner.max_updates, then sbatch options; sets job
#   slurm_check_job "$job"; slurm_check_trained "$job"
#   passed=1
# The 7 tasks fill the nodes' CPUs in order (Slurm's block distribution): 7 CPUs in all place
# them exactly (slurm_rank_node), which slurm_check_job asserts.

slurm_ntasks=7
slurm_actors=2
daemon_names=()         # daemons started (start_daemon), in order
daemon_pids=()          # their PIDs
jobs_submitted=()       # job ids slurm_run_job submitted
slurm_nodes=()          # node names, the controller's first (slurm_write_conf)
declare -gA slurm_node_addr=()  # node name -> NodeAddr
declare -gA slurm_node_cpus=()  # node name -> CPUs
slurm_prefix=()         # the prefix slurm_node_prefix set last
slurm_ctld_port=0
slurm_slurmd_port=0
slurm_learner_version=""  # the learner's highest policy version (slurm_check_trained)
job=""                  # the job slurm_run_job submitted last
passed=0                # set to 1 by the caller once every check passed

export LC_NUMERIC=C

say() { echo "$slurm_test_name: $*"; }
die() {
  echo "$slurm_test_name: FAIL: $*" >&2
  exit 1
}

# Exits 77 (skipped) when not root; fails when a Slurm or munge tool is missing.
slurm_require_tools() {
  local tool
  if [[ "$(id -u)" != 0 ]]; then
    say "SKIPPED: needs root (slurmd runs each job as its user)"
    exit 77
  fi
  for tool in munged mungekey munge slurmctld slurmd sbatch squeue sinfo scontrol scancel srun; do
    command -v "$tool" >/dev/null || [[ -x "/usr/sbin/$tool" ]] ||
      die "no $tool: install slurm-wlm and munge (deploy/setup.sh)"
  done
  export PATH="$PATH:/usr/sbin"
}

# Sets up test $1 (slurm_test_name, its messages' prefix) on DDS domain $2 (domain) with the
# arguments BUILD_DIR SOURCE_DIR ("${@:3}"; build_dir, source_dir): checks the tools
# (slurm_require_tools), makes the temporary directory (slurm_make_tmp) and traps slurm_cleanup
# on EXIT. The whole test has budget_s seconds from started: ctest's TIMEOUT is 300. A job ends
# when its learner reaches learner.max_updates (25 to 45 s on 2 cores); its --duration-s, at
# most 110 s and what the budget leaves, ends it should the learner not get there (slurm_run_job).
slurm_init() {
  slurm_test_name=$1
  domain=$2
  build_dir=$(readlink -f "${3:?usage: $1.sh BUILD_DIR SOURCE_DIR}")
  source_dir=$(readlink -f "${4:?usage: $1.sh BUILD_DIR SOURCE_DIR}")
  budget_s=270
  started=$SECONDS
  slurm_require_tools
  slurm_make_tmp
  trap slurm_cleanup EXIT
  trap 'exit 130' INT TERM
}

# Makes the temporary directory tmp (munge/, state/, spool/, logs/) and sets run_dir in it.
slurm_make_tmp() {
  tmp=$(mktemp -d "${TMPDIR:-/tmp}/socnav-${slurm_test_name//_/-}.XXXXXX")
  chmod 755 "$tmp"
  mkdir -p "$tmp"/{munge,state,spool,logs}
  chmod 711 "$tmp/munge"
  run_dir="$tmp/run"
}

# Sets slurm_prefix to the command prefix that runs a command on node $1: none, every node is
# this machine. A test with other hosts redefines it.
slurm_node_prefix() { slurm_prefix=(); }

# What slurm_cleanup does once every daemon has stopped: nothing. A test redefines it.
slurm_after_daemons() { :; }

# What slurm_run_job does every second while its job runs: nothing. A test redefines it.
slurm_job_tick() { :; }

# Runs the command "${@:2}" on node $1 (in the foreground; its status is returned).
slurm_on_node() {
  slurm_node_prefix "$1"
  shift
  "${slurm_prefix[@]}" "$@"
}

# Runs the Slurm client command "$@" (sbatch, squeue, ...) on the controller's node.
slurm_cmd() {
  slurm_on_node "${slurm_nodes[0]}" "$@"
}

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

# The EXIT trap: cancels the jobs still queued, stops what they left and the daemons by PID,
# runs slurm_after_daemons, removes or keeps (failure: with the logs' tails) tmp; keeps $?.
slurm_cleanup() {
  local status=$? job name p i f
  set +e
  for job in "${jobs_submitted[@]}"; do
    if [[ -n "$(slurm_cmd squeue -h -j "$job" -o %T 2>/dev/null)" ]]; then
      say "cancelling job $job"
      slurm_cmd scancel "$job"
      for ((i = 0; i < 300; ++i)); do
        [[ -n "$(slurm_cmd squeue -h -j "$job" -o %T 2>/dev/null)" ]] || break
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
  slurm_after_daemons
  if [[ "$status" == 77 || ("$passed" == 1 && "$status" == 0) ]]; then
    [[ -n "${SOCNAV_TEST_KEEP:-}" ]] || rm -rf "$tmp"
  else
    echo "$slurm_test_name: kept $tmp (slurm and job logs: $tmp/logs, run: $run_dir)" >&2
    for f in "$tmp"/logs/job-*.out; do
      [[ -f "$f" ]] && { echo "---- $f (last 40 lines)"; tail -n 40 "$f"; } >&2
    done
  fi
  exit "$status"
}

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

# Starts munged with its own key and socket (slurm_munge_socket), on this machine: its Unix
# socket serves every network namespace.
slurm_start_munge() {
  mungekey --create --keyfile="$tmp/munge/munge.key" --bits=1024
  chmod 400 "$tmp/munge/munge.key"
  slurm_munge_socket="$tmp/munge/munge.socket"
  start_daemon munged munged --foreground --force --key-file="$tmp/munge/munge.key" \
    --socket="$slurm_munge_socket" --pid-file="$tmp/munge/munged.pid" \
    --log-file="$tmp/logs/munged.log" --seed-file="$tmp/munge/munged.seed"
  wait_for 10 munge --socket="$slurm_munge_socket" --no-input ||
    die "munged did not start; see $tmp/logs"
}

port_free() {
  [[ -z "$(ss -Htan "( sport = :$1 )" 2>/dev/null)" ]]
}

# Sets slurm_ctld_port and slurm_slurmd_port to two free ports of this machine, from 20000 up.
slurm_pick_ports() {
  local try p
  for ((try = 0; try < 50; ++try)); do
    p=$((20000 + (RANDOM % 6000) * 2))  # below the ephemeral ports (32768 up)
    if port_free "$p" && port_free "$((p + 1))"; then
      slurm_ctld_port=$p
      slurm_slurmd_port=$((p + 1))
      return 0
    fi
  done
  die "no two free ports from 20000 up"
}

# Writes the Slurm config SLURM_CONF (exported) for the nodes "$@", each NAME=ADDR:CPUS, in one
# partition; slurmctld runs on the first node, at its address; each slurmd has its own spool
# directory, pid file and log (%n: its node name). Sets slurm_nodes, slurm_node_addr and
# slurm_node_cpus.
slurm_write_conf() {
  local spec name addr nodes_text=""
  for spec in "$@"; do
    name=${spec%%=*}
    addr=${spec#*=}
    addr=${addr%%:*}
    slurm_nodes+=("$name")
    slurm_node_addr[$name]=$addr
    slurm_node_cpus[$name]=${spec##*:}
    mkdir -p "$tmp/spool/$name"
    nodes_text+="NodeName=$name NodeAddr=$addr NodeHostname=$name CPUs=${spec##*:} State=UNKNOWN"
    nodes_text+=$'\n'
  done
  export SLURM_CONF="$tmp/slurm.conf"
  cat >"$SLURM_CONF" <<EOF
# $slurm_test_name: ${#slurm_nodes[@]} node(s), ${slurm_nodes[*]}, on this machine.
ClusterName=socnavtest
SlurmctldHost=localhost(${slurm_node_addr[${slurm_nodes[0]}]})
SlurmctldPort=$slurm_ctld_port
SlurmdPort=$slurm_slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$slurm_munge_socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool/%n
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd-%n.pid
SlurmctldLogFile=$tmp/logs/slurmctld.log
SlurmdLogFile=$tmp/logs/slurmd-%n.log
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
${nodes_text}PartitionName=socnav Nodes=$(IFS=,; echo "${slurm_nodes[*]}") Default=YES State=UP
EOF
}

# True when sinfo shows every node idle.
slurm_nodes_idle() {
  [[ "$(slurm_cmd sinfo -h -N -o '%N %t' | grep -c ' idle$')" -eq ${#slurm_nodes[@]} ]]
}

# Starts slurmctld on the first node and a slurmd on each (slurm_node_prefix), waits (30 s at
# most) until every node is idle and writes the smoke cluster's config, config.
slurm_start() {
  local node
  slurm_node_prefix "${slurm_nodes[0]}"
  start_daemon slurmctld "${slurm_prefix[@]}" slurmctld -D -i -f "$SLURM_CONF"
  for node in "${slurm_nodes[@]}"; do
    slurm_node_prefix "$node"
    start_daemon "slurmd-$node" "${slurm_prefix[@]}" slurmd -D -N "$node" -f "$SLURM_CONF"
  done
  wait_for 30 slurm_nodes_idle ||
    die "nodes not idle after 30 s: $(slurm_cmd sinfo -h -N -o '%N %t' 2>&1 | tr '\n' ' ')"
  say "slurm up (nodes ${slurm_nodes[*]}, slurmctld port $slurm_ctld_port, slurmd port" \
    "$slurm_slurmd_port) after $((SECONDS - started)) s"
  # The smoke cluster (tests/support/cluster_config.h's SmokeClusterConfigText); slurm_run_job
  # adds learner.max_updates.
  config="$tmp/smoke-cluster.textproto"
  cat "$source_dir/deploy/configs/smoke.textproto" \
    "$source_dir/tests/support/smoke_cluster.textproto" >"$config"
}

# Submits the cluster with learner.max_updates $1 (an overlay over config) and the sbatch
# options "${@:2}", waits (bounded by budget_s) until it left the queue and sets job to its id.
# Its --duration-s, at most 110 s and what the budget leaves, ends it should the learner not get
# there; the wait allows 25 s more.
slurm_run_job() {
  local max_updates=$1 state deadline duration_s job_config="$tmp/smoke-cluster-$1.textproto"
  local t0=$SECONDS
  shift
  duration_s=$((budget_s - (SECONDS - started) - 25))
  [[ "$duration_s" -le 110 ]] || duration_s=110
  [[ "$duration_s" -ge 30 ]] || die "no time left for a job (${duration_s} s)"
  {
    cat "$config"
    printf '\n# socnav-overlay: %s\nlearner { max_updates: %s }\n' "$slurm_test_name" \
      "$max_updates"
  } >"$job_config"
  job=$(slurm_cmd sbatch --parsable --ntasks="$slurm_ntasks" "$@" --time=5 --chdir="$tmp" \
    --output="$tmp/logs/job-%j.out" "$source_dir/deploy/slurm/socnav.sbatch" \
    --config "$job_config" --run-dir "$run_dir" --build-dir "$build_dir" --domain "$domain" \
    --duration-s "$duration_s")
  jobs_submitted+=("$job")
  say "submitted job $job (learner.max_updates $max_updates, --duration-s $duration_s)"
  deadline=$((SECONDS + duration_s + 25))
  while :; do
    state=$(slurm_cmd squeue -h -j "$job" -o %T 2>/dev/null || true)
    [[ -n "$state" ]] || break
    [[ "$SECONDS" -lt "$deadline" ]] || die "job $job still $state after $((duration_s + 25)) s"
    slurm_job_tick
    sleep 1
  done
  say "job $job ended after $((SECONDS - t0)) s"
}

# Field $2 of job $1 (scontrol show job).
slurm_job_field() {
  slurm_cmd scontrol -o show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"
}

# The highest number N in "<text> N" lines of file $2 for the extended regex $1 ("" for none).
highest() {
  grep -oE "$1 [0-9]+" "$2" 2>/dev/null | grep -oE '[0-9]+$' | sort -n | tail -n 1 || true
}

# The newest value of stat $3 of process $1 with role $2 in the run's monitor.csv ("" for none).
monitor_stat() {
  awk -F, -v p="$1" -v r="$2" -v n="$3" '$2 == p && $3 == r && $4 == n { v = $5 } END { print v }' \
    "$run_dir/monitor.csv" 2>/dev/null || true
}

# The process rank $1 runs (socnav.sbatch's ranks): replay, monitor, learner, modelserver,
# robot, then actor-0, actor-1, ...
slurm_rank_role() {
  local fixed=(replay monitor learner modelserver robot)
  if [[ "$1" -lt ${#fixed[@]} ]]; then echo "${fixed[$1]}"; else echo "actor-$(($1 - 5))"; fi
}

# The node rank $1 runs on: the ranks fill the nodes' CPUs in order (block distribution).
slurm_rank_node() {
  local node first=0
  for node in "${slurm_nodes[@]}"; do
    first=$((first + slurm_node_cpus[$node]))
    [[ "$1" -ge "$first" ]] || { echo "$node"; return; }
  done
  echo "none"
}

# Checks job $1 ran: it completed with exit 0 on the nodes slurm_nodes; its output names them in
# the role mapping line; each rank started its process on its node (slurm_rank_node) with that
# node's config; node-config.sh reported each node's DDS set-up (several nodes: unicast peers,
# every NodeAddr, and the node's own as interface); DDS Security on; no sanitizer reports.
slurm_check_job() {
  local job=$1 state exit_code out="$tmp/logs/job-$1.out" node rank role line cfg n peers bad
  local nodes="${slurm_nodes[*]}"
  state=$(slurm_job_field "$job" JobState)
  exit_code=$(slurm_job_field "$job" ExitCode)
  [[ "$state" == COMPLETED && "$exit_code" == 0:0 ]] ||
    die "job $job ended $state with exit code $exit_code"
  n=$(slurm_cmd scontrol show hostnames "$(slurm_job_field "$job" NodeList)" | tr '\n' ' ')
  [[ "${n% }" == "$nodes" ]] || die "job $job ran on nodes '${n% }', not '$nodes'"
  line="$slurm_ntasks tasks on ${#slurm_nodes[@]} node(s) ($nodes): replay monitor learner"
  grep -qF "$line modelserver robot and $slurm_actors actors" "$out" ||
    die "job $job: no role mapping line in $out"
  for ((rank = 0; rank < slurm_ntasks; ++rank)); do
    role=$(slurm_rank_role "$rank")
    node=$(slurm_rank_node "$rank")
    cfg="$run_dir/config.textproto"
    [[ ${#slurm_nodes[@]} -eq 1 ]] || cfg="$run_dir/slurm/node-$node.textproto"
    line=$(grep -m 1 "^$rank: task $role@$node: started " "$out" || true)
    [[ -n "$line" ]] || die "job $job: rank $rank did not start $role on $node"
    [[ "$line " == *" --config $cfg "* ]] || die "job $job: $role did not read $cfg: $line"
    [[ "$role" != actor-* || "$line" == *" --actor-id ${role#actor-} "* ]] ||
      die "job $job: $role did not get --actor-id ${role#actor-}: $line"
  done
  if [[ ${#slurm_nodes[@]} -eq 1 ]]; then
    grep -q "node-config $nodes: one node: loopback DDS" "$out" ||
      die "job $job: node-config.sh did not report"
  else
    peers=""
    for node in "${slurm_nodes[@]}"; do peers+="\"${slurm_node_addr[$node]}\", "; done
    for node in "${slurm_nodes[@]}"; do
      line="${#slurm_nodes[@]} nodes: peers [${peers%, }], interface ${slurm_node_addr[$node]}"
      grep -qF "node-config $node: $line, " "$out" ||
        die "job $job: node-config.sh on $node did not report $line"
    done
  fi
  grep -q "socnav.sbatch: DDS Security on, identities in " "$out" ||
    die "job $job: the Slurm path did not turn DDS Security on"
  bad=$(grep -l -e "ERROR: AddressSanitizer" -e "runtime error:" "$run_dir"/logs/*.log || true)
  [[ -z "$bad" ]] || die "sanitizer reports in: $bad"
}

# Checks job $1 trained: the learner finished it (learner.max_updates) at policy version 2 or
# later (slurm_learner_version); each actor ran such a version; the replay stored batches (log,
# directory) from every actor (monitor.csv: its watermarks cover them all and each actor's
# acknowledged_sequence is 1 or more); the robot swapped weights in; the monitor wrote its log
# and CSV; no process of the job outlived it.
slurm_check_trained() {
  local job=$1 logs="$run_dir/logs" actor v ack marks robot left i
  grep -q "task learner@$(slurm_rank_node 2): finished (pid [0-9]*): learner.max_updates" \
    "$tmp/logs/job-$job.out" || die "job $job did not end by the learner finishing"
  slurm_learner_version=$(highest "policy version" "$logs/learner.log")
  [[ "${slurm_learner_version:-0}" -ge 2 ]] ||
    die "learner reached policy version '${slurm_learner_version:-none}', not 2"
  marks=$(monitor_stat replay replay watermarks)
  [[ "${marks:-0}" -ge "$slurm_actors" ]] ||
    die "the replay holds watermarks of '${marks:-no}' actors, not $slurm_actors (monitor.csv)"
  for ((i = 0; i < slurm_actors; ++i)); do
    actor="actor-$i"
    v=$(highest "running policy version" "$logs/$actor.log")
    [[ "${v:-0}" -ge 2 ]] || die "$actor ran policy version '${v:-none}', not 2 or later"
    ack=$(monitor_stat "$actor" actor acknowledged_sequence)
    [[ "${ack:-0}" -ge 1 ]] ||
      die "the replay acknowledged no batch of $actor (acknowledged_sequence '${ack:-none}')"
    say "$actor (on $(slurm_rank_node $((i + 5)))) ran policy version $v; the replay stored its" \
      "batches up to sequence $ack"
  done
  grep -qE "stopped: [1-9][0-9]* batches stored" "$logs/replay.log" ||
    die "the replay stored no batches: $(grep stopped "$logs/replay.log")"
  [[ -n "$(find "$run_dir/replay" -type f -size +0 -print -quit 2>/dev/null)" ]] ||
    die "no non-empty file in $run_dir/replay"
  robot=$(highest "robot: policy version" "$logs/robot.log")
  grep -q "policy version [0-9]* in charge" "$logs/robot.log" ||
    die "the robot never swapped weights in"
  [[ -s "$logs/monitor.log" && -s "$run_dir/monitor.csv" ]] || die "the monitor wrote nothing"
  say "job $job: learner policy version $slurm_learner_version, robot swapped up to version" \
    "${robot:-none}, $(grep -oE "stopped: [0-9]+ batches stored" "$logs/replay.log" | tail -n 1)"
  left=$(job_processes_alive)
  [[ -z "$left" ]] || die "processes outlived job $job: $left"
}
