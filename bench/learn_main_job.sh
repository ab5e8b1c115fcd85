#!/usr/bin/env bash
# Whether the main job learns (not a CI test; 3 x DURATION seconds): the main job's preset
# (deploy/configs/quickstart.textproto, the whole cluster through deploy/launch.sh --all) trained
# once per seed in SEEDS, each run's last evaluation (no exploration noise, four scenarios, every
# policy-sharing agent) next to a random and a standing-still policy (socnav-sim --policy random |
# still, same config, same seed, same rounds). Prints success % per scenario as mean ± std over
# the seeds, writes it as markdown to <out>/summary.md, and ends with `figure:` lines.
# usage: bench/learn_main_job.sh [BUILD_DIR]   (default build/release)
#   CONFIG=preset (deploy/configs/quickstart.textproto), SEEDS="1 2 3", DURATION=seconds (900),
#   ACTORS=actor processes (2)
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
build=${1:-build/release}
config=${CONFIG:-deploy/configs/quickstart.textproto}
seeds=${SEEDS:-1 2 3}
duration=${DURATION:-900}
actors=${ACTORS:-2}
out="$(run_dir_name learn-main-job)"
mkdir -p "$out"

for seed in $seeds; do
  run="$out/seed-$seed"
  mkdir -p "$run"
  with_overlay "$config" "the seed" "run { seed: $seed }" > "$run/preset.textproto"
  deploy/launch.sh --all --no-monitor --config "$run/preset.textproto" --actors "$actors" \
    --duration-s "$duration" --build-dir "$build" --run-dir "$run" --grace-s 60 > /dev/null
  learned=$(ls -1t "$run"/eval/eval-*.csv | head -1)
  cp "$learned" "$run/learned.csv"
  episodes=$(awk -F, 'NR == 2 { print $2; exit }' "$learned")
  agents=$("$build/common/socnav-config" --config "$run/config.textproto" \
    --print-field sim.num_agents)
  for policy in random still; do
    "$build/sim/socnav-sim" --config "$run/config.textproto" --scenario all --policy "$policy" \
      --seed "$seed" --episodes $(( episodes / agents )) --png-episodes 0 \
      --out "$run/$policy" > /dev/null
    cp "$run/$policy/results.csv" "$run/$policy.csv"
  done
  echo "seed $seed: learned $(mean_success "$run/learned.csv") %, random" \
    "$(mean_success "$run/random.csv") %, standing still $(mean_success "$run/still.csv") % ($learned)"
done

# Mean ± std over the seeds of success % per scenario, for each policy, as one markdown table.
awk -F, '
  FNR == 1 {
    np = split(FILENAME, parts, "/"); policy = parts[np]; sub(/\.csv$/, "", policy)
    for (i = 1; i <= NF; i++) { if ($i == "scenario") sc = i; if ($i ~ /^success/) c = i }
    next
  }
  { n[policy, $sc]++; s[policy, $sc] += $c; q[policy, $sc] += $c * $c; scen[$sc] = 1
    m[policy, FILENAME] += $c; k[policy, FILENAME]++ }
  END {
    split("learned random still", pol, " ")
    print "| scenario | learned success % | random success % | standing still success % |"
    print "|---|---|---|---|"
    for (x in scen) {
      line = "| " x " |"
      for (p = 1; p <= 3; p++) {
        mu = s[pol[p], x] / n[pol[p], x]; var = q[pol[p], x] / n[pol[p], x] - mu * mu
        line = line sprintf(" %.1f ± %.1f |", mu, var > 0 ? sqrt(var) : 0)
      }
      print line
    }
    for (p = 1; p <= 3; p++) {
      ns = 0; s1 = 0; s2 = 0
      for (key in m) { split(key, kk, SUBSEP); if (kk[1] == pol[p]) { v = m[key] / k[key]; ns++; s1 += v; s2 += v * v } }
      mu = s1 / ns; var = s2 / ns - mu * mu
      mean[p] = mu; sd[p] = var > 0 ? sqrt(var) : 0
    }
    printf "| mean of the four | %.1f ± %.1f | %.1f ± %.1f | %.1f ± %.1f |\n", mean[1], sd[1], mean[2], sd[2], mean[3], sd[3]
    printf "figure: main_job_success_learned_pct %.1f ± %.1f\n", mean[1], sd[1] > "/dev/stderr"
    printf "figure: main_job_success_random_pct %.1f ± %.1f\n", mean[2], sd[2] > "/dev/stderr"
    printf "figure: main_job_success_still_pct %.1f ± %.1f\n", mean[3], sd[3] > "/dev/stderr"
  }' "$out"/seed-*/learned.csv "$out"/seed-*/random.csv "$out"/seed-*/still.csv \
  > "$out/summary.md" 2> "$out/figures.txt"
cat "$out/summary.md"
echo "seeds: $seeds; $duration s each with $actors actors; config $config; runs under $out"
cat "$out/figures.txt"
