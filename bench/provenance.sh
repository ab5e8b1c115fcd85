# Provenance of a result, for every bench/ script that writes a summary (source it; it defines
# functions only): what built the binaries, what was run, on which machine and when.

# Prints markdown lines: the command ($2, as run), the binaries' own commit and build (their
# --version, from build folder $1), the checkout's commit when the run ended, the machine (cores,
# CPU model, kernel) and the UTC date. Usage:
#   provenance build/release "bench/learn_main_job.sh build/release" >> summary.md
provenance() {
  local build="$1" command="$2" binaries checkout cpu
  binaries=$("$build/common/socnav-config" --version 2>/dev/null || echo "unknown (no $build)")
  checkout="$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)"
  git diff --quiet HEAD -- 2>/dev/null || checkout+=" (with uncommitted changes)"
  cpu=$(awk -F': ' '/^model name/ { print $2; exit }' /proc/cpuinfo 2>/dev/null)
  echo "- command: \`$command\`"
  echo "- binaries: \`$binaries\`"
  echo "- checkout at the end: \`$checkout\`"
  echo "- machine: $(nproc) cores, ${cpu:-unknown CPU}, Linux $(uname -r)"
  echo "- date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
}

# Prints one markdown list line per binary $2... (paths under build folder $1, e.g.
# learner/socnav-learner), in that order: its --version, which names the commit and build it was
# made from. The binaries are asked at once (a LibTorch binary takes a second to start). Usage:
#   binary_versions build/release common/socnav-config learner/socnav-learner >> summary.md
binary_versions() {
  local build="$1" answers tool i=0
  shift
  local -a pids=()
  answers=$(mktemp -d)
  for tool in "$@"; do
    { "$build/$tool" --version 2>/dev/null || echo "${tool##*/}: unknown (no $build/$tool)"; } \
      >"$answers/$i" &
    pids+=($!)
    i=$((i + 1))
  done
  wait "${pids[@]}"
  for ((i = 0; i < $#; i++)); do echo "- \`$(head -n 1 "$answers/$i")\`"; done
  rm -rf "$answers"
}
