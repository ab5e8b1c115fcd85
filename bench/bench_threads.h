#pragma once
// The intra-op thread count of the LibTorch benchmarks: SOCNAV_THREADS, default 1 (as
// compute.intra_op_threads). Run them with OPENBLAS_NUM_THREADS=1 (DESIGN §7). The benchmarks
// that can run on a GPU take their device from SOCNAV_DEVICE, default "cpu" (as compute.device:
// "cpu" or "cuda[:N]"; bench/gpu_check.sh sets it).

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdlib>
#include <optional>
#include <stdexcept>

#include "common/nn/compute.h"

namespace socnav::bench {

// SOCNAV_THREADS (default 1) as compute.intra_op_threads, the other fields at their defaults.
inline config::ComputeConfig BenchCompute() {
  config::ComputeConfig compute;
  const char* env = std::getenv("SOCNAV_THREADS");
  compute.set_intra_op_threads(env ? std::atoi(env) : 1);
  return compute;
}

// Applies SOCNAV_THREADS (default 1) as LibTorch's intra-op thread count.
inline void ApplyBenchThreads() { common::nn::ApplyComputeConfig(BenchCompute()); }

// Applies SOCNAV_THREADS as ApplyBenchThreads and returns the device SOCNAV_DEVICE names
// (default "cpu"); throws ApplyComputeConfig's std::runtime_error for an unknown device or
// "cuda" without a CUDA LibTorch and a visible GPU.
inline torch::Device BenchDevice() {
  config::ComputeConfig compute = BenchCompute();
  if (const char* env = std::getenv("SOCNAV_DEVICE")) compute.set_device(env);
  return common::nn::ApplyComputeConfig(compute);
}

// BenchDevice(), or nullopt after SkipWithError on `state` with the reason it failed.
inline std::optional<torch::Device> BenchDeviceOrSkip(benchmark::State& state) {
  try {
    return BenchDevice();
  } catch (const std::runtime_error& e) {
    state.SkipWithError(e.what());
    return std::nullopt;
  }
}

// Waits for the kernels queued on `device` to finish (CUDA runs them asynchronously, so a
// timed iteration ends here); nothing on the CPU.
inline void SyncDevice(const torch::Device& device) {
  if (device.is_cuda()) torch::cuda::synchronize(device.index());
}

}  // namespace socnav::bench
