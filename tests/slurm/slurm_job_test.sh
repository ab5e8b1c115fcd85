#!/usr/bin/env bash
# Slurm.SmokeClusterRunsAsOneJob: runs the smoke cluster as one Slurm job on this machine and
# checks that it trained. It starts its own munged, slurmctld and slurmd on loopback (127.0.0.1,
# node "localhost", two free ports from 20000 to 32000) with a config, munge key and state
# directories it makes in a temporary directory, submits deploy/slurm/socnav.sbatch with 7 tasks
# (replay, monitor, learner, model server, robot, two actors) on DDS domain 90 with the smoke
# world and small networks (tests/support/cluster_config.h) and learner.max_updates 24, waits
# for the job (bounded), and checks (tests/slurm/slurm_lib.sh): the job completed with exit 0,
# stopped by the learner finishing; each rank started its process (ranks 5 and 6 actor-0 and
# actor-1); node-config.sh reported a loopback DDS config; the learner published policy version 2
# or later and each actor ran such a version; the replay stored transitions (log and directory)
# from both actors (monitor.csv); the robot swapped weights in; the monitor wrote its log and
# CSV; no sanitizer reports. A second job on the same run directory (max_updates 36) must
# continue the run: the learner resumes from its checkpoint and its policy versions go on. Every
# daemon and process it started is stopped by PID at the end (the job's processes too, from the
# run's pids file; any left after a job is a failure); the temporary directory is removed when
# the test passes (unless SOCNAV_TEST_KEEP is set) and kept when it fails.
#
# Usage: tests/slurm/slurm_job_test.sh BUILD_DIR SOURCE_DIR
# Needs Debian's slurm-wlm and munge (deploy/setup.sh installs them) and root (slurmd runs each
# job as its user): exit 77, skipped, without it.
set -euo pipefail
# shellcheck source=tests/slurm/slurm_lib.sh
source "$(dirname "$(readlink -f "$0")")/slurm_lib.sh"
slurm_init slurm_job_test 90 "$@"
slurm_start_munge
slurm_pick_ports
slurm_write_conf localhost=127.0.0.1:8
slurm_start

# --- the first job: train from scratch ---
slurm_run_job 24
job1=$job
slurm_check_job "$job1"
slurm_check_trained "$job1"
version1=$slurm_learner_version

# --- the second job, same run directory: it continues the run ---
slurm_run_job 36
job2=$job
slurm_check_job "$job2"
logs="$run_dir/logs"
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
