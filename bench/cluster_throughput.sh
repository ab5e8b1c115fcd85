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
# usage: bench/cluster_throughput.sh [BUILD_DIR]   (default build/release)
#   CONFIG=config (deploy/configs/quickstart.textproto), DURATION=seconds per run (120; the first
#   ensemble training alone takes ~35 s of a shared 2-core machine),
#   ACTOR_COUNTS="1 2 4", SCHEDULES="STRICT FREE_RUNNING"
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
build=${1:-build/release}
config=${CONFIG:-deploy/configs/quickstart.textproto}
duration=${DURATION:-120}
counts=${ACTOR_COUNTS:-1 2 4}
schedules=${SCHEDULES:-STRICT FREE_RUNNING}
publish_every=$("$build/common/socnav-config" --config "$config" \
  --print-field learner.publish_every)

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

printf "%-13s %-7s %14s %12s %14s %12s\n" schedule actors env_steps/s updates/s imagined/s \
  lag_updates
for schedule in $schedules; do
  for n in $counts; do
    out="$(run_dir_name "cluster-throughput-$schedule-$n")"
    mkdir -p "$out"
    with_overlay "$config" "the schedule" "mbpo { schedule: $schedule }" \
      > "$out/bench-config.textproto"
    deploy/launch.sh --all --no-monitor --config "$out/bench-config.textproto" --actors "$n" \
      --duration-s "$duration" --build-dir "$build" --run-dir "$out" > /dev/null
    read -r steps updates imagined lag < <(summarize "$out/monitor.csv")
    printf "%-13s %-7s %14s %12s %14s %12s\n" "$schedule" "$n" "$steps" "$updates" "$imagined" \
      "$lag"
    echo "figure: cluster_${schedule}_${n}_actors env_steps_per_s=$steps updates_per_s=$updates imagined_per_s=$imagined policy_lag_updates=$lag"
  done
done
