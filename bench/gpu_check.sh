#!/usr/bin/env bash
# GPU check: the learning benchmarks on a GPU. Finds a CUDA LibTorch, configures a build folder
# of its own against it (Release, benchmarks on, tests off), builds only socnav_bench_learn and
# socnav_bench_model, and runs BM_TD3Update/32 (CPU and wall time) and the world-model
# benchmarks (BM_WorldModelTrain/16, BM_SeedWorldModelTrain/16, BM_WorldModelRollout/256,
# BM_SeedWorldModelRollout/256) with SOCNAV_DEVICE=$DEVICE, OPENBLAS_NUM_THREADS=1, their JSON
# in <out>/bench-<device>-{learn,model}.json. Prints one `figure: <benchmark>@<device> <wall ms>
# ms, <items/s> items/s` line per benchmark (and `figure: <benchmark> <gpu>_vs_cpu <ratio> x` of
# items/s with WITH_CPU=1) and writes <out>/summary.md with the command, the commit, the GPUs
# (nvidia-smi -L) and the figures. Exits 1 when a benchmark reported an error.
# The LibTorch: $TORCH_DIR (its TorchConfig.cmake folder, .../share/cmake/Torch), else python3's
# torch (torch.utils.cmake_prefix_path + /Torch). It refuses (exit 77, saying why) when that
# LibTorch has no CUDA, when no GPU is visible (nvidia-smi -L; torch.cuda.is_available() for
# python3's torch), or when its C++ ABI is the old one (_GLIBCXX_USE_CXX11_ABI=0, as in older pip
# wheels): such a LibTorch cannot link with Debian's protobuf, spdlog, OpenCV, ...
# Everything else still comes from Debian: run deploy/setup.sh --no-build on the machine first;
# LibTorch's CMake package also wants the CUDA toolkit it was built with (nvcc) installed.
# usage: bench/gpu_check.sh
#   TORCH_DIR=LibTorch's cmake folder (python3's torch), BUILD_DIR=build folder (build/gpu),
#   OUT=folder (runs/gpu-check-<UTC time>), DEVICE=SOCNAV_DEVICE (cuda; cuda:N for GPU N),
#   WITH_CPU=1 runs the same benchmarks on the CPU too, in the same call, for GPU/CPU ratios;
#   exits 2 for another DEVICE or WITH_CPU
set -euo pipefail
export LC_NUMERIC=C
command_line=""
for var in TORCH_DIR BUILD_DIR OUT DEVICE WITH_CPU; do
  [[ -z "${!var:-}" ]] || command_line+="$var=${!var} "
done
command_line+="bench/gpu_check.sh"
cd "$(dirname "$(readlink -f "$0")")/.."
# shellcheck source=deploy/lib.sh
source deploy/lib.sh

build=${BUILD_DIR:-build/gpu}
out=${OUT:-$(run_dir_name gpu-check)}
device=${DEVICE:-cuda}
with_cpu=${WITH_CPU:-0}
learn_filter='^BM_TD3Update/32/'
model_filter='^BM_(Seed)?WorldModel(Train|Rollout)/'

refuse() {
  echo "gpu_check.sh: $*" >&2
  exit 77
}

[[ $device =~ ^cuda(:[0-9]+)?$ ]] ||
  { echo "gpu_check.sh: DEVICE must be cuda or cuda:N, not '$device'" >&2; exit 2; }
[[ $with_cpu == 0 || $with_cpu == 1 ]] ||
  { echo "gpu_check.sh: WITH_CPU must be 0 or 1, not '$with_cpu'" >&2; exit 2; }
if [[ -n ${TORCH_DIR:-} ]]; then
  torch_dir=$TORCH_DIR
  [[ -f $torch_dir/TorchConfig.cmake ]] || refuse "no TorchConfig.cmake in TORCH_DIR=$torch_dir"
  # Pip wheels and the LibTorch archives keep their libraries in <prefix>/lib; other layouts
  # (Debian's) say it in the Caffe2 package beside Torch's.
  [[ -e $torch_dir/../../../lib/libtorch_cuda.so ]] ||
    grep -qs 'set(CAFFE2_USE_CUDA ON)' "$torch_dir/../Caffe2/Caffe2Config.cmake" ||
    refuse "the LibTorch in $torch_dir has no CUDA (no libtorch_cuda.so): use a CUDA build"
else
  command -v python3 > /dev/null || refuse "no python3 to find torch with: set TORCH_DIR"
  python3 -c 'import torch' 2> /dev/null ||
    refuse "python3 has no torch: install a CUDA torch (pip) or set TORCH_DIR to a CUDA LibTorch"
  read -r version prefix cuda abi visible < <(python3 -c 'import torch
print(torch.__version__, torch.utils.cmake_prefix_path, torch.version.cuda is not None,
      bool(torch._C._GLIBCXX_USE_CXX11_ABI), torch.cuda.is_available())')
  torch_dir=$prefix/Torch
  [[ $cuda == True ]] || refuse "python3's torch $version has no CUDA" \
    "(torch.version.cuda is None): install a CUDA build or set TORCH_DIR"
  [[ $abi == True ]] ||
    refuse "python3's torch $version uses the old C++ ABI (torch._C._GLIBCXX_USE_CXX11_ABI is" \
      "False) and cannot link with Debian's libraries: use a cxx11-ABI LibTorch through TORCH_DIR"
  [[ $visible == True ]] || refuse "python3's torch sees no GPU (torch.cuda.is_available() is False)"
fi
if grep -q '_GLIBCXX_USE_CXX11_ABI=0' "$torch_dir/TorchConfig.cmake"; then
  refuse "the LibTorch in $torch_dir uses the old C++ ABI (_GLIBCXX_USE_CXX11_ABI=0) and cannot" \
    "link with Debian's libraries: use a cxx11-ABI LibTorch"
fi
command -v nvidia-smi > /dev/null || refuse "no nvidia-smi: no NVIDIA driver on this machine"
gpus=$(nvidia-smi -L 2> /dev/null) || refuse "nvidia-smi -L failed: no GPU visible"
[[ -n $gpus ]] || refuse "nvidia-smi -L lists no GPU"

# Caffe2_DIR too: Debian's own Caffe2 package would otherwise be found before the one beside it.
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DSOCNAV_BUILD_TESTS=OFF \
  -DSOCNAV_BUILD_BENCH=ON -DTorch_DIR="$torch_dir" -DCaffe2_DIR="$torch_dir/../Caffe2"
cmake --build "$build" --target socnav_bench_learn socnav_bench_model -j "$(nproc)"

mkdir -p "$out"
devices=("$device")
[[ $with_cpu == 0 ]] || devices+=(cpu)
for d in "${devices[@]}"; do
  for suite in learn model; do
    filter=$learn_filter
    [[ $suite == learn ]] || filter=$model_filter
    SOCNAV_DEVICE=$d OPENBLAS_NUM_THREADS=1 "$build/bench/socnav_bench_$suite" \
      --benchmark_filter="$filter" --benchmark_out="$out/bench-$d-$suite.json" \
      --benchmark_out_format=json
  done
done

# The figures from the JSON files: one line per benchmark and device, then the GPU/CPU ratios.
figures=$(python3 - "$out" "${devices[@]}" << 'EOF'
import json
import sys

out, devices = sys.argv[1], sys.argv[2:]
to_ms = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
rates = {}
failed = False
for device in devices:
    for suite in ("learn", "model"):
        with open(f"{out}/bench-{device}-{suite}.json") as f:
            for b in json.load(f)["benchmarks"]:
                name = b["name"]
                if b.get("error_occurred"):
                    failed = True
                    print(f"figure: {name}@{device} error: {b.get('error_message', '')}")
                    continue
                ms = b["real_time"] * to_ms[b["time_unit"]]
                ips = b.get("items_per_second", 0.0)
                rates[(name, device)] = ips
                print(f"figure: {name}@{device} {ms:.3f} ms, {ips:.1f} items/s")
if len(devices) == 2:
    gpu, cpu = devices
    for (name, device), ips in rates.items():
        if device == gpu and rates.get((name, cpu), 0.0) > 0:
            print(f"figure: {name} {gpu}_vs_{cpu} {ips / rates[(name, cpu)]:.2f} x")
sys.exit(1 if failed else 0)
EOF
) && status=0 || status=$?
echo "$figures"

commit=$(git rev-parse --short HEAD 2> /dev/null || echo unknown)
[[ -z "$(git status --porcelain 2> /dev/null)" ]] || commit="$commit (with uncommitted changes)"
cat > "$out/summary.md" << EOF
# Learning benchmarks on a GPU

Command, from the checkout's root:

\`\`\`sh
$command_line
\`\`\`

Commit $commit, $(date -u +%Y-%m-%d), LibTorch \`$torch_dir\`, build \`$build\`,
SOCNAV_DEVICE ${devices[*]}, OPENBLAS_NUM_THREADS=1. GPUs (\`nvidia-smi -L\`):

\`\`\`
$gpus
\`\`\`

Figures (wall time per iteration, items/s; JSON in bench-<device>-{learn,model}.json):

\`\`\`
$figures
\`\`\`
EOF
echo "wrote $out/summary.md"
exit "$status"
