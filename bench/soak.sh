#!/usr/bin/env bash
# Soak: whether the local cluster runs for long without its processes growing or slowing down.
# One DURATION-second run of deploy/launch.sh --all (no monitor table) with ACTORS actors, in the
# background; every SAMPLE_S seconds, for each running process (the newest PID per process in the
# run's pids file), its resident set (VmRSS) and its throughput over the interval from the run's
# monitor.csv: an actor's env steps/s (growth of its env_steps), the replay's inserts/s and the
# learner's updates/s (means of their per-second inserts_per_s, updates_per_s), the model server's
# imagined/s (growth of imagined_total) and the robot's ticks/s (growth of ticks); one row per
# process per sample in <out>/soak.csv (t_s,process,rss_mb,throughput_name,throughput; the
# throughput is empty when the interval had none). At the end, per process and for the actors'
# env steps/s summed: the growth in % from the mean of the first 10 % of the samples after the
# warm-up (WARMUP_S) to the mean of the last 10 %, of the resident set and of the throughput, as
# `figure:` lines and a markdown table in <out>/summary.md (with the command that made it), and
# <out>/soak.png drawn by socnav-soak-plot. Ends only what it started: launch.sh, by PID (SIGTERM;
# launch.sh stops its processes). Exits 1 when launch.sh failed (the summary is written all the
# same) or soak.png could not be drawn.
# usage: bench/soak.sh [BUILD_DIR]   (default build/release; socnav-soak-plot must be built there)
#   OUT=folder (docs/results/soak; the run itself goes to runs/soak-<UTC time>), DURATION=seconds (1800), SAMPLE_S=seconds between
#   samples (10), WARMUP_S=seconds before the growth's first samples (300), ACTORS=actor processes
#   (2), CONFIG=config (deploy/configs/quickstart.textproto), DOMAIN=DDS domain id (190),
#   ENV_ITEMS=replay.env_max_items (20000), overlaid on CONFIG so that the replay's env table is
#   full (oldest evicted) before the warm-up ends: growth after it is then a leak, not stored data
set -euo pipefail
export LC_NUMERIC=C  # $EPOCHREALTIME with a '.'
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=bench/lib.sh
source bench/lib.sh
# shellcheck source=deploy/lib.sh
source deploy/lib.sh
build=${1:-build/release}
out=${OUT:-docs/results/soak}
duration=${DURATION:-1800}
sample_s=${SAMPLE_S:-10}
warmup_s=${WARMUP_S:-300}
actors=${ACTORS:-2}
config=${CONFIG:-deploy/configs/quickstart.textproto}
domain=${DOMAIN:-190}
env_items=${ENV_ITEMS:-20000}
command_line="OUT=$out DURATION=$duration SAMPLE_S=$sample_s WARMUP_S=$warmup_s ACTORS=$actors \
CONFIG=$config DOMAIN=$domain ENV_ITEMS=$env_items bench/soak.sh $build"
plot=$build/bench/socnav-soak-plot
run=$(run_dir_name soak)
csv=$run/monitor.csv
soak=$out/soak.csv

[[ $sample_s =~ ^[0-9]+$ && $sample_s -ge 1 ]] ||
  { echo "soak.sh: SAMPLE_S must be a whole number of seconds, at least 1" >&2; exit 1; }
[[ $warmup_s =~ ^[0-9]+([.][0-9]+)?$ ]] ||
  { echo "soak.sh: WARMUP_S must be a number of seconds" >&2; exit 1; }
[[ -x $plot ]] || {
  echo "soak.sh: no $plot: build it with cmake --build $build --target socnav-soak-plot" >&2
  exit 1
}
mkdir -p "$out"

mkdir -p "$run"
with_overlay "$config" "a replay table full before the warm-up ends (bench/soak.sh)" \
  "replay { env_max_items: $env_items }" > "$run/soak-config.textproto"
launch_command=(deploy/launch.sh --all --no-monitor --actors "$actors"
  --config "$run/soak-config.textproto"
  --run-dir "$run" --build-dir "$build" --duration-s "$duration" --domain "$domain")
"${launch_command[@]}" > /dev/null &
launch_pid=$!
pids+=("$launch_pid")
echo "soak: ${launch_command[*]} (pid $launch_pid); samples every $sample_s s into $soak"

echo "t_s,process,rss_mb,throughput_name,throughput" > "$soak"
: > "$tmp/counters"
offset=0
t0=$EPOCHREALTIME

# Appends one sample to soak.csv: per process running now, the seconds since the start, VmRSS in
# MB and the throughput over the monitor.csv rows that arrived since the last sample (complete
# lines only; $offset is the bytes read so far). The counters' newest values and times carry over
# in $tmp/counters ("process value time_s" lines); a counter that went down restarted from 0.
sample() {
  local name pid kb
  : > "$tmp/rss"
  while read -r name pid; do
    [[ $name != launch && $(cat "/proc/$pid/comm" 2> /dev/null) == socnav-* ]] || continue
    kb=$(awk '$1 == "VmRSS:" { print $2 }' "/proc/$pid/status" 2> /dev/null) || continue
    [[ -z $kb ]] || echo "$name $kb" >> "$tmp/rss"
  done < <(awk '{ newest[$1] = $2 } END { for (n in newest) print n, newest[n] }' "$run/pids" \
    2> /dev/null)
  : > "$tmp/rows"
  if [[ -f $csv ]]; then
    tail -c "+$((offset + 1))" "$csv" > "$tmp/rows"
    [[ -z $(tail -c 1 "$tmp/rows") ]] || sed -i '$d' "$tmp/rows"
    offset=$((offset + $(stat -c %s "$tmp/rows")))
  fi
  awk -v t="$(awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }')" \
    -v counters="$tmp/counters" -v rss="$tmp/rss" -v next_counters="$tmp/counters.next" '
    function kind(p) { sub(/-.*/, "", p); return p }
    FILENAME == counters { last[$1] = $2; last_t[$1] = $3; next }
    FILENAME == rss { kb[$1] = $2; next }
    {
      split($0, f, ",")
      p = f[2]; role = f[3]; name = f[4]; v = f[5] + 0; at = f[1] + 0
      if ((role == "actor" && name == "env_steps") || (role == "robot" && name == "ticks") ||
          (role == "modelserver" && name == "imagined_total")) {
        if (p in last) {
          if (!(p in since)) since[p] = last_t[p]
          grown[p] += v >= last[p] ? v - last[p] : v
        }
        last[p] = v; last_t[p] = at
      } else if ((role == "replay" && name == "inserts_per_s") ||
                 (role == "learner" && name == "updates_per_s")) {
        sum[p] += v; n[p]++
      }
    }
    END {
      rate["actor"] = "env_steps_per_s"; rate["replay"] = "inserts_per_s"
      rate["learner"] = "updates_per_s"; rate["modelserver"] = "imagined_per_s"
      rate["robot"] = "ticks_per_s"
      for (p in kb) {
        value = ""
        if (n[p]) value = sprintf("%.2f", sum[p] / n[p])
        else if ((p in since) && last_t[p] > since[p])
          value = sprintf("%.2f", grown[p] / (last_t[p] - since[p]))
        printf "%s,%s,%.1f,%s,%s\n", t, p, kb[p] / 1024, rate[kind(p)], value
      }
      for (p in last) printf "%s %.17g %.6f\n", p, last[p], last_t[p] > next_counters
    }' "$tmp/counters" "$tmp/rss" "$tmp/rows" >> "$soak"
  touch "$tmp/counters.next"
  mv "$tmp/counters.next" "$tmp/counters"
}

# Sleeps until $1 microseconds since the epoch, or until launch.sh has ended; false when it has.
sleep_until() {
  local left
  while kill -0 "$launch_pid" 2> /dev/null; do
    left=$(($1 - ${EPOCHREALTIME/./}))
    ((left > 0)) || return 0
    ((left < 1000000)) || left=1000000
    sleep "$((left / 1000000)).$(printf '%06d' $((left % 1000000)))"
  done
  return 1
}

due_us=${t0/./}
while due_us=$((due_us + sample_s * 1000000)) && sleep_until "$due_us"; do sample; done
status=0
wait "$launch_pid" || status=$?
pids=()

# Per process (and "actors", the actors' env steps/s summed per sample): samples after the
# warm-up, then the resident set's and the throughput's mean over the first and the last 10 % of
# those (at least one sample each) and the growth between them in %; restarts from the pids file.
# Writes the markdown table rows to stdout and the figure lines to $tmp/figures.
summarize() {
  local started=$run/pids
  [[ -f $started ]] || started=/dev/null
  awk -F, -v warmup="$warmup_s" -v figures="$tmp/figures" '
    FILENAME != ARGV[1] { split($0, w, " "); if (w[1] != "launch") starts[w[1]]++; next }
    FNR == 1 || $1 + 0 < warmup + 0 { next }
    {
      p = $2
      if (!(p in nr)) order[++np] = p
      rss[p, ++nr[p]] = $3; what[p] = $4
      if ($5 != "") thr[p, ++nt[p]] = $5
      if ($4 == "env_steps_per_s" && $5 != "") {
        if (!($1 in actors_at)) { actors_at[$1] = ++na; what["actors"] = $4 }
        actors[actors_at[$1]] += $5
      }
    }
    # The mean of a[key, first..last].
    function mean(a, key, first, last,    i, s) {
      for (i = first; i <= last; i++) s += a[key, i]
      return s / (last - first + 1)
    }
    # "first last growth" of a[key, 1..n]: the means of its first and last 10 % and the growth in %.
    function growth(a, key, n,    k, lo, hi, g) {
      if (n < 2) return "- - nan"
      k = int((n + 9) / 10); lo = mean(a, key, 1, k); hi = mean(a, key, n - k + 1, n)
      if (lo <= 0) return sprintf("%.1f %.1f nan", lo, hi)
      g = sprintf("%.1f", 100 * (hi - lo) / lo)
      return sprintf("%.1f %.1f %s", lo, hi, g == "-0.0" ? "0.0" : g)
    }
    END {
      for (i = 1; i <= na; i++) sums["actors", i] = actors[i]
      for (i = 1; i <= np; i++) {
        p = order[i]
        split(growth(rss, p, nr[p]), r, " ")
        split(what[p] == "" ? "- - -" : growth(thr, p, nt[p]), x, " ")
        printf "| %s | %d | %s | %s | %s | %s | %s | %s | %s | %d |\n", p, nr[p], r[1], r[2], r[3],
          what[p] == "" ? "-" : what[p], x[1], x[2], x[3], starts[p] - 1
        print "figure: soak_rss_growth_pct_" p, r[3] > figures
        if (what[p] != "") print "figure: soak_throughput_growth_pct_" p, x[3] > figures
      }
      if (na) {
        split(growth(sums, "actors", na), x, " ")
        printf "| actors (summed) | %d | | | | %s | %s | %s | %s | |\n", na, what["actors"],
          x[1], x[2], x[3]
        print "figure: soak_throughput_growth_pct_actors", x[3] > figures
      }
    }' "$soak" "$started"
}

: > "$tmp/figures"
table=$(summarize | LC_ALL=C sort)
plotted=1
"$plot" --csv "$soak" --out "$out/soak.png" --warmup-s "$warmup_s" > /dev/null || plotted=0
samples=$(awk -F, -v w="$warmup_s" 'NR > 1 && $1 + 0 >= w + 0 && !s[$1]++ { n++ }
  END { print n + 0 }' "$soak")
{
  echo "# Soak: the local cluster for $duration s"
  echo
  provenance "$build" "$command_line"
  echo
  echo "It ran \`${launch_command[*]}\`."
  echo "launch.sh ended with exit status $status."
  echo
  echo "Growth from the mean of the first 10 % of the $samples samples after the $warmup_s s"
  echo "warm-up (one every $sample_s s) to the mean of the last 10 %. Throughput: an actor's env"
  echo "steps/s (growth of its env_steps per interval), the replay's inserts/s and the learner's"
  echo "updates/s (means of their per-second values), the model server's imagined/s (growth of"
  echo "imagined_total), the robot's ticks/s. Every sample is in \`soak.csv\`."
  echo
  echo "| process | samples | RSS MB, first 10 % | RSS MB, last 10 % | RSS growth % | throughput | first 10 % | last 10 % | throughput growth % | restarts |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  echo "$table"
  echo
  if [[ $plotted == 1 ]]; then
    echo "![resident memory and throughput per process](soak.png)"
  else
    echo "No soak.png: socnav-soak-plot failed."
  fi
} > "$out/summary.md"
cat "$out/summary.md"
sort "$tmp/figures"
if [[ $status != 0 ]]; then
  echo "soak.sh: launch.sh failed (exit status $status); see $run/logs/launch.log" >&2
  exit 1
fi
[[ $plotted == 1 ]] || exit 1
