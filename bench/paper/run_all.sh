#!/usr/bin/env bash
# The paper's Table II and Fig. 6 (not a CI test at the default preset): every method in METHODS
# trained once per seed in SEEDS on the base preset CONFIG, each run a whole training cluster
# (deploy/launch.sh --learner --modelserver --method M; no robot) that stops when the learner
# has trained on the preset's learner.max_env_steps stored env steps (the same real-data budget
# for every method, as Fig. 6 compares them), then its final checkpoint evaluated by socnav-eval
# (EVAL_ROUNDS rounds per scenario, 4 policy-sharing agents). socnav-paper-report then writes
# table2.md (mean ± std over the seeds beside the paper's rows, and Fig. 6's final values),
# fig6.csv and fig6.png (average reward at every learner.eval_every_env_steps mark, mean ± std
# over the seeds, from the learner's periodic evaluations) and provenance.md (the commands, each
# binary's --version: the commit and build it was made from, and the machine) under OUT;
# socnav-predict writes Table I (table1.md, table1.csv: k-step prediction error of the
# obstacle-map world models and the angle-range LSTM) from the first seed's "ours" replay log.
# A preset without learner.max_env_steps (the runs would not end) or eval_every_env_steps (Fig. 6
# would have no points) is refused (exit 2), as is an unknown method.
#
# Resumable: a run whose final/table.csv exists is skipped; a run stopped part-way (Ctrl-C, a
# session's end) is continued from its checkpoints and replay log by the next call, so the set
# can be run in pieces. Ctrl-C stops the current run cleanly. --dry-run checks the binaries and
# the preset, prints what each run would do and exits 0, writing nothing.
#
# usage: bench/paper/run_all.sh [--dry-run] [BUILD_DIR]   (default build/release)
#   CONFIG=base preset (deploy/configs/lite.textproto; deploy/configs/paper.textproto for big
#   machines), METHODS="ours ours-wo-1 ours-wo-20 fdmca mnds", SEEDS="1 2 3", EVAL_ROUNDS=20,
#   ACTORS=actor processes (2), OUT=folder (runs/paper-<preset name>), DOMAIN=DDS domain (the
#   config's), GRACE_S=seconds a process gets to stop (60), PREDICT_ARGS=more socnav-predict
#   options (e.g. "--max-epochs 50")
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/../.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
# shellcheck source=bench/provenance.sh
source bench/provenance.sh
dry_run=0
if [[ "${1:-}" == --dry-run ]]; then
  dry_run=1
  shift
fi
build=${1:-build/release}
config=${CONFIG:-deploy/configs/lite.textproto}
methods=${METHODS:-ours ours-wo-1 ours-wo-20 fdmca mnds}
seeds=${SEEDS:-1 2 3}
rounds=${EVAL_ROUNDS:-20}
actors=${ACTORS:-2}
out=${OUT:-runs/paper-$(basename "$config" .textproto)}
grace_s=${GRACE_S:-60}

# Every binary a run uses: run here, or by deploy/launch.sh (replay, actors, learner, model
# server); provenance.md records each one's --version.
tools=(common/socnav-config replay/socnav-replay actors/socnav-actor learner/socnav-learner
       modelserver/socnav-modelserver learner/socnav-eval learner/socnav-paper-report
       modelserver/socnav-predict)
for tool in "${tools[@]}"; do
  [[ -x "$build/$tool" ]] || { echo "run_all: $build/$tool is not built" >&2; exit 2; }
done
[[ -f "$config" ]] || { echo "run_all: no preset $config (CONFIG)" >&2; exit 2; }
for method in $methods; do
  [[ -f "deploy/configs/methods/$method.textproto" ]] || {
    echo "run_all: unknown method '$method' (METHODS): no" \
      "deploy/configs/methods/$method.textproto" >&2
    exit 2
  }
done
max_env_steps=$("$build/common/socnav-config" --config "$config" \
  --print-field learner.max_env_steps)
eval_every_env_steps=$("$build/common/socnav-config" --config "$config" \
  --print-field learner.eval_every_env_steps)
if [[ "$max_env_steps" == 0 ]]; then
  echo "run_all: $config sets no learner.max_env_steps: the runs would not end" >&2
  exit 2
fi
if [[ "$eval_every_env_steps" == 0 ]]; then
  echo "run_all: $config sets no learner.eval_every_env_steps: Fig. 6 would have no points" >&2
  exit 2
fi
echo "run_all: $config: $max_env_steps stored env steps per run, an evaluation every" \
  "$eval_every_env_steps (Fig. 6's points)"
if [[ "$dry_run" == 1 ]]; then
  for method in $methods; do
    for seed in $seeds; do
      run="$out/$method/seed-$seed"
      if [[ -s "$run/final/table.csv" ]]; then
        echo "run_all: $method seed $seed: done before, would be skipped ($run)"
      elif [[ -d "$run/checkpoints" ]]; then
        echo "run_all: $method seed $seed: would be continued from its checkpoints ($run)"
      else
        echo "run_all: $method seed $seed: would be trained ($run)"
      fi
    done
  done
  echo "run_all: --dry-run: nothing trained or written"
  exit 0
fi
mkdir -p "$out"
started=$(date -u +%Y-%m-%dT%H:%M:%SZ)
# The binaries may be rebuilt while a long call runs: their versions at the start are kept, and
# those at the end too if any binary changed (its time or size).
binaries_now() { stat -c '%Y %s %n' "${tools[@]/#/$build/}" 2> /dev/null; }
binaries_at_start=$(binaries_now)
versions_at_start=$(binary_versions "$build" "${tools[@]}")
trained=()  # what this call trained, for provenance.md

# provenance.md gets one section per call, so a set run in pieces keeps every piece's record:
# written on every exit from here on, so a call stopped part-way keeps the runs it finished.
record_call() {
  local status=$? line checkout
  [[ -s "$out/provenance.md" ]] || printf '# Provenance\n' > "$out/provenance.md"
  checkout="$(git rev-parse --short=12 HEAD 2> /dev/null || echo unknown)"
  git diff --quiet HEAD -- 2> /dev/null || checkout+=" (with uncommitted changes)"
  {
    echo
    echo "## $started to $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo
    echo "Command: \`CONFIG=$config METHODS=\"$methods\" SEEDS=\"$seeds\" EVAL_ROUNDS=$rounds" \
      "ACTORS=$actors bench/paper/run_all.sh $build\`"
    echo
    if [[ "$(binaries_now)" == "$binaries_at_start" ]]; then
      echo "- binaries (each one's --version: the commit and build it was made from):"
      echo "  ${versions_at_start//$'\n'/$'\n'  }"
    else
      local versions_at_end
      versions_at_end=$(binary_versions "$build" "${tools[@]}")
      echo "- binaries at the start (each one's --version: the commit and build it was made from):"
      echo "  ${versions_at_start//$'\n'/$'\n'  }"
      echo "- binaries at the end (some were rebuilt during the call):"
      echo "  ${versions_at_end//$'\n'/$'\n'  }"
    fi
    echo "- checkout at the end (the scripts and presets read): \`$checkout\`"
    echo "- machine: $(nproc) cores, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo |
      head -1)"
    echo "- budget: max_env_steps: $max_env_steps stored env steps per run, an evaluation every" \
      "$eval_every_env_steps"
    for line in "${trained[@]}"; do echo "- trained $line"; done
    [[ "$status" == 0 ]] ||
      echo "- stopped with exit status $status before the set was complete: run it again to go on"
  } >> "$out/provenance.md"
}
trap record_call EXIT

# The newest learner checkpoint of run folder $1 (the update count in its name is zero-padded).
newest_checkpoint() { find "$1/checkpoints" -name 'ckpt-*.bundle' 2> /dev/null | sort | tail -1; }

for method in $methods; do
  for seed in $seeds; do
    run="$out/$method/seed-$seed"
    if [[ -s "$run/final/table.csv" ]]; then
      echo "run_all: $method seed $seed: done before (skipped; $run)"
      continue
    fi
    mkdir -p "$run"
    with_overlay "$config" "the harness's seed" "run { seed: $seed }" > "$run/preset.textproto"
    begin=$SECONDS
    launch=(deploy/launch.sh --learner --modelserver --no-monitor --method "$method"
            --config "$run/preset.textproto"
            --actors "$actors" --build-dir "$build" --run-dir "$run" --grace-s "$grace_s")
    [[ -z "${DOMAIN:-}" ]] || launch+=(--domain "$DOMAIN")
    echo "run_all: $method seed $seed: training ($run/logs)"
    "${launch[@]}" >> "$run/launch.out" 2>&1 || {
      echo "run_all: $method seed $seed: the launch failed; see $run/launch.out" >&2
      tail -n 5 "$run/launch.out" >&2
      exit 1
    }
    if ! grep -q "cluster stopped (the learner finished)" "$run/logs/launch.log"; then
      echo "run_all: $method seed $seed: stopped before the learner finished; run again to" \
        "continue it" >&2
      exit 1
    fi
    checkpoint=$(newest_checkpoint "$run")
    "$build/learner/socnav-eval" --config "$run/config.textproto" --checkpoint "$checkpoint" \
      --rounds "$rounds" --out "$run/final.tmp" > "$run/eval.out" 2>&1 || {
      echo "run_all: $method seed $seed: socnav-eval failed; see $run/eval.out" >&2
      exit 1
    }
    rm -rf "$run/final"
    mv "$run/final.tmp" "$run/final"
    summary="$method seed $seed: $(head -1 "$run/eval.out") in $((SECONDS - begin)) s;"
    summary+=" mean success $(mean_success "$run/final/table.csv") %"
    trained+=("$summary")
    echo "run_all: $summary"
  done
done

# Table I: the first seed's "ours" replay log, exported once into k-step sequences that train
# and test both laser representations' predictors (socnav-predict).
first_seed=${seeds%% *}
ours_run="$out/ours/seed-$first_seed"
if [[ " $methods " == *" ours "* && ! -s "$out/table1.md" ]]; then
  echo "run_all: Table I from $ours_run/replay (socnav-predict)"
  # shellcheck disable=SC2086 # PREDICT_ARGS is a list of options
  "$build/modelserver/socnav-predict" --config "$ours_run/config.textproto" \
    --replay-dir "$ours_run/replay" --out "$out" ${PREDICT_ARGS:-} > "$out/predict.out" 2>&1 || {
    echo "run_all: socnav-predict failed; see $out/predict.out" >&2
    tail -n 5 "$out/predict.out" >&2
    exit 1
  }
fi

"$build/learner/socnav-paper-report" --root "$out" --out "$out"
echo "run_all: wrote $out/table2.md, $out/fig6.csv, $out/fig6.png, $out/table1.md and" \
  "$out/provenance.md"
