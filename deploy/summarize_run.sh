#!/usr/bin/env bash
# Prints what a finished socnav run did, from its run directory: the newest value of the key
# counters of every process (from the monitor's monitor.csv), the newest evaluation table the
# learner wrote, the best checkpoint's and the final policy's success per scenario and their
# safety (success, collision and time-out %, ego and social scores, min separation) next to a
# random and a standing-still policy on the run's config (socnav-sim, the same number of rounds),
# and the paths of every PNG.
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
  final_csv=${newest_eval%.md}.csv
  final_updates=${final_csv##*/eval-}
  final_updates=${final_updates%.csv}
  config=$run_dir/config.textproto
  checkpoints=$("$build_dir/common/socnav-config" --config "$config" \
    --print-field learner.checkpoint_dir)
  [[ $checkpoints == /* ]] || checkpoints=$run_dir/$checkpoints
  # best.csv: the score of best.bundle, its first field the update count of its evaluation.
  best_updates=$(awk -F, 'NR == 2 { print $1; exit }' "$checkpoints/best.csv" 2> /dev/null || true)
  best_csv=$run_dir/eval/eval-$best_updates.csv
  rounds=$(awk -F, 'NR == 2 { print $2; exit }' "$final_csv")
  agents=$("$build_dir/common/socnav-config" --config "$config" --print-field sim.num_agents)
  rounds=$(( rounds / agents ))
  for policy in random still; do
    "$build_dir/sim/socnav-sim" --config "$config" --scenario all \
      --policy "$policy" --episodes "${rounds:-5}" --png-episodes 0 \
      --out "$run_dir/baselines/$policy" > /dev/null
  done
  labels="final ($final_updates updates)"
  csvs=("$final_csv")
  if [[ -n $best_updates && -f $best_csv ]]; then
    echo "== best checkpoint: $checkpoints/best.bundle, evaluated at $best_updates updates" \
      "(socnav-eval and socnav-robot take it as --checkpoint best)"
    labels="best ($best_updates updates),$labels"
    csvs=("$best_csv" "${csvs[@]}")
  else
    echo "== best checkpoint: none recorded in $checkpoints/best.csv"
  fi
  labels+=",random,standing still"
  csvs+=("$run_dir/baselines/random/results.csv" "$run_dir/baselines/still/results.csv")
  echo "== learned vs baselines (success %; the baselines ran ${rounds:-5} rounds per scenario with socnav-sim)"
  success_table "$labels" "${csvs[@]}"
  echo "== safety (means over scenarios; min separation: the smallest in any scenario)"
  safety_table "$labels" "${csvs[@]}"
else
  echo "== evaluation: none written yet (learner.eval_every updates not reached)"
fi
echo "== figures"
find "$run_dir" -name '*.png' | sort
