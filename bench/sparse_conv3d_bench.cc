// The first block of the 3D-CNN trunk, Conv3d(1 -> 4, k3, pad 1) + LeakyReLU + MaxPool3d(2, 2, 2),
// on a batch of 32 obstacle-map stacks [32, 1, 10, 80, 160] with 3 % of the voxels set uniformly at
// random: the dense LibTorch composition against SparseBinaryConv3dLeakyPool. ForwardBackward
// takes the weight and bias gradients for a random upstream gradient. Items are samples;
// ms_per_batch is wall time per batch of 32. The argument is torch::set_num_threads; run with
// OPENBLAS_NUM_THREADS=1.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <array>
#include <chrono>
#include <cstdint>

#include "common/nn/sparse_conv3d.h"

namespace socnav::common::nn {
namespace {

constexpr int64_t kBatch = 32;
constexpr int64_t kChannels = 4;
constexpr double kDensity = 0.03;
constexpr double kSlope = 0.01;
constexpr std::array<int64_t, 3> kPool = {2, 2, 2};

struct Inputs {
  torch::Tensor x, weight, bias, upstream;
};

Inputs MakeInputs() {
  torch::manual_seed(0);
  Inputs in;
  in.x = (torch::rand({kBatch, 1, 10, 80, 160}) < kDensity).to(torch::kFloat);
  in.weight = (torch::randn({kChannels, 1, 3, 3, 3}) * 0.2).requires_grad_();
  in.bias = (torch::randn({kChannels}) * 0.1).requires_grad_();
  in.upstream = torch::randn({kBatch, kChannels, 5, 40, 80});
  return in;
}

torch::Tensor DenseLayer(const Inputs& in) {
  return torch::max_pool3d(
      torch::leaky_relu(torch::conv3d(in.x, in.weight, in.bias, {1, 1, 1}, {1, 1, 1}), kSlope),
      kPool, kPool);
}

torch::Tensor SparseLayer(const Inputs& in) {
  return SparseBinaryConv3dLeakyPool(in.x, in.weight, in.bias, kSlope, kPool);
}

// Times layer(inputs), with the weight and bias gradients when `backward`.
template <typename Layer>
void RunLayer(benchmark::State& state, Layer layer, bool backward) {
  torch::set_num_threads(static_cast<int>(state.range(0)));
  const Inputs in = MakeInputs();
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    if (backward) {
      const torch::Tensor out = layer(in);
      benchmark::DoNotOptimize(torch::autograd::grad({out}, {in.weight, in.bias}, {in.upstream}));
    } else {
      torch::NoGradGuard no_grad;
      benchmark::DoNotOptimize(layer(in));
    }
  }
  const std::chrono::duration<double, std::milli> elapsed =
      std::chrono::steady_clock::now() - start;
  state.SetItemsProcessed(state.iterations() * kBatch);
  state.counters["ms_per_batch"] =
      benchmark::Counter(elapsed.count(), benchmark::Counter::kAvgIterations);
}

void BM_FirstLayerDense(benchmark::State& state, bool backward) {
  RunLayer(state, DenseLayer, backward);
}

void BM_FirstLayerSparse(benchmark::State& state, bool backward) {
  RunLayer(state, SparseLayer, backward);
}

BENCHMARK_CAPTURE(BM_FirstLayerDense, Forward, false)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FirstLayerDense, ForwardBackward, true)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FirstLayerSparse, Forward, false)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FirstLayerSparse, ForwardBackward, true)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace socnav::common::nn
