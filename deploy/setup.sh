#!/usr/bin/env bash
# Installs every Debian package socnav needs (idempotent), then configures and builds.
# Usage: deploy/setup.sh [--no-build] [--preset release|debug-asan]
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh

PACKAGES=(
  build-essential cmake pkg-config git
  cyclonedds-dev cyclonedds-tools
  libbullet-dev libeigen3-dev libopencv-dev
  protobuf-compiler libprotobuf-dev
  libtorch-dev libopenblas0-pthread
  libbenchmark-dev libgtest-dev libgmock-dev
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev zlib1g-dev libjemalloc-dev
  procps iproute2 openssl libssl-dev
  slurm-wlm munge
  clang libclang-rt-14-dev python3
)

build=1
preset=release
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) build=0 ;;
    --preset) preset="$2"; shift ;;
    *) echo "setup.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
  shift
done

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup.sh: installing ${missing[*]}"
  as_root apt-get update -qq
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends \
    "${missing[@]}"
fi

[ "$build" -eq 1 ] || exit 0
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
