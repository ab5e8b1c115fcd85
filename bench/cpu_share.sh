#!/usr/bin/env bash
# What else used the CPU while a measurement ran: samples /proc/stat's aggregate cpu line every
# INTERVAL seconds (10) into FILE until the file STOP exists, one line "<unix time> user nice
# system idle iowait irq softirq steal". `bench/cpu_share.sh --summarize FILE FROM TO` prints the
# share of all CPU time between unix times FROM and TO spent in user, nice (work that ran at a
# positive nice value, such as builds niced beside a benchmark), system and idle.
# Usage: bench/cpu_share.sh FILE STOP [INTERVAL] & ... ; bench/cpu_share.sh --summarize FILE A B
set -euo pipefail
if [[ ${1:-} == --summarize ]]; then
  awk -v from="$3" -v to="$4" '
    $1 >= from && !have_a { for (i = 2; i <= 9; i++) a[i] = $i; have_a = 1 }
    $1 <= to { for (i = 2; i <= 9; i++) b[i] = $i }
    END {
      if (!have_a) { print "no samples in that window"; exit 1 }
      total = 0; for (i = 2; i <= 9; i++) { d[i] = b[i] - a[i]; total += d[i] }
      if (total <= 0) { print "no samples in that window"; exit 1 }
      printf "user %.1f %%, nice %.1f %%, system %.1f %%, idle %.1f %%\n",
             100 * d[2] / total, 100 * d[3] / total, 100 * (d[4] + d[7] + d[8]) / total,
             100 * (d[5] + d[6]) / total
    }' "$2"
  exit 0
fi
file=$1 stop=$2 interval=${3:-10}
while [[ ! -e $stop ]]; do
  echo "$(date +%s) $(awk '/^cpu / { print $2, $3, $4, $5, $6, $7, $8, $9; exit }' /proc/stat)" \
    >>"$file"
  sleep "$interval"
done
