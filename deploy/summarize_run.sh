#!/usr/bin/env bash
# Prints what a finished socnav run did, from its run directory: the newest value of the key
# counters of every process (from the monitor's monitor.csv), the newest evaluation table the
# learner wrote, its success per scenario next to a random and a standing-still policy on the
# run's config (socnav-sim, the same number of rounds), and the paths of every PNG.
# Usage: deploy/summarize_run.sh RUN_DIR [BUILD_DIR]   (default build/release)
set -euo pipefail
here="$(dirname "$(readlink -f "$0")")"
# shellcheck source=deploy/lib.sh
source "$here/lib.sh"
run_dir=${1:?usage: deploy/summarize_run.sh RUN_DIR [BUILD_DIR]}
build_dir=${2:-$here/../build/release}
csv="$run_dir/monitor.csv"
[[ -f $csv ]] || { echo "summarize_run.sh: no $csv (did the monitor run?)" >&2; exit 1; }

echo "== $run_dir"
# monitor.csv rows: time_s,process,role,name,value. The newest value per (process, name) of the
# names below, one line per process.
awk -F, -v keep="env_steps steps_per_s episodes policy_version env_items model_items \
inserts_per_s dropped_total updates updates_per_s critic_loss skipped model_version trainings \
prediction_mse copy_mse moving_mse prediction_iou copy_iou reward_mse quality_samples \
imagined_total imagined_per_s ticks missed_deadlines swaps max_swap_latency_ms \
weights_rejected" '
  BEGIN { n = split(keep, names, " "); for (i = 1; i <= n; i++) wanted[names[i]] = i }
  NR > 1 && ($4 in wanted) { value[$2, $4] = $5; role[$2] = $3; seen[$2, $4] = 1 }
  END {
    for (p in role) {
      line = sprintf("%-12s %-14s", role[p], p)
      for (i = 1; i <= n; i++) if (seen[p, names[i]]) line = line sprintf(" %s=%g", names[i], value[p, names[i]])
      print line
    }
  }' "$csv" | sort

newest_eval=$(ls -1t "$run_dir"/eval/eval-*.md 2> /dev/null | head -1 || true)
if [[ -n $newest_eval ]]; then
  echo "== evaluation ($newest_eval)"
  cat "$newest_eval"
  newest_csv=${newest_eval%.md}.csv
  rounds=$(awk -F, 'NR == 2 { print $2; exit }' "$newest_csv")
  agents=$("$build_dir/common/socnav-config" --config "$run_dir/config.textproto" \
    --print-field sim.num_agents)
  rounds=$(( rounds / agents ))
  for policy in random still; do
    "$build_dir/sim/socnav-sim" --config "$run_dir/config.textproto" --scenario all \
      --policy "$policy" --episodes "${rounds:-5}" --png-episodes 0 \
      --out "$run_dir/baselines/$policy" > /dev/null
  done
  echo "== learned vs baselines (success %; the baselines ran ${rounds:-5} rounds per scenario with socnav-sim)"
  success_table "learned,random,standing still" "$newest_csv" \
    "$run_dir/baselines/random/results.csv" "$run_dir/baselines/still/results.csv"
else
  echo "== evaluation: none written yet (learner.eval_every updates not reached)"
fi
echo "== figures"
find "$run_dir" -name '*.png' | sort
