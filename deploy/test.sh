#!/usr/bin/env bash
# The test command: installs what is missing, builds the sanitizer test build and runs every
# test; builds the release build with benchmarks (preset release-ci: tests off, they run in the
# sanitizer build) and runs each benchmark binary once briefly (bench/smoke_all.sh), so a
# release-only break fails too; then builds the libFuzzer targets (clang) and fuzzes each from
# its committed corpus, one after another. Each stage prints how long it took.
# At the end it prints the skipped tests (count and names). With SOCNAV_CI=1 (.ci/run sets it) a
# skipped test fails the run: CI's machine (root, clang, Slurm from deploy/setup.sh) can run every
# test, so a skip there hides a test that did not run.
# Usage: deploy/test.sh [extra ctest arguments, e.g. -R Laser: then only the sanitizer build's
# selected tests run, without the release and fuzz stages]
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
jobs=$(nproc)
started=$SECONDS
skipped=()  # "<preset>: <test>"

# Runs "$@" as stage NAME and prints its duration.
stage() {
  local name=$1 t0=$SECONDS
  shift
  echo "== test.sh: $name"
  "$@"
  echo "== test.sh: $name took $((SECONDS - t0)) s (total $((SECONDS - started)) s)"
}

# ctest of PRESET (extra arguments passed on) with a JUnit report, whose status="notrun" cases
# are the skipped tests (SKIP_RETURN_CODE 77, and gtest's "[  SKIPPED ]" through the
# SKIP_REGULAR_EXPRESSION gtest_discover_tests sets); they are added to `skipped`.
run_ctest() {
  local preset=$1 status=0
  shift
  local junit="$PWD/build/$preset/ctest-junit.xml"
  rm -f "$junit"
  ctest --preset "$preset" --output-junit "$junit" "$@" || status=$?
  if [[ -f $junit ]]; then
    local name
    while IFS= read -r name; do
      skipped+=("$preset: $name")
    done < <(sed -n 's/.*<testcase name="\([^"]*\)"[^>]*status="notrun".*/\1/p' "$junit")
  fi
  return "$status"
}

# At exit, however the run ends: the skipped tests; under SOCNAV_CI=1 any of them fails the run.
report() {
  local status=$?
  echo "== test.sh: ${#skipped[@]} skipped tests, $((SECONDS - started)) s in all"
  local entry
  for entry in "${skipped[@]}"; do echo "   skipped: $entry"; done
  if [[ ${SOCNAV_CI:-0} == 1 && ${#skipped[@]} -gt 0 && $status -eq 0 ]]; then
    echo "test.sh: FAIL: SOCNAV_CI=1 and ${#skipped[@]} tests skipped (CI is meant to run them all)" >&2
    status=1
  fi
  exit "$status"
}
trap report EXIT

stage "setup" bash deploy/setup.sh --no-build
stage "debug-asan build" bash -c "cmake --preset debug-asan >/dev/null &&
  cmake --build --preset debug-asan -j $jobs"
stage "debug-asan ctest" run_ctest debug-asan -j "$jobs" "$@"
[[ $# -eq 0 ]] || exit 0
stage "release-ci build" bash -c "cmake --preset release-ci >/dev/null &&
  cmake --build --preset release-ci -j $jobs"
stage "benchmark smoke run" bash bench/smoke_all.sh build/release-ci
stage "fuzz build" bash -c "cmake --preset fuzz >/dev/null && cmake --build --preset fuzz -j $jobs"
# No -j: the Fuzz.* tests are RUN_SERIAL anyway; each target gets both cores for its time.
stage "fuzz ctest" run_ctest fuzz
