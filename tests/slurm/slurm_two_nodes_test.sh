#!/usr/bin/env bash
# Slurm.SmokeClusterSpansTwoNodes: runs the smoke cluster as ONE Slurm job over TWO slurmd, each
# in its own network namespace host (tests/support/netns_hosts.sh, 10.207.0.0/24), and checks
# that it trained across both. Host 0 (10.207.0.1) runs slurmctld and slurmd "n0" (6 CPUs),
# host 1 (10.207.0.2) slurmd "n1" (1 CPU); one munged on this machine serves both through its
# Unix socket; the Slurm commands run in host 0. Each daemon and command enters only its host's
# network namespace (nsenter --net): `ip netns exec` also gives it a mount namespace with a fresh
# /sys, without /sys/fs/cgroup, and slurmd 22.05 then exits ("Unable to initialize cgroup
# plugin") although proctrack/linuxproc and task/none use no cgroups. It submits
# deploy/slurm/socnav.sbatch with --nodes=2 and 7 tasks on DDS domain 207 with the smoke world,
# small networks and learner.max_updates 24 (as tests/slurm/slurm_job_test.sh's first job; both
# use tests/slurm/slurm_lib.sh): the 7 one-CPU tasks fill the 7 CPUs in order, so n0 runs ranks
# 0-5 (replay, monitor, learner, model server, robot, actor-0) and n1 rank 6 (actor-1). While
# the job runs it records the network namespace of every task and process of the run's pids
# file. Checks: the job completed with exit 0 on n0 and n1, ended by the learner finishing; the
# role mapping line names both nodes; each rank started its process on its node with that
# node's config (RUN_DIR/slurm/node-<node>.textproto); node-config.sh reported on each node a
# two-node config, unicast peers 10.207.0.1 and 10.207.0.2 and its own address as interface;
# every task and process ran in its node's namespace; the learner published policy version 2 or
# later and both actors ran such a version (actor-1 on n1: the weights crossed the hosts); the
# replay stored batches of both actors (monitor.csv: watermarks of two actors, each actor's
# acknowledged_sequence 1 or more: actor-1's batches reached n0, the replay's answer n1); the
# robot swapped weights in; the monitor wrote; no sanitizer reports; nothing of the job left
# running. Every daemon and process it started is stopped by PID and the namespaces deleted at
# the end; the temporary directory is removed when the test passes (unless SOCNAV_TEST_KEEP is
# set) and kept when it fails.
#
# Usage: tests/slurm/slurm_two_nodes_test.sh BUILD_DIR SOURCE_DIR
# Needs Debian's slurm-wlm and munge, nsenter and root (slurmd runs each job as its user;
# network namespaces): exit 77, skipped, without root or when namespaces cannot be made.
set -euo pipefail
# shellcheck source=tests/slurm/slurm_lib.sh
source "$(dirname "$(readlink -f "$0")")/slurm_lib.sh"
slurm_init slurm_two_nodes_test 207 "$@"
# shellcheck source=tests/support/netns_hosts.sh
source "$source_dir/tests/support/netns_hosts.sh"
command -v nsenter >/dev/null || die "no nsenter: install util-linux"

# Node n<i> is host i: its commands enter only that host's network namespace.
slurm_node_prefix() {
  slurm_prefix=(nsenter "--net=/run/netns/${netns_hosts_names[${1#n}]}")
}

# Deletes the namespaces once the daemons in them have stopped.
slurm_after_daemons() { netns_hosts_down; }

declare -A ran_in=()  # "<name> <node>" of the run's pids file -> network namespace seen

# Records the network namespace of each task and process in the run's pids file not seen yet.
record_namespaces() {
  local name node p ns
  [[ -f "$run_dir/pids" ]] || return 0
  while read -r name node p _; do
    [[ "$name" != sbatch && "$p" =~ ^[0-9]+$ && -z "${ran_in["$name $node"]:-}" ]] || continue
    ns=$(ip netns identify "$p" 2>/dev/null) || continue
    [[ -z "$ns" ]] || ran_in["$name $node"]=$ns
  done <"$run_dir/pids"
}
slurm_job_tick() { record_namespaces; }

netns_hosts_up 2 "$domain" || {
  status=$?
  [[ "$status" != 77 ]] ||
    say "SKIPPED: cannot make network namespace hosts here (netns_hosts says why)"
  exit "$status"
}
say "hosts ${netns_hosts_names[*]} at ${netns_hosts_addresses[*]}"
slurm_start_munge
# The namespaces are new: Slurm's default ports are free in them.
slurm_ctld_port=6817
slurm_slurmd_port=6818
slurm_write_conf "n0=${netns_hosts_addresses[0]}:6" "n1=${netns_hosts_addresses[1]}:1"
slurm_start

slurm_run_job 24 --nodes=2
record_namespaces
slurm_check_job "$job"

# Every task (task-<process>) and process ran in the namespace of the node it reported.
for ((rank = 0; rank < slurm_ntasks; ++rank)); do
  process=$(slurm_rank_role "$rank")
  node=$(slurm_rank_node "$rank")
  for name in "task-$process" "$process"; do
    [[ -n "${ran_in["$name $node"]:-}" ]] ||
      die "$name on $node: not seen running (run/pids: $(grep -c . "$run_dir/pids") lines)"
    [[ "${ran_in["$name $node"]}" == "${netns_hosts_names[${node#n}]}" ]] ||
      die "$name ran in network namespace '${ran_in["$name $node"]}', not $node's" \
        "(${netns_hosts_names[${node#n}]})"
  done
done
say "each task and process ran in its node's network namespace (n0: ranks 0-5, n1: rank 6)"
slurm_check_trained "$job"
passed=1
say "PASS in $((SECONDS - started)) s"
