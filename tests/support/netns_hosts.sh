# shellcheck shell=bash
# Network namespaces as the "hosts" of a multi-host DDS run on one machine, for the tests and
# benchmarks of that path (source it; it defines functions and the variables they share, and
# runs nothing). netns_hosts_up K X makes K namespaces socnav-<pid>-h0 .. socnav-<pid>-h<K-1>
# (<pid>: the sourcing shell's), each with lo up and one veth `eth0` addressed 10.X.0.<i+1>/24,
# all joined by the bridge br0 in one more namespace, socnav-<pid>-br. Both ends of every veth
# are made inside those namespaces: the root namespace's interfaces and any namespace this shell
# did not make are never touched.
# netns_host_exec I CMD... runs CMD in host I; netns_host_spawn I LOG CMD... starts it there in
# the background and records its PID; netns_hosts_stop PID... ends such PIDs; netns_hosts_down
# (trap it on EXIT) ends every PID still recorded and deletes the namespaces made. Needs
# iproute2 and root (CAP_SYS_ADMIN and CAP_NET_ADMIN): without them netns_hosts_up prints why
# and returns 77, the status a test exits with to show as skipped.
#
# Usage:
#   source tests/support/netns_hosts.sh
#   trap netns_hosts_down EXIT
#   netns_hosts_up 3 193 || exit   # hosts 10.193.0.1-3 (netns_hosts_addresses); 77: cannot
#   netns_host_spawn 0 replay.log build/release/replay/socnav-replay --config c.textproto ...
#   replay_pid=$netns_spawned_pid
#   netns_hosts_stop "$replay_pid"; echo "exit status ${netns_hosts_status[$replay_pid]}"

netns_hosts_names=()      # host namespaces, host i at index i
netns_hosts_addresses=()  # host i's address on eth0
netns_hosts_made=()       # every namespace made, the bridge's first
netns_hosts_pids=()       # PIDs netns_host_spawn started and no one has reaped yet
netns_spawned_pid=""      # the PID of the newest netns_host_spawn
declare -gA netns_hosts_status=()  # PID -> wait status, once netns_hosts_stop reaped it
netns_hosts_grace_s=10    # seconds netns_hosts_stop waits after SIGTERM before SIGKILL

# Makes $1 hosts on 10.$2.0.0/24 (see the header) and sets netns_hosts_names and
# netns_hosts_addresses. Returns 0; 77, after printing the ip command that failed and why (and
# removing what it made), when namespaces, veths or a bridge cannot be made here; 1 for a bad
# argument or a namespace of that name that exists already (left by an earlier run).
netns_hosts_up() {
  local count=$1 subnet=$2 prefix="socnav-$$" bridge i name
  if [[ ! "$count" =~ ^[1-9][0-9]?$ || ! "$subnet" =~ ^[0-9]+$ || "$subnet" -gt 255 ]]; then
    echo "netns_hosts_up: usage: netns_hosts_up HOSTS(1-99) SUBNET(0-255)" >&2
    return 1
  fi
  if ! command -v ip >/dev/null; then
    echo "netns_hosts: no ip command (apt-get install iproute2): cannot make network namespaces" >&2
    return 77
  fi
  bridge="$prefix-br"
  for ((i = -1; i < count; ++i)); do
    name="$prefix-h$i"
    [[ "$i" -ge 0 ]] || name="$bridge"
    if [[ -e "/run/netns/$name" ]]; then
      echo "netns_hosts: network namespace $name exists already (an earlier run's?);" \
        "left alone: remove it with 'ip netns delete $name'" >&2
      return 1
    fi
  done
  netns_hosts_ip netns add "$bridge" || return 77
  netns_hosts_made+=("$bridge")
  { netns_hosts_ip -n "$bridge" link add br0 type bridge &&
    netns_hosts_ip -n "$bridge" link set br0 up; } || { netns_hosts_delete; return 77; }
  for ((i = 0; i < count; ++i)); do
    name="$prefix-h$i"
    netns_hosts_ip netns add "$name" || { netns_hosts_delete; return 77; }
    netns_hosts_made+=("$name")
    netns_hosts_names+=("$name")
    netns_hosts_addresses+=("10.$subnet.0.$((i + 1))")
    netns_hosts_wire "$bridge" "$i" "10.$subnet.0.$((i + 1))" || { netns_hosts_delete; return 77; }
  done
}

# Joins host $2 (namespace netns_hosts_names[$2]) to the bridge of namespace $1 with address $3:
# the veth's host end is made as eth0 inside the host, its bridge end as h<$2> by the bridge.
netns_hosts_wire() {
  local bridge=$1 i=$2 address=$3 name=${netns_hosts_names[$2]}
  netns_hosts_ip -n "$bridge" link add "h$i" type veth peer name eth0 netns "$name" || return 1
  netns_hosts_ip -n "$bridge" link set "h$i" master br0 up || return 1
  netns_hosts_ip -n "$name" link set lo up || return 1
  netns_hosts_ip -n "$name" addr add "$address/24" dev eth0 || return 1
  netns_hosts_ip -n "$name" link set eth0 up
}

# Runs `ip "$@"`; on failure prints the command and ip's message with what it needs, and fails.
netns_hosts_ip() {
  local out
  if ! out=$(ip "$@" 2>&1); then
    echo "netns_hosts: cannot make the network namespace hosts: 'ip $*' failed:" \
      "${out:-no message} (it needs root: CAP_SYS_ADMIN and CAP_NET_ADMIN, and veth and bridge" \
      "support)" >&2
    return 1
  fi
}

# Runs the command "${@:2}" in host $1 (in the foreground; its status is returned).
netns_host_exec() {
  local host=$1
  shift
  ip netns exec "${netns_hosts_names[$host]}" "$@"
}

# Starts the command "${@:3}" in host $1 in the background, stdout and stderr appended to file
# $2; records its PID (ip netns exec becomes the command: the PID is the command's) for
# netns_hosts_stop and netns_hosts_down, and sets netns_spawned_pid to it. Call it in this shell,
# not in $(...): a subshell's record is lost.
netns_host_spawn() {
  local host=$1 log=$2
  shift 2
  ip netns exec "${netns_hosts_names[$host]}" "$@" >>"$log" 2>&1 &
  netns_spawned_pid=$!
  netns_hosts_pids+=("$netns_spawned_pid")
}

# Ends the recorded PIDs "$@": SIGTERM to each, SIGKILL to those still running
# netns_hosts_grace_s later; reaps them into netns_hosts_status (PID -> wait status) and drops
# them from the record. PIDs it did not start are ignored.
netns_hosts_stop() {
  local p status deadline alive kept=() targets=()
  for p in "$@"; do
    [[ " ${netns_hosts_pids[*]} " == *" $p "* ]] && targets+=("$p")
  done
  [[ ${#targets[@]} -gt 0 ]] || return 0
  for p in "${targets[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  deadline=$((SECONDS + netns_hosts_grace_s))
  while :; do
    alive=()
    for p in "${targets[@]}"; do
      kill -0 "$p" 2>/dev/null && alive+=("$p")
    done
    [[ ${#alive[@]} -gt 0 ]] || break
    if [[ "$SECONDS" -ge "$deadline" ]]; then
      echo "netns_hosts: pid(s) ${alive[*]} still running ${netns_hosts_grace_s} s after SIGTERM;" \
        "SIGKILL" >&2
      kill -KILL "${alive[@]}" 2>/dev/null || true
      deadline=$((SECONDS + 3600))
    fi
    sleep 0.1
  done
  for p in "${targets[@]}"; do
    status=0
    wait "$p" 2>/dev/null || status=$?
    # shellcheck disable=SC2034 # the caller reads it
    netns_hosts_status[$p]=$status
  done
  for p in "${netns_hosts_pids[@]}"; do
    [[ " ${targets[*]} " == *" $p "* ]] || kept+=("$p")
  done
  netns_hosts_pids=("${kept[@]}")
}

# Deletes the namespaces netns_hosts_up made (the veths and the bridge go with them).
netns_hosts_delete() {
  local i
  for ((i = ${#netns_hosts_made[@]} - 1; i >= 0; --i)); do
    ip netns delete "${netns_hosts_made[i]}" 2>/dev/null ||
      echo "netns_hosts: could not delete network namespace ${netns_hosts_made[i]}" >&2
  done
  netns_hosts_made=()
  netns_hosts_names=()
  netns_hosts_addresses=()
}

# Ends every PID still recorded (netns_hosts_stop), then deletes the namespaces; keeps the
# caller's exit status, so it can be the EXIT trap or part of one.
netns_hosts_down() {
  local status=$?
  netns_hosts_stop "${netns_hosts_pids[@]}"
  netns_hosts_delete
  return "$status"
}
