#!/usr/bin/env bash
# Whether the main job learns (not a CI test; 3 x DURATION seconds): the main job's preset
# (deploy/configs/quickstart.textproto, the whole cluster through deploy/launch.sh --all) trained
# once per seed in SEEDS. Each run's two policies, the one it hands over (best.bundle, the best of
# its held-out evaluations) and its final checkpoint, are evaluated again by socnav-eval on fresh
# seeds (evaluation seed 1000 + S, so that the best is not judged on the episodes it was picked
# by; no exploration noise, four scenarios, every policy-sharing agent, the learner's rounds),
# next to a random and a standing-still policy (socnav-sim --policy random | still, same config,
# same seed, same rounds). Prints success % per scenario as mean ± std over the seeds (n - 1),
# then collisions the same way, writes both as markdown with their provenance
# (bench/provenance.sh) to <out>/summary.md, and ends with `figure:` lines.
# usage: bench/learn_main_job.sh [BUILD_DIR]   (default build/release)
#   CONFIG=preset (deploy/configs/quickstart.textproto), SEEDS="1 2 3", DURATION=seconds (900),
#   ACTORS=actor processes (2), OUT=folder to copy the summary and each seed's CSVs and config to
#   (for docs/results/main_job/; the run directories stay under runs/)
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
# shellcheck source=bench/provenance.sh
source bench/provenance.sh
build=${1:-build/release}
config=${CONFIG:-deploy/configs/quickstart.textproto}
seeds=${SEEDS:-1 2 3}
duration=${DURATION:-900}
actors=${ACTORS:-2}
out="$(run_dir_name learn-main-job)"
mkdir -p "$out"

# "S D" of a run's eval/curve.csv ($1): the mean over its evaluations of the standard error of the
# mean success over the scenarios (sqrt(sum se^2) / scenarios), and the mean change of that mean
# success between neighbouring evaluations, both in points: swings far above S are the policy
# changing, not evaluation noise.
curve_swings() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { h[$i] = i }; next }
    { u = $h["updates"]; if (!(u in n)) order[++k] = u
      n[u]++; s[u] += $h["success_rate"]; v[u] += $h["success_se"] ^ 2 }
    END {
      for (i = 1; i <= k; i++) { u = order[i]; m[i] = s[u] / n[u]; se += sqrt(v[u]) / n[u] }
      for (i = 2; i <= k; i++) d += (m[i] > m[i - 1] ? m[i] - m[i - 1] : m[i - 1] - m[i])
      printf "%.1f %.1f\n", (k ? se / k : 0), (k > 1 ? d / (k - 1) : 0)
    }' "$1"
}

# "MAX LAST" of the learner's actor_saturation stat in a run's monitor.csv ($1, long format
# time_s,process,role,name,value), as percentages; "n/a n/a" when the run has none.
actor_saturation() {
  awk -F, '$4 == "actor_saturation" { v = 100 * $5; if (v > max) max = v; last = v; seen = 1 }
    END { if (seen) printf "%.1f %.1f\n", max, last; else print "n/a n/a" }' "$1"
}

command_line="bench/learn_main_job.sh $*"
[[ -z ${CONFIG:-}${SEEDS:-}${DURATION:-}${ACTORS:-} ]] ||
  command_line="CONFIG=$config SEEDS=\"$seeds\" DURATION=$duration ACTORS=$actors $command_line"
per_seed=""
for seed in $seeds; do
  run="$out/seed-$seed"
  mkdir -p "$run"
  with_overlay "$config" "the seed" "run { seed: $seed }" > "$run/preset.textproto"
  started=$SECONDS
  deploy/launch.sh --all --no-monitor --config "$run/preset.textproto" --actors "$actors" \
    --duration-s "$duration" --build-dir "$build" --run-dir "$run" --grace-s 60 > /dev/null
  wall=$((SECONDS - started))
  learned=$(ls -1t "$run"/eval/eval-*.csv | head -1)
  episodes=$(awk -F, 'NR == 2 { print $2; exit }' "$learned")
  agents=$("$build/common/socnav-config" --config "$run/config.textproto" \
    --print-field sim.num_agents)
  final=$(ls -1 "$run"/checkpoints/ckpt-*.bundle | tail -1)  # zero-padded: the newest sorts last
  for policy in best final; do
    checkpoint=$final
    [[ $policy == best ]] && checkpoint=$run/checkpoints/best.bundle
    "$build/learner/socnav-eval" --config "$run/config.textproto" --checkpoint "$checkpoint" \
      --rounds $(( episodes / agents )) --seed $(( 1000 + seed )) --out "$run/$policy" > /dev/null
    cp "$run/$policy/table.csv" "$run/$policy.csv"
  done
  best_updates=$(awk -F, 'NR == 2 { print $1 }' "$run/checkpoints/best.csv")
  for policy in random still; do
    "$build/sim/socnav-sim" --config "$run/config.textproto" --scenario all --policy "$policy" \
      --seed "$seed" --episodes $(( episodes / agents )) --png-episodes 0 \
      --out "$run/$policy" > /dev/null
    cp "$run/$policy/results.csv" "$run/$policy.csv"
  done
  read -r updates env_steps < <(awk -F, 'END { print $1, $8 }' "$run/eval/curve.csv")
  read -r eval_se swing < <(curve_swings "$run/eval/curve.csv")
  read -r saturation_max saturation_last < <(actor_saturation "$run/monitor.csv")
  line="seed $seed: best $(mean_success "$run/best.csv") % (at $best_updates updates), final"
  line+=" $(mean_success "$run/final.csv") %, random"
  line+=" $(mean_success "$run/random.csv") %, standing still $(mean_success "$run/still.csv") %;"
  line+=" final evaluation at $updates updates, $env_steps env steps; launch.sh took $wall s;"
  line+=" mean success changed by $swing points between neighbouring evaluations (their standard"
  line+=" error $eval_se points); actor outputs past tanh's tails (|u| > 3): at most"
  line+=" $saturation_max %, $saturation_last % at the end"
  echo "$line"
  per_seed+="- $line"$'\n'
done

# One markdown table of the rate in columns matching $1 (success, collision) per scenario, mean ±
# std (n - 1) over the seeds, for each policy; its last row the mean of the four scenarios, and a
# `figure:` line per policy on stderr.
rate_table() {
  awk -F, -v metric="$1" '
    FNR == 1 {
      np = split(FILENAME, parts, "/"); policy = parts[np]; sub(/\.csv$/, "", policy)
      for (i = 1; i <= NF; i++) { if ($i == "scenario") sc = i; if ($i ~ "^" metric) c = i }
      next
    }
    { n[policy, $sc]++; s[policy, $sc] += $c; q[policy, $sc] += $c * $c; scen[$sc] = 1
      m[policy, FILENAME] += $c; k[policy, FILENAME]++ }
    function sd(sum, sumsq, count,   mu, var) {
      mu = sum / count; var = count > 1 ? (sumsq - count * mu * mu) / (count - 1) : 0
      return var > 0 ? sqrt(var) : 0
    }
    END {
      split("best final random still", pol, " ")
      printf "| scenario | best %s %% | final %s %% | random %s %% | standing still %s %% |\n",
             metric, metric, metric, metric
      print "|---|---|---|---|---|"
      for (x in scen) {
        line = "| " x " |"
        for (p = 1; p <= 4; p++) {
          line = line sprintf(" %.1f ± %.1f |", s[pol[p], x] / n[pol[p], x],
                              sd(s[pol[p], x], q[pol[p], x], n[pol[p], x]))
        }
        print line
      }
      line = "| mean of the four |"
      for (p = 1; p <= 4; p++) {
        ns = 0; s1 = 0; s2 = 0
        for (key in m) {
          split(key, kk, SUBSEP)
          if (kk[1] == pol[p]) { v = m[key] / k[key]; ns++; s1 += v; s2 += v * v }
        }
        line = line sprintf(" %.1f ± %.1f |", s1 / ns, sd(s1, s2, ns))
        printf "figure: main_job_%s_%s_pct %.1f ± %.1f\n", metric, pol[p], s1 / ns,
               sd(s1, s2, ns) > "/dev/stderr"
      }
      print line
    }' "$out"/seed-*/best.csv "$out"/seed-*/final.csv "$out"/seed-*/random.csv \
    "$out"/seed-*/still.csv
}

{
  echo "# The main job: learned vs random vs standing still ($(wc -w <<<"$seeds") seeds)"
  echo
  provenance "$build" "$command_line"
  echo "- setup: $config with \`run { seed: S }\` as an overlay, seeds $seeds, $duration s each"
  echo "  through \`deploy/launch.sh --all\` with $actors actors; best = the checkpoints/best.bundle"
  echo "  the run hands over, final = its last checkpoint, both evaluated by \`socnav-eval --seed"
  echo "  1000+S\` (fresh episodes, no exploration noise); random and standing still ="
  echo "  \`socnav-sim --policy random|still\` on the same config, seed and rounds; std over seeds"
  echo "  with n - 1"
  echo
  echo "Success, per scenario:"
  echo
  rate_table success
  echo
  echo "Collisions, per scenario:"
  echo
  rate_table collision
  echo
  echo "Per seed (mean over the four scenarios):"
  echo
  printf '%s' "$per_seed"
} > "$out/summary.md" 2> "$out/figures.txt"
cat "$out/summary.md"
echo "seeds: $seeds; $duration s each with $actors actors; config $config; runs under $out"
cat "$out/figures.txt"
if [[ -n ${OUT:-} ]]; then
  mkdir -p "$OUT"
  cp "$out/summary.md" "$out/figures.txt" "$OUT/"
  for seed in $seeds; do
    mkdir -p "$OUT/seed-$seed"
    cp "$out/seed-$seed"/{best,final,random,still}.csv "$out/seed-$seed/config.textproto" \
      "$OUT/seed-$seed/"
    cp "$out/seed-$seed/checkpoints/best.csv" "$OUT/seed-$seed/best_score.csv"
    cp "$out/seed-$seed/eval/curve.csv" "$OUT/seed-$seed/" 2>/dev/null || true
  done
  echo "copied the summary and each seed's CSVs to $OUT"
fi
