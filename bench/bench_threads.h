#pragma once
// The intra-op thread count of the LibTorch benchmarks: SOCNAV_THREADS, default 1 (as
// compute.intra_op_threads). Run them with OPENBLAS_NUM_THREADS=1 (DESIGN §7).

#include <cstdlib>

#include "common/nn/compute.h"

namespace socnav::bench {

// Applies SOCNAV_THREADS (default 1) as LibTorch's intra-op thread count.
inline void ApplyBenchThreads() {
  config::ComputeConfig compute;
  const char* env = std::getenv("SOCNAV_THREADS");
  compute.set_intra_op_threads(env ? std::atoi(env) : 1);
  common::nn::ApplyComputeConfig(compute);
}

}  // namespace socnav::bench
