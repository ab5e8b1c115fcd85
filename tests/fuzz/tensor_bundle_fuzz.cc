// libFuzzer target: tensor bundles as they arrive in PolicyWeights and checkpoint files. The
// input is parsed as ParseBundle does; then, so that the fuzzer gets past the CRC-32 it cannot
// forge, the parsed message is sealed with its own checksum and restored into a small module and
// its Adam optimizer. Either may throw BundleError; nothing else may escape, and a failed restore
// must leave the module's parameters as they were.

#include <torch/torch.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "common/weights/tensor_bundle.h"

namespace {

// The restore target: its architecture and a copy of its initial parameters.
struct Target {
  torch::nn::Linear net{torch::nn::LinearOptions(3, 2)};
  torch::optim::Adam adam{net->parameters(), torch::optim::AdamOptions(1e-3)};
  std::vector<torch::Tensor> initial;
  Target() {
    torch::manual_seed(1);
    for (const torch::Tensor& p : net->parameters()) initial.push_back(p.detach().clone());
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  namespace weights = socnav::common::weights;
  static Target* target = new Target();
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    weights::ParseBundle(bytes);
  } catch (const weights::BundleError&) {
  }
  socnav::bundle::TensorBundle bundle;
  if (!bundle.ParseFromString(bytes)) return 0;
  weights::SealBundle(&bundle);
  weights::BundleTargets targets;
  targets.architecture_id = bundle.architecture_id();
  targets.architecture_hash = weights::ArchitectureHash(*target->net);
  targets.modules = {{"net", target->net.get()}};
  targets.optimizers = {{"adam", &target->adam}};
  try {
    weights::RestoreBundle(bundle, targets);
    torch::NoGradGuard no_grad;
    const std::vector<torch::Tensor> params = target->net->parameters();
    for (std::size_t i = 0; i < params.size(); ++i) params[i].copy_(target->initial[i]);
  } catch (const weights::BundleError&) {
    const std::vector<torch::Tensor> params = target->net->parameters();
    for (std::size_t i = 0; i < params.size(); ++i) {
      if (!torch::equal(params[i], target->initial[i])) std::abort();
    }
  }
  return 0;
}
