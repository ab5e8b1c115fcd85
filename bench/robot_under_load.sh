#!/usr/bin/env bash
# The robot under load: how many control ticks socnav-robot misses at each rate in RATES while
# the whole local cluster trains beside it (deploy/launch.sh --all with ACTORS actors, no monitor
# table; the config with `robot { rate_hz: R }` appended), DURATION seconds per rate. A tick is
# missed when it ends after its deadline (its release plus the period). From each run's
# monitor.csv, the robot's last reported ticks and missed_deadlines, its worst tick and the worst
# of each phase (max_tick_ms, max_sense_ms, max_policy_ms, max_actuate_ms; max_wake_late_ms: the
# latest the control thread woke after a release) and whether its control thread ran SCHED_FIFO
# (realtime) with its memory locked (memory_locked). Prints a table, `figure:
# robot_missed_ticks_<R>hz M of T` and `figure: robot_max_<phase>_ms_<R>hz X` lines, and writes,
# to commit, <OUT>/robot_under_load.md (provenance from bench/provenance.sh and the table),
# <OUT>/results.csv (the table) and per rate <OUT>/<R>hz/ with robot-monitor.csv (the robot's
# rows of monitor.csv for the stats above, which the table is read from), bench-config.textproto,
# pids, launch.log and the first and last lines of robot.log. Ends only what it
# started: launch.sh, by PID (SIGTERM; launch.sh stops its processes). Exits 1 when a run failed
# or its robot reported nothing (the rest is measured and written all the same).
# usage: bench/robot_under_load.sh [BUILD_DIR]   (default build/release)
#   OUT=folder (docs/results/robot-under-load; rate R runs in runs/robot-under-load-<R>hz-<time>),
#   DURATION=seconds per rate (300), RATES="10 100",
#   ACTORS=actor processes (2), CONFIG=config (deploy/configs/quickstart.textproto),
#   DOMAIN=DDS domain id (191)
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=bench/lib.sh
source bench/lib.sh
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
build=${1:-build/release}
out=${OUT:-docs/results/robot-under-load}
duration=${DURATION:-300}
rates=${RATES:-10 100}
actors=${ACTORS:-2}
config=${CONFIG:-deploy/configs/quickstart.textproto}
domain=${DOMAIN:-191}
# OPENBLAS_NUM_THREADS too when set: it changes what the cluster beside the robot takes.
command_line="${OPENBLAS_NUM_THREADS:+OPENBLAS_NUM_THREADS=$OPENBLAS_NUM_THREADS }OUT=$out \
DURATION=$duration RATES=\"$rates\" ACTORS=$actors CONFIG=$config DOMAIN=$domain \
bench/robot_under_load.sh $build"
# The robot's stats read here, in the table's order (common/names.h, robot_stats).
stats="ticks missed_deadlines max_tick_ms max_sense_ms max_policy_ms max_actuate_ms \
max_wake_late_ms realtime memory_locked"

mkdir -p "$out"

# The robot's rows of monitor.csv $1 for the names in $stats, with the header (an empty file when
# $1 is missing: a launch that failed early).
robot_rows() {
  [[ -f $1 ]] || return 0
  awk -F, -v names="$stats" '
    BEGIN { n = split(names, name, " "); for (i = 1; i <= n; i++) want[name[i]] = 1 }
    NR == 1 || ($3 == "robot" && ($4 in want))' "$1"
}

# The robot's last value of each name in $stats in monitor.csv $1, space-separated in that
# order (milliseconds with two decimals, "n/a" for one it never reported), then its restarts
# (from pids file $2); either file may be missing (a launch that failed early).
robot_values() {
  local csv=$1 started=$2
  [[ -f $csv ]] || csv=/dev/null
  [[ -f $started ]] || started=/dev/null
  awk -F, -v names="$stats" '
    FILENAME == ARGV[2] { if ($0 ~ /^robot /) starts++; next }
    NR > 1 && $3 == "robot" { last[$4] = $5 }
    END {
      n = split(names, name, " ")
      for (i = 1; i <= n; i++) {
        if (!(name[i] in last)) printf "n/a "
        else if (name[i] ~ /_ms$/) printf "%.2f ", last[name[i]]
        else printf "%s ", last[name[i]]
      }
      print (starts > 0 ? starts - 1 : 0)
    }' "$csv" "$started"
}

failed=0
echo "rate_hz,period_ms,ticks,missed,missed_pct,max_tick_ms,max_sense_ms,max_policy_ms,\
max_actuate_ms,max_wake_late_ms,realtime,memory_locked,restarts" > "$out/results.csv"
rows=""
figures=""
launch_lines=""
for rate in $rates; do
  run=$(run_dir_name "robot-under-load-${rate}hz")
  mkdir -p "$run"
  with_overlay "$config" "the robot's rate (bench/robot_under_load.sh)" "robot { rate_hz: $rate }" \
    > "$run/bench-config.textproto"
  launch_command=(deploy/launch.sh --all --no-monitor --actors "$actors"
    --config "$run/bench-config.textproto" --run-dir "$run" --build-dir "$build"
    --duration-s "$duration" --domain "$domain")
  echo "robot_under_load: $rate Hz for $duration s: ${launch_command[*]}"
  launch_lines+="- $rate Hz: \`${launch_command[*]}\`"$'\n'
  "${launch_command[@]}" > /dev/null &
  pids=("$!")
  status=0
  wait "${pids[0]}" || status=$?
  pids=()
  if [[ $status != 0 ]]; then
    echo "robot_under_load.sh: launch.sh failed at $rate Hz (exit status $status);" \
      "see $run/logs/launch.log" >&2
    failed=1
  fi
  robot_rows "$run/monitor.csv" > "$run/robot-monitor.csv"
  read -r ticks missed tick sense policy actuate wake realtime locked restarts \
    < <(robot_values "$run/robot-monitor.csv" "$run/pids")
  if [[ $ticks == n/a ]]; then
    echo "robot_under_load.sh: the robot reported nothing at $rate Hz; see $run/logs/robot.log" >&2
    failed=1
  elif [[ " $sense $actuate $wake $realtime $locked " == *" n/a "* ]]; then
    echo "robot_under_load.sh: the robot at $rate Hz did not report every stat (n/a in the" \
      "table): is $build/actors/socnav-robot older than them?" >&2
  fi
  percent=$(awk -v m="$missed" -v t="$ticks" \
    'BEGIN { print (t + 0 > 0 ? sprintf("%.2f", 100 * m / t) : "n/a") }')
  period=$(awk -v r="$rate" 'BEGIN { printf "%g", 1000 / r }')
  rows+="| $rate | $period | $ticks | $missed | $percent | $tick | $sense | $policy | $actuate "
  rows+="| $wake | $realtime | $locked | $restarts |"$'\n'
  echo "$rate,$period,$ticks,$missed,$percent,$tick,$sense,$policy,$actuate,$wake,$realtime,\
$locked,$restarts" >> "$out/results.csv"
  # What this rate's run leaves to commit (whichever of its files the launch got to write).
  mkdir -p "$out/${rate}hz"
  cp "$run/robot-monitor.csv" "$run/bench-config.textproto" "$out/${rate}hz/"
  for file in pids logs/launch.log; do
    [[ ! -f $run/$file ]] || cp "$run/$file" "$out/${rate}hz/"
  done
  if [[ -f $run/logs/robot.log ]]; then
    lines=$(wc -l < "$run/logs/robot.log")
    if ((lines > 20)); then
      { head -n 10 "$run/logs/robot.log"; echo "[... $((lines - 20)) lines ...]"
        tail -n 10 "$run/logs/robot.log"; } > "$out/${rate}hz/robot.log"
    else
      cp "$run/logs/robot.log" "$out/${rate}hz/robot.log"
    fi
  fi
  figures+="figure: robot_missed_ticks_${rate}hz $missed of $ticks"$'\n'
  figures+="figure: robot_max_tick_ms_${rate}hz $tick"$'\n'
  figures+="figure: robot_max_sense_ms_${rate}hz $sense"$'\n'
  figures+="figure: robot_max_policy_ms_${rate}hz $policy"$'\n'
  figures+="figure: robot_max_actuate_ms_${rate}hz $actuate"$'\n'
  figures+="figure: robot_max_wake_late_ms_${rate}hz $wake"$'\n'
done

{
  echo "# The robot under load"
  echo
  provenance "$build" "$command_line"
  echo
  echo "Each rate's run:"
  echo
  printf '%s' "$launch_lines"
  echo
  echo "socnav-robot at each rate for $duration s while the whole cluster trains on the same"
  echo "machine (replay, model server, learner, $actors actors). A tick is missed when it ends"
  echo "after its deadline (release + period). The worst tick and the worst of each phase are"
  echo "maxima over the run in ms; wake-up is how late the control thread woke after a release."
  echo "realtime 1: the control thread ran SCHED_FIFO; memory locked 1: mlockall took. The values"
  echo "are the robot's last stats in the run's monitor.csv (after a restart, of its last start),"
  echo "read from \`<rate>hz/robot-monitor.csv\` here; the table is also in \`results.csv\`."
  echo
  echo "| rate Hz | period ms | ticks | missed | missed % | worst tick ms | worst sense ms | worst policy ms | worst actuate ms | worst wake-up ms | realtime | memory locked | restarts |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
  printf '%s' "$rows"
} > "$out/robot_under_load.md"
cat "$out/robot_under_load.md"
printf '%s' "$figures"
exit "$failed"
