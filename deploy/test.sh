#!/usr/bin/env bash
# The test command: installs what is missing, builds the sanitizer test build, runs every test.
# Usage: deploy/test.sh [extra ctest arguments, e.g. -R Laser]
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
bash deploy/setup.sh --no-build
cmake --preset debug-asan >/dev/null
cmake --build --preset debug-asan -j "$(nproc)"
ctest --preset debug-asan -j "$(nproc)" "$@"
