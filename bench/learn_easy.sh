#!/usr/bin/env bash
# Learning through the distributed path (not a CI test): trains the whole cluster (replay,
# modelserver, learner, actors, robot; deploy/launch.sh --all) on bench/configs/easy.textproto
# for DURATION seconds, then compares the learner's last evaluation (no exploration noise, four
# scenario kinds with one agent and no crowd) with a random policy's on the same config
# (socnav-sim --policy random). Prints `figure:` lines; exits 1 if the learned success rate does
# not beat random by MARGIN percentage points.
# usage: bench/learn_easy.sh [BUILD_DIR]   (default build/release)
#   DURATION=seconds of training (1200), ACTORS=actor processes (2), MARGIN=points (20)
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
build=${1:-build/release}
duration=${DURATION:-1200}
actors=${ACTORS:-2}
margin=${MARGIN:-20}
config=bench/configs/easy.textproto
out="$(run_dir_name learn-easy)"

deploy/launch.sh --all --no-monitor --config "$config" --actors "$actors" \
  --duration-s "$duration" --build-dir "$build" --run-dir "$out"
"$build/sim/socnav-sim" --config "$config" --scenario all --policy random --out "$out/random" \
  > "$out/random.txt"

learned_csv=$(ls -1t "$out"/eval/eval-*.csv | head -1)
learned=$(mean_success "$learned_csv")
random=$(mean_success "$out/random/results.csv")
echo "figure: learn_easy_success_learned_pct $learned ($learned_csv)"
echo "figure: learn_easy_success_random_pct $random"
awk -v l="$learned" -v r="$random" -v m="$margin" 'BEGIN { exit !(l >= r + m) }' || {
  echo "learn_easy.sh: learned $learned% does not beat random $random% by $margin points" >&2
  exit 1
}
echo "learn_easy.sh: learned beats random by at least $margin points"
