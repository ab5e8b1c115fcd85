#!/usr/bin/env bash
# The test command: installs what is missing, builds the sanitizer test build and runs every
# test, then builds the libFuzzer targets (clang) and runs each briefly.
# Usage: deploy/test.sh [extra ctest arguments, e.g. -R Laser: then only the sanitizer build's
# selected tests run, without the fuzz stage]
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
bash deploy/setup.sh --no-build
cmake --preset debug-asan >/dev/null
cmake --build --preset debug-asan -j "$(nproc)"
ctest --preset debug-asan -j "$(nproc)" "$@"
[[ $# -eq 0 ]] || exit 0
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$(nproc)"
ctest --preset fuzz -j "$(nproc)"
