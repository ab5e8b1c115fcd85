#!/usr/bin/env bash
# The main job: installs what is missing, builds (Release), then runs socnav's quickstart.
# Usage: deploy/run.sh [config.textproto]   (default deploy/configs/quickstart.textproto)
# Results land in runs/<name>-<UTC time>/: the config copy, results table and CSV, PNGs.
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
config="${1:-deploy/configs/quickstart.textproto}"
bash deploy/setup.sh --preset release
out="runs/$(basename "$config" .textproto)-$(date -u +%Y%m%dT%H%M%SZ)"
echo "run.sh: simulator episodes for every scenario of $config (a minute or two); results in $out"
build/release/sim/socnav-sim --config "$config" --policy scripted --out "$out"
