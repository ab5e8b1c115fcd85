#!/usr/bin/env bash
# The main job: installs what is missing, builds (Release), then trains a policy end to end on
# this machine: socnav-replay, socnav-modelserver, socnav-learner, 2 socnav-actor, socnav-robot
# and the live socnav-monitor (deploy/launch.sh --all), then prints a summary of the run.
# Usage: deploy/run.sh [config.textproto] [duration_s]
#   config: default deploy/configs/quickstart.textproto
#   duration_s: default 900 (15 min) for the quickstart, 0 (until Ctrl-C) for any other config
# Results land in runs/<config name>-<UTC time>/ (see docs/results-guide.md).
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
config="${1:-deploy/configs/quickstart.textproto}"
name="$(basename "$config" .textproto)"
if [[ $name == quickstart ]]; then default_duration=900; else default_duration=0; fi
duration_s="${2:-$default_duration}"
started=$SECONDS
bash deploy/setup.sh --preset release
echo "run.sh: install and build took $((SECONDS - started)) s"

# Cyclone's socket receive buffer (dds.receive_buffer_mb, default 8) must be allowed by
# net.core.rmem_max, or every process exits 3 (DESIGN.md §3); Debian's default is 208 KiB.
buffer_mb=$(build/release/common/socnav-config --config "$config" \
  --print-field dds.receive_buffer_mb)
buffer_bytes=$(( buffer_mb * 1024 * 1024 ))
if (( $(cat /proc/sys/net/core/rmem_max) < buffer_bytes )); then
  echo "run.sh: raising net.core.rmem_max to $buffer_bytes for DDS (dds.receive_buffer_mb)"
  as_root sysctl -w "net.core.rmem_max=$buffer_bytes" || {
    echo "run.sh: could not raise net.core.rmem_max; run 'sysctl -w net.core.rmem_max=$buffer_bytes' as root or lower dds.receive_buffer_mb in $config" >&2
    exit 1
  }
fi
out="$(run_dir_name "$name")"
if [[ $duration_s == 0 ]]; then
  echo "run.sh: training with $config until Ctrl-C; results in $out"
else
  echo "run.sh: training with $config for $duration_s s ($((duration_s / 60)) min); results in $out"
fi
status=0
# A 60 s grace lets the learner finish its final evaluation after SIGTERM.
deploy/launch.sh --all --config "$config" --duration-s "$duration_s" --run-dir "$out" \
  --grace-s 60 || status=$?
deploy/summarize_run.sh "$out" || true
exit "$status"
