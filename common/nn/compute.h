#pragma once
// Thread counts and device chosen on purpose (DESIGN §7: OpenBLAS and LibTorch threads fight).

#include <torch/torch.h>

#include "idl/config.pb.h"

namespace socnav::common::nn {

// Sets LibTorch's intra-op threads and, where the loaded BLAS is OpenBLAS, its thread count;
// returns the device to put networks and tensors on. Throws std::runtime_error naming the
// problem for "cuda" without a CUDA-enabled LibTorch and device, or an unknown device string.
torch::Device ApplyComputeConfig(const config::ComputeConfig& compute);

}  // namespace socnav::common::nn
