#!/usr/bin/env bash
# One task per node of deploy/slurm/socnav.sbatch, before the cluster starts: checks that this
# node's net.core.rmem_max allows the config's dds.receive_buffer_mb and, for a job on several
# nodes, writes this node's config: the run's config plus a "# socnav-overlay" line and
#   dds { peers: [<every node of the job, this one too>] interface: "<this node's address>" }
# which common/dds/cyclone_config.cc turns into Cyclone's unicast <Peers> and <Interfaces>
# (ParticipantIndex auto). A job on one node needs no overlay: the config's loopback default.
#
# Usage: node-config.sh RUN_CONFIG OUT_DIR [--self NAME] [--nodes NAME=ADDR,NAME=ADDR,...]
#          [--build-dir D]
#
# Writes OUT_DIR/node-<NAME>.textproto (several nodes only) and prints one line saying what it
# did. NAME is the Slurm node name ($SLURMD_NODENAME). The nodes are the job's
# (scontrol show hostnames "$SLURM_JOB_NODELIST"), each at its NodeAddr (scontrol show node),
# resolved with getent; --self and --nodes replace those (to try it outside a job). The config is
# read with D/common/socnav-config (--build-dir; default this checkout's build/release).
# This node's address is the source address of its route to the first other node, or the
# address of $SOCNAV_DDS_INTERFACE (an interface name such as eth0, or an address) when set.
# Exit status: 0; 1 when a node's address cannot be found; 2 for bad arguments or a config
# socnav-config rejects; 3 when net.core.rmem_max is so low
# that every process here would exit 3 (the kernel grants at most twice rmem_max), after printing
# the sysctl command to run (also printed, as a warning only, when it is below the buffer).
set -euo pipefail

usage() {
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
}

[[ $# -ge 2 ]] || { usage >&2; exit 2; }
run_config=$1
out_dir=$2
shift 2
self="${SLURMD_NODENAME:-$(hostname -s)}"
nodes_arg=""
build_dir="$(dirname "$(readlink -f "$0")")/../../build/release"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --self) self="$2"; shift 2 ;;
    --nodes) nodes_arg="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    *) echo "node-config.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

say() { echo "node-config $self: $*" >&2; }

# dds.receive_buffer_mb of the config: the last one set (an overlay's wins), default 8.
buffer_mb=$("$build_dir/common/socnav-config" --config "$run_config" \
  --print-field dds.receive_buffer_mb)
buffer_bytes=$((buffer_mb * 1024 * 1024))
rmem_max=$(cat /proc/sys/net/core/rmem_max)
if ((rmem_max < buffer_bytes)); then
  say "net.core.rmem_max is $rmem_max, below the $buffer_bytes bytes of" \
    "dds.receive_buffer_mb $buffer_mb: as root on $self run" \
    "'sysctl -w net.core.rmem_max=$buffer_bytes'" \
    "(and net.core.rmem_max=$buffer_bytes in /etc/sysctl.d/ to keep it)"
  if ((buffer_bytes > 2 * rmem_max)); then
    say "every socnav process would exit 3 (no DDS domain) here; not starting"
    exit 3
  fi
fi

# The job's nodes as "NAME ADDR" lines.
node_lines() {
  local entry name addr
  if [[ -n "$nodes_arg" ]]; then
    tr ',' '\n' <<<"$nodes_arg" | while IFS= read -r entry; do
      if [[ -n "$entry" ]]; then echo "${entry%%=*} ${entry#*=}"; fi
    done
    return
  fi
  scontrol show hostnames "$SLURM_JOB_NODELIST" | while IFS= read -r name; do
    addr=$(scontrol -o show node "$name" | sed -n 's/.* NodeAddr=\([^ ]*\).*/\1/p')
    echo "$name ${addr:-$name}"
  done
}

# The IPv4 address of host name or address $1 ("" when it does not resolve).
resolve() {
  { getent ahostsv4 "$1" || true; } | awk 'NR == 1 { print $1 }'
}

mapfile -t nodes < <(node_lines)
if [[ ${#nodes[@]} -le 1 ]]; then
  say "one node: loopback DDS (no peers), receive buffer $buffer_mb MiB," \
    "rmem_max $rmem_max"
  exit 0
fi

# This node's address: the interface given, else the source of its route to another node.
own=""
if [[ -n "${SOCNAV_DDS_INTERFACE:-}" ]]; then
  if [[ "$SOCNAV_DDS_INTERFACE" =~ ^[0-9.]+$ ]]; then
    own=$SOCNAV_DDS_INTERFACE
  else
    own=$(ip -o -4 addr show dev "$SOCNAV_DDS_INTERFACE" |
      awk 'NR == 1 { sub(/\/.*/, "", $4); print $4 }')
  fi
else
  for line in "${nodes[@]}"; do
    [[ "${line%% *}" == "$self" ]] && continue
    other=$(resolve "${line#* }")
    [[ -n "$other" ]] || continue
    own=$(ip -o -4 route get "$other" | sed -n 's/.* src \([0-9.]*\).*/\1/p')
    break
  done
fi
if [[ -z "$own" || "$own" == 127.* ]]; then
  say "cannot find this node's address towards the others (got '${own}');" \
    "set SOCNAV_DDS_INTERFACE to the interface the nodes share (e.g. eth0)"
  exit 1
fi

peers=()
for line in "${nodes[@]}"; do
  name=${line%% *}
  if [[ "$name" == "$self" ]]; then
    peers+=("\"$own\"")
    continue
  fi
  addr=$(resolve "${line#* }")
  if [[ -z "$addr" ]]; then
    say "node $name (address ${line#* }) does not resolve"
    exit 1
  fi
  peers+=("\"$addr\"")
done
mkdir -p "$out_dir"
out="$out_dir/node-$self.textproto"
peer_list=$(IFS=,; echo "${peers[*]}")
interface=${SOCNAV_DDS_INTERFACE:-$own}
{
  cat "$run_config"
  printf '\n# socnav-overlay: Cyclone DDS peers of node %s (deploy/slurm/node-config.sh)\n' "$self"
  printf 'dds { peers: [%s] interface: "%s" }\n' "${peer_list//,/, }" "$interface"
} >"$out.tmp"
mv "$out.tmp" "$out"
say "${#nodes[@]} nodes: peers [${peer_list//,/, }], interface $interface, receive buffer" \
  "$buffer_mb MiB, rmem_max $rmem_max; wrote $out"
