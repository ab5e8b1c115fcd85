// Policy inference and TD3 update at the seed architecture (DESIGN §5, §9), plus per-block
// breakdowns of the 3D-CNN trunk and of the twin critics' fused trunks. Run with
// OPENBLAS_NUM_THREADS=1 (DESIGN §7); SOCNAV_THREADS sets the intra-op thread count (default 1).
// SOCNAV_DEVICE (default "cpu", or "cuda[:N]") puts BM_PolicyInference and BM_TD3Update, networks
// and batches, on that device (bench/gpu_check.sh); the block breakdowns stay on the CPU.
#include <benchmark/benchmark.h>

#include <optional>
#include <vector>

#include "bench/bench_threads.h"
#include "bench/td3_batch.h"
#include "common/config_loader.h"
#include "common/nn/conv_leaky_pool3d.h"
#include "common/nn/policy_net.h"
#include "learner/td3.h"

namespace socnav {
namespace {

using bench::kMapDensity;
using bench::RandomState;
using common::nn::PolicyInput;

// --- analytic FLOPs (2 per multiply-add; pooling and activations not counted) ---------------
struct TrunkFlops {
  double first_conv = 0.0;  // the layer whose input gradient is never needed
  double total = 0.0;
};

// Forward FLOPs of the default 3D-CNN trunk for one sample.
TrunkFlops ObstacleTrunkFlops(const config::Config& cfg) {
  TrunkFlops f;
  int64_t d = cfg.map().frames(), h = cfg.map().rows(), w = cfg.map().cols(), in = 1;
  const std::vector<int64_t> channels = {4, 8, 16, 32};
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const double conv = 2.0 * 27 * in * channels[i] * d * h * w;  // conv runs before its pool
    if (i == 0) f.first_conv = conv;
    f.total += conv;
    d /= i == 0 ? 2 : 1;
    h /= 2;
    w /= 2;
    in = channels[i];
  }
  f.total += 2.0 * (in * d * h * w * 256 + 256 * 256);
  return f;
}

double Head(int64_t in, int64_t out) { return 2.0 * (in * 256 + 256 * 64 + 64 * out); }

// FLOPs of one TD3 update per sample, averaged over a policy_delay = 2 cycle. Backward of a
// trained layer = 2x its forward (weight + input grads), 1x for the first conv (weight only).
double Td3UpdateFlopsPerSample(const config::Config& cfg) {
  const TrunkFlops t = ObstacleTrunkFlops(cfg);
  const double actor = t.total + Head(256 + 64, 2) + 2.0 * 2 * 2 * 32;
  const double critic_head = Head(256 + 96, 1) + 3.0 * 2 * 2 * 32;
  const double critic = t.total + critic_head;
  const double target = actor + 2 * critic;
  const double critic_update = 2 * (3 * critic - t.first_conv);
  const double actor_update = (3 * actor - t.first_conv) + critic + 2 * critic_head;
  return target + critic_update + actor_update / 2;
}

void BM_PolicyInference(benchmark::State& state) {
  const std::optional<torch::Device> device = bench::BenchDeviceOrSkip(state);
  if (!device) return;
  torch::manual_seed(1);
  const config::Config cfg;
  common::nn::PolicyActor actor(cfg);
  actor.to(*device);
  const PolicyInput in = RandomState(cfg, state.range(0)).To(*device);
  torch::NoGradGuard no_grad;
  for (auto _ : state) {
    benchmark::DoNotOptimize(actor.forward(in));
    bench::SyncDevice(*device);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_PolicyInference)->Arg(1)->Arg(4)->Arg(32)->Unit(benchmark::kMicrosecond);

// Updates of a Td3 with cfg's networks on one random batch of `b` on the SOCNAV_DEVICE.
void RunTd3Updates(benchmark::State& state, const config::Config& cfg, int64_t b) {
  const std::optional<torch::Device> device = bench::BenchDeviceOrSkip(state);
  if (!device) return;
  torch::manual_seed(2);
  learner::Td3 td3(
      cfg.td3(), [&] { return std::make_shared<common::nn::PolicyActor>(cfg); },
      [&] { return std::make_shared<common::nn::PolicyCritic>(cfg); }, *device);
  const learner::Td3Batch batch = bench::RandomTd3Batch(cfg, b, *device);
  for (auto _ : state) {
    benchmark::DoNotOptimize(td3.Update(batch));
    bench::SyncDevice(*device);
  }
  state.SetItemsProcessed(state.iterations() * b);
  state.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_TD3Update(benchmark::State& state) {
  const config::Config cfg;
  RunTd3Updates(state, cfg, state.range(0));
  const double flops = Td3UpdateFlopsPerSample(cfg) * state.range(0);
  state.counters["GFLOP_per_update"] = flops / 1e9;
  state.counters["GFLOPs"] =
      benchmark::Counter(flops * state.iterations() / 1e9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TD3Update)->Arg(32)->Unit(benchmark::kMillisecond)->MinTime(4.0);
// The same in wall time (name suffix /real_time), the figure to compare SOCNAV_THREADS=1 and 2 by.
BENCHMARK(BM_TD3Update)->Arg(32)->Unit(benchmark::kMillisecond)->MinTime(4.0)->UseRealTime();

// BM_TD3Update at the main job's networks and batch (deploy/configs/quickstart.textproto: 4 x 20
// x 40 maps, channels [4, 8], FC 64, batch 64): there per-operator overhead, not arithmetic,
// bounds an update. Items are samples; updates_per_s is what the learner can make at most.
void BM_TD3UpdateQuickstart(benchmark::State& state) {
  const config::Config cfg =
      common::LoadConfig(SOCNAV_SOURCE_DIR "/deploy/configs/quickstart.textproto");
  RunTd3Updates(state, cfg, state.range(0));
}
BENCHMARK(BM_TD3UpdateQuickstart)->Arg(64)->Unit(benchmark::kMillisecond)->MinTime(4.0);

// One piece of the dense 3D-CNN trunk at batch 32, built standalone (the trunk's own block 1 may
// be the sparse one): arg0 = block 1..4 or 5 (flatten + FC 256 + FC 256), arg1 = 0 forward only,
// 1 forward + backward (weight grads; input grads except for block 1).
void BM_TrunkBlock(benchmark::State& state) {
  bench::ApplyBenchThreads();
  torch::manual_seed(3);
  const int64_t block = state.range(0);
  const bool backward = state.range(1) != 0;
  const std::vector<int64_t> channels = {1, 4, 8, 16, 32};
  std::vector<common::nn::ConvLeakyPool3d> blocks;
  for (int i = 0; i < 4; ++i) {
    blocks.emplace_back(channels[i], channels[i + 1], 0.01,
                        std::vector<int64_t>{i == 0 ? 2 : 1, 2, 2});
  }
  torch::nn::Linear fc1(32 * 5 * 5 * 10, 256), fc2(256, 256);
  torch::Tensor x = (torch::rand({32, 1, 10, 80, 160}) < kMapDensity).to(torch::kFloat);
  for (int64_t i = 1; i < block; ++i) {
    torch::NoGradGuard no_grad;
    x = blocks[i - 1](x);
  }
  x.set_requires_grad(backward && block > 1);
  auto run = [&] {
    if (block <= 4) return blocks[block - 1](x);
    return torch::leaky_relu(fc2(torch::leaky_relu(fc1(x.flatten(1)), 0.01)), 0.01);
  };
  for (auto _ : state) {
    if (backward) {
      run().sum().backward();
    } else {
      torch::NoGradGuard no_grad;
      benchmark::DoNotOptimize(run());
    }
  }
  state.SetItemsProcessed(state.iterations() * 32);
}
BENCHMARK(BM_TrunkBlock)->ArgsProduct({{1, 2, 3, 4, 5}, {0, 1}})->Unit(benchmark::kMillisecond);

// Blocks 2..4 of two trunks at batch 32 on one stacked input: arg0 = block 2..4, arg1 = 0 two
// separate convs, 1 one grouped conv (groups 2), 2 ConvLeakyPool122 with groups 2 as in
// LaserTrunk::ForwardTwin; arg2 = 0 forward only, 1 forward + backward (weight and input grads).
void BM_TwinBlock(benchmark::State& state) {
  bench::ApplyBenchThreads();
  torch::manual_seed(3);
  const int64_t block = state.range(0);
  const int64_t mode = state.range(1);
  const bool backward = state.range(2) != 0;
  const std::vector<int64_t> channels = {1, 4, 8, 16, 32};
  const int64_t in = channels[block - 1], out = channels[block];
  const int64_t h = 80 >> (block - 1), w = 160 >> (block - 1);
  torch::Tensor x = (torch::rand({32, 2 * in, 5, h, w}) < 0.3).to(torch::kFloat);
  x.set_requires_grad(backward);
  torch::Tensor w1 = torch::randn({out, in, 3, 3, 3}, torch::requires_grad());
  torch::Tensor w2 = torch::randn({out, in, 3, 3, 3}, torch::requires_grad());
  torch::Tensor b = torch::randn({2 * out}, torch::requires_grad());
  const std::vector<int64_t> pool = {1, 2, 2};
  auto run = [&] {
    if (mode == 2) return common::nn::ConvLeakyPool122(x, torch::cat({w1, w2}), b, 0.01, 2);
    torch::Tensor y;
    if (mode == 0) {
      auto xs = x.chunk(2, 1);
      auto bs = b.chunk(2, 0);
      y = torch::cat({torch::conv3d(xs[0], w1, bs[0], 1, 1), torch::conv3d(xs[1], w2, bs[1], 1, 1)},
                     1);
    } else {
      y = torch::conv3d(x, torch::cat({w1, w2}), b, 1, 1, 1, 2);
    }
    return torch::leaky_relu(torch::max_pool3d(y, pool, pool), 0.01);
  };
  for (auto _ : state) {
    if (backward) {
      run().sum().backward();
    } else {
      torch::NoGradGuard no_grad;
      benchmark::DoNotOptimize(run());
    }
  }
  state.SetItemsProcessed(state.iterations() * 32);
}
BENCHMARK(BM_TwinBlock)->ArgsProduct({{2, 3, 4}, {0, 1, 2}, {0, 1}})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace socnav
