# Shared by the bench/ scripts (source it after `set -euo pipefail`): a temporary directory $tmp
# removed at exit, with every PID in `pids` killed then; ddsperf's subscriber rate; medians and
# ratios of numbers on stdin or in arguments; provenance (bench/provenance.sh).

# shellcheck source=bench/provenance.sh
source "$(dirname "${BASH_SOURCE[0]}")/provenance.sh"

tmp=$(mktemp -d)
pids=()
bench_cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2> /dev/null || true; done
  rm -rf "$tmp"
}
trap bench_cleanup EXIT

# Mean of ddsperf "sub" per-second rates (kS/s) in file $1 with data, less the first and last
# (partial) seconds, in samples/s.
ddsperf_rate() {
  grep -o 'rate [0-9.]* kS/s' "$1" | awk '$2 > 0 { r[n++] = $2 }
    END { lo = n > 2 ? 1 : 0; hi = n > 2 ? n - 1 : n; s = 0;
          for (i = lo; i < hi; i++) s += r[i];
          if (hi > lo) printf "%.0f\n", 1000 * s / (hi - lo); else print 0 }'
}

# The (lower) median of the numbers on stdin; 0 for none.
median() { sort -g | awk '{ v[n++] = $1 } END { print n ? v[int((n - 1) / 2)] : 0 }'; }

# $1 / $2 with three decimals (0 when $2 is 0).
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f\n", (b > 0 ? a / b : 0) }'; }
