#include "common/nn/compute.h"

#include <dlfcn.h>
#include <fmt/core.h>

#include <stdexcept>
#include <string>

namespace socnav::common::nn {

torch::Device ApplyComputeConfig(const config::ComputeConfig& compute) {
  torch::set_num_threads(static_cast<int>(compute.intra_op_threads()));
  using SetThreads = void (*)(int);
  if (auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set(static_cast<int>(compute.openblas_threads()));
  } else {
    fmt::print(stderr, "compute: the loaded BLAS is not OpenBLAS; openblas_threads ignored\n");
  }
  const std::string& device = compute.device();
  if (device == "cpu") return torch::Device(torch::kCPU);
  if (device.rfind("cuda", 0) == 0) {
    if (!torch::cuda::is_available()) {
      throw std::runtime_error("compute.device is \"" + device +
                               "\" but this LibTorch has no CUDA or no GPU is visible; "
                               "set compute.device to \"cpu\"");
    }
    return torch::Device(device);
  }
  throw std::runtime_error("compute.device \"" + device + "\" is neither \"cpu\" nor \"cuda[:N]\"");
}

}  // namespace socnav::common::nn
