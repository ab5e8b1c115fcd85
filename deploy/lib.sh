# shellcheck shell=bash
# Shell helpers shared by deploy/ and bench/ scripts (source it; it defines functions only).

# Mean of the success_rate column over the scenario rows of a results CSV (the metrics CSV of
# socnav-sim and of the learner's evaluations); "nan" without rows.
mean_success() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i ~ /^success/) c = i; next }
           c { s += $c; n++ } END { if (n) printf "%.1f\n", s / n; else print "nan" }' "$1"
}

# Success % per scenario of several results CSVs side by side: a markdown table with one column
# per CSV (headed by the matching label) and a last row of the means. Usage:
#   success_table "learned,random,still" a.csv b.csv c.csv
success_table() {
  local labels=$1
  shift
  awk -F, -v labels="$labels" '
    FNR == 1 { file++; for (i = 1; i <= NF; i++) { if ($i == "scenario") sc = i; if ($i ~ /^success/) c = i }; next }
    { rate[$sc, file] = $c; if (!($sc in seen)) { seen[$sc] = 1; order[++n] = $sc } }
    END {
      k = split(labels, name, ",")
      line = "| scenario |"; rule = "|---|"
      for (f = 1; f <= k; f++) { line = line " " name[f] " success % |"; rule = rule "---|" }
      print line; print rule
      for (r = 1; r <= n; r++) {
        line = "| " order[r] " |"
        for (f = 1; f <= k; f++) { line = line sprintf(" %.1f |", rate[order[r], f]); sum[f] += rate[order[r], f] }
        print line
      }
      line = "| mean |"
      for (f = 1; f <= k; f++) line = line sprintf(" %.1f |", n ? sum[f] / n : 0)
      print line
    }' "$@"
}

# The safety of several policies at a glance, one results CSV each (the columns of socnav-sim's
# and the learner's metrics CSVs): a markdown table with one row per CSV (headed by the matching
# label) of the means over its scenarios of success, collision and time-out % and the ego and
# social scores, and the smallest min separation of any scenario. Usage:
#   safety_table "best,final,random,still" a.csv b.csv c.csv d.csv
safety_table() {
  local labels=$1
  shift
  awk -F, -v labels="$labels" '
    FNR == 1 {
      file++
      for (i = 1; i <= NF; i++) col[$i] = i
      next
    }
    {
      rows[file]++
      success[file] += $col["success_rate"]; collision[file] += $col["collision_rate"]
      timeout[file] += $col["timeout_rate"]; ego[file] += $col["ego_score"]
      social[file] += $col["social_score"]
      sep = $col["min_separation_m"] + 0
      if (!(file in min_sep) || sep < min_sep[file]) min_sep[file] = sep
    }
    END {
      k = split(labels, name, ",")
      print "| policy | success % | collision % | time-out % | ego score | social score | min separation (m) |"
      print "|---|---:|---:|---:|---:|---:|---:|"
      for (f = 1; f <= k; f++) {
        n = rows[f]
        if (!n) { printf "| %s | - | - | - | - | - | - |\n", name[f]; continue }
        printf "| %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f |\n", name[f], success[f] / n,
          collision[f] / n, timeout[f] / n, ego[f] / n, social[f] / n, min_sep[f]
      }
    }' "$@"
}

# Prints config file $1, then a "# socnav-overlay: $2" line and the overlay text $3, which the
# config loader merges over the file (docs/config.md). Usage:
#   with_overlay base.textproto "the seed" "run { seed: 2 }" > run.textproto
with_overlay() {
  cat "$1"
  printf '\n# socnav-overlay: %s\n%s\n' "$2" "$3"
}

# Prints the run directory, relative to the checkout, for a run named $1 starting now:
# runs/$1-<UTC time, %Y%m%dT%H%M%SZ>. Usage:
#   out="$(run_dir_name learn-easy)"
run_dir_name() {
  printf 'runs/%s-%s\n' "$1" "$(date -u +%Y%m%dT%H%M%SZ)"
}

# Runs the command "$@" as root: directly when this shell is root, else through sudo.
as_root() {
  if [[ "$(id -u)" == 0 ]]; then
    "$@"
  else
    sudo "$@"
  fi
}

# Makes DDS Security identities in directory $1 (deploy/security/make-identities.sh, its output
# appended to file $2) unless $1/ca.pem is there already; returns make-identities.sh's status.
# Usage: ensure_identities "$run_dir/identities" "$logs/launch.log" || exit 1
ensure_identities() {
  [[ -f "$1/ca.pem" ]] && return 0
  bash "$(dirname "${BASH_SOURCE[0]}")/security/make-identities.sh" "$1" >>"$2" 2>&1
}

# Prints config $1 with an overlay that runs every process under DDS Security with the identities
# in directory $2; $3 says who added it. Usage:
#   secure_config run.textproto "$dir" "launch.sh --secure" > secured.textproto
secure_config() {
  with_overlay "$1" "DDS Security by role ($3)" "dds { security { directory: \"$2\" } }"
}

# Prints config $1 with the weights keys of the run in directory $2 as its signing.key_directory,
# made there first (deploy/security/make-weights-keys.sh keeps a pair that exists) when config $1
# names no key directory, no dds.security.directory and no signing.allow_unsigned; else prints $1
# as it is. $3 says who added it; $4 is the build folder with common/socnav-config. Usage:
#   signed_config run.textproto "$run_dir/keys" "launch.sh" "$build_dir" > signed.textproto
signed_config() {
  local named
  named="$("$4/common/socnav-config" --config "$1" --print-field signing.key_directory)"
  named+="$("$4/common/socnav-config" --config "$1" --print-field dds.security.directory)"
  if [[ -n "$named" ||
    "$("$4/common/socnav-config" --config "$1" --print-field signing.allow_unsigned)" == true ]]; then
    cat "$1"
    return 0
  fi
  bash "$(dirname "${BASH_SOURCE[0]}")/security/make-weights-keys.sh" "$2" >&2
  with_overlay "$1" "weights signed with the run's keys ($3)" \
    "signing { key_directory: \"$(readlink -m "$2")\" }"
}

# Sets the array process_argv to the command line every socnav process starts with (launch.sh and
# the Slurm tasks): binary $1 for process $2 (replay, monitor, learner, modelserver, robot or
# actor-N) with --config $3; --actor-id N for an actor, --run-dir $4 for the others, --resume for
# a learner whose run has a checkpoint (--resume fails without one) and always for the model
# server (it restores its ensemble when there is one).
process_command() {
  local binary="$1" name="$2" config="$3" run_dir="$4"
  process_argv=("$binary" --config "$config")
  case "${name%%-*}" in
    actor) process_argv+=(--actor-id "${name#actor-}") ;;
    learner)
      process_argv+=(--run-dir "$run_dir")
      if [[ -n "$(find "$run_dir" -name 'ckpt-*.bundle' -print -quit)" ]]; then
        process_argv+=(--resume)
      fi
      ;;
    modelserver) process_argv+=(--run-dir "$run_dir" --resume) ;;
    *) process_argv+=(--run-dir "$run_dir") ;;
  esac
}

# How many "serving on DDS domain" lines replay log $1 holds (0 when it is missing): a replay
# that recovered its log and serves writes one per start. Usage:
#   before="$(serving_lines "$log")"
serving_lines() {
  local n
  n="$(grep -c "serving on DDS domain" "$1" 2>/dev/null)" || true
  printf '%s\n' "${n:-0}"
}

# True once replay log $1 holds more "serving on DDS domain" lines than $2 (the count before this
# start: an earlier start on the same run directory wrote some).
replay_serves() {
  [[ "$(serving_lines "$1")" -gt "$2" ]]
}
