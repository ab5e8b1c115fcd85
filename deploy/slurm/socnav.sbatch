#!/usr/bin/env bash
# Runs one socnav training cluster (Algorithm 1) as one Slurm job: socnav-replay, socnav-monitor
# (plain, to logs/monitor.log), socnav-learner, socnav-modelserver, socnav-robot and N
# socnav-actor processes, one per task, on one DDS domain; N = the job's tasks minus those 5.
#
# Usage: sbatch [sbatch options] deploy/slurm/socnav.sbatch [--config F] [--run-dir D]
#          [--build-dir D] [--domain N] [--duration-s S] [--max-restarts K]
# e.g.   sbatch --ntasks=12 --time=02:00:00 deploy/slurm/socnav.sbatch --run-dir runs/big
#
# Each option may also come from the environment, which sbatch passes to the job (the option
# wins): SOCNAV_CONFIG (default deploy/configs/quickstart.textproto), SOCNAV_RUN_DIR (default
# runs/<run.name>-<UTC time>-job<id>), SOCNAV_BUILD_DIR (default build/release), SOCNAV_DOMAIN
# (default the config's dds.domain_id), SOCNAV_DURATION_S (default 0: until scancel or the time
# limit), SOCNAV_MAX_RESTARTS (default 3 per process), SOCNAV_SECURITY (default on: DDS
# Security by role with the identities of the config's dds.security.directory, or else ones made
# once in <run-dir>/identities; off runs without; the weights are signed either way, with the
# config's signing.key_directory or keys made once in <run-dir>/keys). Relative paths are taken from the job's
# working directory (where sbatch ran, or its --chdir). SOCNAV_ROOT names the checkout should
# Slurm not tell (the script finds itself through `scontrol show job`); SOCNAV_DDS_INTERFACE the
# network interface of every node (default: each node's address on its route to the others).
# The checkout, the build and the run directory must be on a file system every node sees.
#
# Ranks (srun --multi-prog, a file written to RUN_DIR/slurm/): 0 replay, 1 monitor, 2 learner,
# 3 modelserver, 4 robot, 5 and up actor-0, actor-1, ... (--actor-id 0, 1, ...). Slurm places
# ranks in blocks, so the first node runs the services. Every process gets the command line of
# deploy/launch.sh: --config RUN_DIR/config.textproto (a copy of the config; on several nodes
# RUN_DIR/slurm/node-<node>.textproto, below) and, but for the actors, --run-dir RUN_DIR;
# --domain N when given; the learner --resume when the run has a checkpoint, the model server
# always --resume; the monitor --plain, to RUN_DIR/logs/monitor.log. deploy/slurm/task.sh runs
# each one, restarting crashes with backoff (--max-restarts times) and stopping the cluster as
# launch.sh does. Before that, deploy/slurm/node-config.sh runs once per node: it checks
# net.core.rmem_max against dds.receive_buffer_mb (printing the sysctl command to run) and, on
# several nodes, writes RUN_DIR/slurm/node-<node>.textproto, the config plus a
# "# socnav-overlay" setting dds.peers (every node) and dds.interface (this node).
#
# Watch it in RUN_DIR/logs/monitor.log, in this job's output (what started, restarted,
# stopped) or live: srun --jobid <job> --overlap <build>/monitor/socnav-monitor --config
# RUN_DIR/config.textproto [--domain N] (on several nodes the config of the node it runs on,
# RUN_DIR/slurm/node-<node>.textproto). Stop it with scancel --signal=TERM <job>: each process
# gets SIGTERM and ends in its own time (the learner checkpoints), then the job completes; plain
# scancel also sends SIGTERM but SIGKILLs after Slurm's KillWait. SIGTERM also comes 120 s
# before the time limit (--signal below).
# Submitting again with the same --run-dir continues the run: the replay recovers its log, the
# learner resumes from its newest checkpoint (policy versions keep increasing), the model server
# reloads its ensemble. Exit status 0 after such a stop or when the learner finished, else that
# of the process that failed (see RUN_DIR/slurm/failed-<job>).
#
#SBATCH --job-name=socnav
#SBATCH --ntasks=7
#SBATCH --signal=TERM@120
#SBATCH --output=socnav-%j.out
set -euo pipefail

if [[ -z "${SLURM_JOB_ID:-}" ]]; then
  echo "socnav.sbatch: submit it with sbatch (see its header), e.g." >&2
  echo "  sbatch --ntasks=7 deploy/slurm/socnav.sbatch" >&2
  exit 2
fi

# The checkout: $SOCNAV_ROOT, else the script's own path as Slurm recorded it, else the
# submission directory.
root=${SOCNAV_ROOT:-}
if [[ -z "$root" ]]; then
  script=$(scontrol show job "$SLURM_JOB_ID" 2>/dev/null | sed -n 's/^ *Command=\([^ ]*\).*/\1/p')
  [[ "${script:-/}" == /* ]] || script="${SLURM_SUBMIT_DIR:-.}/$script"  # relative to sbatch's
  if [[ -f "${script:-}" && -f "$(dirname "$script")/task.sh" ]]; then
    root=$(dirname "$script")/../..
  elif [[ -f "${SLURM_SUBMIT_DIR:-.}/deploy/slurm/task.sh" ]]; then
    root=$SLURM_SUBMIT_DIR
  else
    echo "socnav.sbatch: cannot find the socnav checkout; set SOCNAV_ROOT" >&2
    exit 2
  fi
fi
root=$(readlink -f "$root")
# shellcheck source=deploy/lib.sh
source "$root/deploy/lib.sh"

config=${SOCNAV_CONFIG:-$root/deploy/configs/quickstart.textproto}
run_dir=${SOCNAV_RUN_DIR:-}
build_dir=${SOCNAV_BUILD_DIR:-$root/build/release}
domain=${SOCNAV_DOMAIN:-}
duration_s=${SOCNAV_DURATION_S:-0}
max_restarts=${SOCNAV_MAX_RESTARTS:-3}

bad_usage() {
  echo "socnav.sbatch: $*" >&2
  exit 2
}

while [[ $# -gt 0 ]]; do
  [[ $# -ge 2 && -n "$2" ]] || bad_usage "$1 needs a value"
  case "$1" in
    --config) config=$2 ;;
    --run-dir) run_dir=$2 ;;
    --build-dir) build_dir=$2 ;;
    --domain) domain=$2 ;;
    --duration-s) duration_s=$2 ;;
    --max-restarts) max_restarts=$2 ;;
    *) bad_usage "unknown option '$1'" ;;
  esac
  shift 2
done

fixed=(replay monitor learner modelserver robot)
ntasks=${SLURM_NTASKS:-1}
actors=$((ntasks - ${#fixed[@]}))
[[ "$actors" -ge 1 ]] ||
  bad_usage "--ntasks $ntasks leaves no actor: the cluster needs ${#fixed[@]} + N tasks, N >= 1"
[[ "$duration_s" =~ ^[0-9]+$ ]] ||
  bad_usage "--duration-s must be a whole number of seconds (0: until scancel), not '$duration_s'"
[[ -z "$domain" || ("$domain" =~ ^[0-9]+$ && "$domain" -le 232) ]] ||
  bad_usage "--domain must be a DDS domain id from 0 to 232, not '$domain'"
[[ "$max_restarts" =~ ^[0-9]+$ ]] || bad_usage "--max-restarts must be a whole number"
[[ -f "$config" ]] || bad_usage "no config file '$config'"
config=$(readlink -f "$config")
build_dir=$(readlink -m "$build_dir")
for bin in common/socnav-config replay/socnav-replay monitor/socnav-monitor \
  learner/socnav-learner modelserver/socnav-modelserver actors/socnav-robot actors/socnav-actor; do
  if [[ ! -x "$build_dir/$bin" ]]; then
    echo "socnav.sbatch: no executable $build_dir/$bin; build it with:" >&2
    echo "  cmake --build $build_dir --target $(basename "$bin")" >&2
    exit 1
  fi
done

# Without --run-dir: runs/<run.name of the config (its default when unset)>-<UTC time>-job<id>.
if [[ -z "$run_dir" ]]; then
  run_name=$("$build_dir/common/socnav-config" --config "$config" --print-field run.name)
  run_name="${run_name//[^A-Za-z0-9._-]/_}"
  run_dir="$root/$(run_dir_name "$run_name")-job$SLURM_JOB_ID"
fi
run_dir=$(readlink -m "$run_dir")
mkdir -p "$run_dir/logs" "$run_dir/slurm"
rm -f "$run_dir"/slurm/ready-* "$run_dir/slurm/failed-$SLURM_JOB_ID" "$run_dir"/slurm/node-*
cp "$config" "$run_dir/config.textproto"
if [[ "${SOCNAV_SECURITY:-on}" != off ]] && [[ -z "$("$build_dir/common/socnav-config" \
  --config "$config" --print-field dds.security.directory)" ]]; then
  ensure_identities "$run_dir/identities" "$run_dir/logs/make-identities.log" || {
    echo "socnav.sbatch: make-identities.sh failed; see $run_dir/logs/make-identities.log" >&2
    exit 1
  }
  secured="$(secure_config "$config" "$run_dir/identities" "socnav.sbatch")"
  printf '%s\n' "$secured" >"$run_dir/config.textproto"
  echo "socnav.sbatch: DDS Security on, identities in $run_dir/identities (SOCNAV_SECURITY=off:" \
    "without)"
fi
# Weights are signed on every run: the run's keys/ unless the config names keys of its own (the
# run directory is on a filesystem every node shares, as the checkpoints are).
signed="$(signed_config "$run_dir/config.textproto" "$run_dir/keys" "socnav.sbatch" "$build_dir")"
printf '%s\n' "$signed" >"$run_dir/config.textproto"
echo "sbatch $(hostname -s) $$ job $SLURM_JOB_ID" >>"$run_dir/pids"

mapfile -t nodes < <(scontrol show hostnames "$SLURM_JOB_NODELIST")
echo "socnav.sbatch: job $SLURM_JOB_ID, $ntasks tasks on ${#nodes[@]} node(s)" \
  "(${nodes[*]}): ${fixed[*]} and $actors actors"
echo "socnav.sbatch: config $config, DDS domain ${domain:-from the config}, build $build_dir"
echo "socnav.sbatch: results in $run_dir (config.textproto, logs/, monitor.csv, slurm/)"
# Cyclone's ParticipantIndex auto takes indices 0 to MaxAutoParticipantIndex on each host
# (dds.processes_per_host, 32 by default); a process more than that on one node has no index. The
# busiest node's task count, plus 2 for a socnav-monitor or socnav-eval started there by hand, is
# written over a smaller setting.
tasks_per_node=$(awk -F, '{ for (i = 1; i <= NF; i++) { n = $i + 0; if (n > m) m = n } print m }' \
  <<<"${SLURM_TASKS_PER_NODE:-$ntasks}")
per_host=$("$build_dir/common/socnav-config" --config "$run_dir/config.textproto" \
  --print-field dds.processes_per_host)
needed=$((tasks_per_node + 2))
if [[ "$needed" -gt 119 ]]; then
  echo "socnav.sbatch: $tasks_per_node tasks on one node: Cyclone takes at most 117 processes" \
    "per host and domain; spread them (--ntasks-per-node=117 or fewer)" >&2
  exit 2
fi
if [[ "$per_host" -lt "$needed" ]]; then
  overlaid="$(with_overlay "$run_dir/config.textproto" \
    "$tasks_per_node tasks on the busiest node (socnav.sbatch)" \
    "dds { processes_per_host: $needed }")"
  printf '%s\n' "$overlaid" >"$run_dir/config.textproto"
fi

# Each node checks its receive buffer limit and writes its DDS config (several nodes).
if ! srun --nodes="${#nodes[@]}" --ntasks="${#nodes[@]}" --ntasks-per-node=1 \
  bash "$root/deploy/slurm/node-config.sh" "$run_dir/config.textproto" "$run_dir/slurm" \
  --build-dir "$build_dir"; then
  echo "socnav.sbatch: deploy/slurm/node-config.sh failed on a node (above); not starting" >&2
  exit 1
fi

# The rank -> role map for srun --multi-prog (%o: the rank's offset in its range).
multi_prog="$run_dir/slurm/multi-prog-$SLURM_JOB_ID.conf"
{
  echo "# socnav.sbatch, job $SLURM_JOB_ID: rank, then the command (deploy/slurm/task.sh ROLE)"
  for ((i = 0; i < ${#fixed[@]}; ++i)); do
    echo "$i bash $root/deploy/slurm/task.sh ${fixed[i]}"
  done
  echo "${#fixed[@]}-$((ntasks - 1)) bash $root/deploy/slurm/task.sh actor %o"
} >"$multi_prog"

end_ms=0
if [[ "$duration_s" -gt 0 ]]; then
  end_ms=$(($(date +%s%3N) + duration_s * 1000))
  echo "socnav.sbatch: running for $duration_s s" \
    "(scancel --signal=TERM $SLURM_JOB_ID to stop sooner)"
else
  echo "socnav.sbatch: running until scancel --signal=TERM $SLURM_JOB_ID or the time limit"
fi
export SOCNAV_BUILD_DIR=$build_dir SOCNAV_RUN_DIR=$run_dir SOCNAV_DOMAIN=$domain
export SOCNAV_END_MS=$end_ms SOCNAV_MAX_RESTARTS=$max_restarts

status=0
srun --ntasks="$ntasks" --kill-on-bad-exit=0 --label --multi-prog "$multi_prog" || status=$?
if [[ -s "$run_dir/slurm/failed-$SLURM_JOB_ID" ]]; then
  echo "socnav.sbatch: the cluster stopped because of:" >&2
  sed 's/^/  /' "$run_dir/slurm/failed-$SLURM_JOB_ID" >&2
  [[ "$status" -ne 0 ]] || status=1
fi
echo "socnav.sbatch: cluster stopped (srun exit status $status); results in $run_dir"
exit "$status"
