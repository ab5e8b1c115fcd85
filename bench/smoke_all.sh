#!/usr/bin/env bash
# Smoke run of every benchmark binary of a build, so a binary that no longer links, starts or
# finishes fails (deploy/test.sh runs it on CI's release build): each Google Benchmark binary
# (socnav_bench_*) once over all its cases with a minimal time per case (--benchmark_min_time; a
# case that sets its own MinTime keeps it), failing on a non-zero exit or a case that reports an
# error (SkipWithError); each other benchmark tool (the two-process perf mains, the soak plot)
# with --help, which shows it loads and parses its options. Not a measurement: the numbers are
# printed but mean nothing at this time per case.
# Usage: bench/smoke_all.sh [BUILD_DIR, default build/release]
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
build=${1:-build/release}
bench_dir="$build/bench"
# Each binary's own limit: the slowest (socnav_bench_model, its cases' MinTime 4-8 s each) takes
# under a minute on 2 cores.
limit_s=${SOCNAV_BENCH_SMOKE_LIMIT_S:-300}

shopt -s nullglob
benches=("$bench_dir"/socnav_bench_*)
tools=()
for tool in socnav_dds_perf socnav_weights_perf socnav-soak-plot; do
  [[ -x "$bench_dir/$tool" ]] && tools+=("$bench_dir/$tool")
done
if [[ ${#benches[@]} -eq 0 ]]; then
  echo "smoke_all.sh: no socnav_bench_* in $bench_dir (build with SOCNAV_BUILD_BENCH=ON)" >&2
  exit 1
fi

out=$(mktemp -d "${TMPDIR:-/tmp}/socnav_bench_smoke.XXXXXX")
trap 'rm -rf "$out"' EXIT
failed=()
started=$SECONDS
for bin in "${benches[@]}"; do
  name=${bin##*/}
  t0=$SECONDS
  status=0
  timeout "$limit_s" "$bin" --benchmark_min_time=0.01 --benchmark_out="$out/$name.json" \
    --benchmark_out_format=json >"$out/$name.log" 2>&1 || status=$?
  cases=$(grep -c '"run_type"' "$out/$name.json" 2>/dev/null || true)
  errors=$(grep -c '"error_occurred": true' "$out/$name.json" 2>/dev/null || true)
  echo "smoke_all.sh: $name: exit $status, ${cases:-0} cases, ${errors:-0} errors, $((SECONDS - t0)) s"
  if [[ $status -ne 0 || ${cases:-0} -eq 0 || ${errors:-0} -ne 0 ]]; then
    failed+=("$name")
    cat "$out/$name.log"
  fi
done
for bin in "${tools[@]}"; do
  name=${bin##*/}
  status=0
  timeout 60 "$bin" --help >"$out/$name.log" 2>&1 || status=$?
  echo "smoke_all.sh: $name --help: exit $status"
  if [[ $status -ne 0 ]]; then
    failed+=("$name")
    cat "$out/$name.log"
  fi
done
echo "smoke_all.sh: ${#benches[@]} benchmark binaries and ${#tools[@]} tools in $((SECONDS - started)) s"
if [[ ${#failed[@]} -ne 0 ]]; then
  echo "smoke_all.sh: FAIL: ${failed[*]}" >&2
  exit 1
fi
