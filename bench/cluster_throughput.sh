#!/usr/bin/env bash
# Cluster throughput for 1, 2 and 4 actors (deploy/launch.sh --all, one machine): env steps/s
# (all actors), learner updates/s, imagined transitions/s and policy lag in updates (learner
# updates minus the update at which the slowest actor's policy version was published) over the
# second half of a DURATION-second run, from the run's monitor.csv: medians of the per-second
# values, except env steps/s and imagined/s, which come in bursts (actors held back by STRICT
# step a window of batches at a time; rollouts a batch at a time) and are the growth of each
# actor's env_steps (summed) and of imagined_total over that half divided by its length.
# Each actor count runs once per mbpo.schedule in SCHEDULES (the config with `mbpo { schedule: S }`
# appended), so STRICT and FREE_RUNNING compare on the same machine in one run.
# The figures are computed from each run's monitor-extract.csv: the monitor.csv rows they read,
# plus one row at each end of the run (the second half is measured from the run's first and last
# seconds). With OUT, the results are written there to commit: summary.md (provenance from
# bench/provenance.sh, the launch commands, the table), results.csv (the table) and per run
# <schedule>-<actors>/ with monitor-extract.csv, bench-config.textproto and launch.log; the run
# directories themselves stay in runs/cluster-throughput-*.
# usage: bench/cluster_throughput.sh [BUILD_DIR]   (default build/release)
#   CONFIG=config (deploy/configs/quickstart.textproto), DURATION=seconds per run (120; the first
#   ensemble training alone takes ~35 s of a shared 2-core machine),
#   ACTOR_COUNTS="1 2 4", SCHEDULES="STRICT FREE_RUNNING", OUT=folder (none: print only);
#   relative paths are taken from the checkout's root
set -euo pipefail
# The command as given (the settings that change the figures, then the script), for provenance.
command_line=""
for var in OPENBLAS_NUM_THREADS ACTOR_COUNTS DURATION SCHEDULES CONFIG OUT; do
  [[ -z "${!var:-}" ]] || command_line+="$var=${!var} "
done
command_line+="bench/cluster_throughput.sh${*:+ $*}"
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
# shellcheck source=bench/provenance.sh
source bench/provenance.sh
build=${1:-build/release}
config=${CONFIG:-deploy/configs/quickstart.textproto}
duration=${DURATION:-120}
counts=${ACTOR_COUNTS:-1 2 4}
schedules=${SCHEDULES:-STRICT FREE_RUNNING}
out=${OUT:-}
publish_every=$("$build/common/socnav-config" --config "$config" \
  --print-field learner.publish_every)

# The rows of monitor.csv $1 that summarize reads, with the header and a row at the earliest and
# at the latest time of any process (summarize's window is the second half of that span), so
# that summarize gives the same figures from this extract as from the whole file.
extract() {
  awk -F, '
    NR == FNR { if (FNR > 1) { t = $1 + 0; if (lo == "" || t < lo) lo = t; if (hi == "" || t > hi) hi = t }; next }
    FNR == 1 { print; next }
    ($3 == "actor" && ($4 == "env_steps" || $4 == "policy_version")) ||
      ($3 == "learner" && ($4 == "updates_per_s" || $4 == "updates")) ||
      ($3 == "modelserver" && $4 == "imagined_total") { print; next }
    !first && $1 + 0 == lo { print; first = 1; next }
    !last && $1 + 0 == hi { print; last = 1 }' "$1" "$1"
}

# Over the second half of monitor.csv ($1): medians of env steps/s summed over actors, updates/s
# and the lag (updates - (slowest actor version - 1) * K); imagined/s from imagined_total.
summarize() {
  awk -F, -v k="$publish_every" '
    NR == 1 { next }
    { t = int($1); if (!t0 || t < t0) t0 = t; if (t > t1) t1 = t }
    $3 == "actor" && $4 == "env_steps" { steps[t, $2] = $5; actors[$2] = 1 }
    $3 == "actor" && $4 == "policy_version" { ver[t, $2] = $5 }
    $3 == "learner" && $4 == "updates_per_s" { ups[t] = $5 }
    $3 == "learner" && $4 == "updates" { upd[t] = $5 }
    $3 == "modelserver" && $4 == "imagined_total" { img[t] = $5 }
    function median(a, n,    i, j, x) {
      for (i = 2; i <= n; i++) { x = a[i]; for (j = i - 1; j >= 1 && a[j] > x; j--) a[j + 1] = a[j]; a[j + 1] = x }
      return n ? a[int((n + 1) / 2)] : 0
    }
    END {
      ns = nu = nl = 0
      ia = ib = -1
      for (t = t0 + int((t1 - t0) / 2); t <= t1; t++) {
        slow = -1
        for (p in actors) {
          if ((t, p) in steps) { if (!(p in sa)) { sa[p] = steps[t, p]; ta[p] = t }; sb[p] = steps[t, p]; tb[p] = t }
          if ((t, p) in ver && (slow < 0 || ver[t, p] < slow)) slow = ver[t, p]
        }
        if (t in ups) U[++nu] = ups[t]
        if (t in img) { if (ia < 0) ia = t; ib = t }
        if ((t in upd) && slow >= 1) L[++nl] = upd[t] - (slow - 1) * k
      }
      imagined = ib > ia ? (img[ib] - img[ia]) / (ib - ia) : 0
      env = 0
      for (p in sa) if (tb[p] > ta[p]) env += (sb[p] - sa[p]) / (tb[p] - ta[p])
      printf "%.1f %.2f %.1f %.0f\n", env, median(U, nu), imagined, median(L, nl)
    }' "$1"
}

if [[ -n $out ]]; then
  mkdir -p "$out"
  echo "schedule,actors,env_steps_per_s,updates_per_s,imagined_per_s,policy_lag_updates" \
    > "$out/results.csv"
fi
rows=""
launch_lines=""
figures=""
printf "%-13s %-7s %14s %12s %14s %12s\n" schedule actors env_steps/s updates/s imagined/s \
  lag_updates
for schedule in $schedules; do
  for n in $counts; do
    run="$(run_dir_name "cluster-throughput-$schedule-$n")"
    mkdir -p "$run"
    with_overlay "$config" "the schedule" "mbpo { schedule: $schedule }" \
      > "$run/bench-config.textproto"
    launch_command=(deploy/launch.sh --all --no-monitor --config "$run/bench-config.textproto"
      --actors "$n" --duration-s "$duration" --build-dir "$build" --run-dir "$run")
    launch_lines+="- $schedule, $n actors: \`${launch_command[*]}\`"$'\n'
    "${launch_command[@]}" > /dev/null
    extract "$run/monitor.csv" > "$run/monitor-extract.csv"
    read -r steps updates imagined lag < <(summarize "$run/monitor-extract.csv")
    printf "%-13s %-7s %14s %12s %14s %12s\n" "$schedule" "$n" "$steps" "$updates" "$imagined" \
      "$lag"
    figure="figure: cluster_${schedule}_${n}_actors env_steps_per_s=$steps updates_per_s=$updates imagined_per_s=$imagined policy_lag_updates=$lag"
    echo "$figure"
    figures+="$figure"$'\n'
    rows+="| $schedule | $n | $steps | $updates | $imagined | $lag |"$'\n'
    if [[ -n $out ]]; then
      echo "$schedule,$n,$steps,$updates,$imagined,$lag" >> "$out/results.csv"
      mkdir -p "$out/$schedule-$n"
      cp "$run/monitor-extract.csv" "$run/bench-config.textproto" "$run/logs/launch.log" \
        "$out/$schedule-$n/"
    fi
  done
done

[[ -n $out ]] || exit 0
{
  echo "# Cluster throughput by schedule and actor count"
  echo
  provenance "$build" "$command_line"
  echo
  echo "Each run (\`$config\` with \`mbpo { schedule: S }\` appended, $duration s):"
  echo
  printf '%s' "$launch_lines"
  echo
  echo "Over the second half of each run: env steps/s is the growth of each actor's env_steps,"
  echo "summed over the actors, and imagined/s the growth of the model server's imagined_total,"
  echo "each divided by the time; updates/s and the policy lag (learner updates minus the update"
  echo "at which the slowest actor's policy version was published, K = $publish_every) are medians"
  echo "of the per-second values. Every figure is computed from \`<schedule>-<actors>/monitor-extract.csv\`"
  echo "here (the monitor.csv rows it reads); the table is also in \`results.csv\`."
  echo
  echo "| schedule | actors | env steps/s (all actors) | learner updates/s | imagined/s | policy lag (updates) |"
  echo "|---|---|---|---|---|---|"
  printf '%s' "$rows"
  echo
  echo '```'
  printf '%s' "$figures"
  echo '```'
} > "$out/summary.md"
echo "wrote $out/summary.md"
