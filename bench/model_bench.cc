// World model benchmarks: BM_WorldModelTrain/16 (one item = one training sample of one ensemble
// member) and BM_WorldModelRollout/256 (one item = one imagined transition), at the default
// architecture (LEAN, WorldModelOptions::FromConfig of a default config: 80 x 160 maps, 10
// frames); BM_SeedWorldModelTrain/16 and BM_SeedWorldModelRollout/256 the same at the seed's
// architecture (SEED), the figures to set against the seed's own. SOCNAV_THREADS sets the
// intra-op thread count (default 1), OPENBLAS_NUM_THREADS=1. SOCNAV_DEVICE (default "cpu", or
// "cuda[:N]") puts the model on that device (bench/gpu_check.sh): the training benchmarks' batch
// too, while the rollouts start from CPU states and get CPU transitions back, as the model
// server's do.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <optional>
#include <random>

#include "bench/bench_threads.h"
#include "idl/config.pb.h"
#include "modelserver/ensemble.h"
#include "modelserver/rollout.h"

namespace socnav::modelserver {
namespace {

// Binary stacks with ~3 % of pixels set, as obstacle maps are.
torch::Tensor SparseStacks(int64_t n, const config::MapConfig& map) {
  return torch::rand({n, map.frames(), map.rows(), map.cols()}).lt(0.03).to(torch::kUInt8);
}

TransitionDataset Dataset(int64_t n, const config::Config& cfg) {
  TransitionDataset d;
  d.stack = SparseStacks(n, cfg.map());
  d.next_map = d.stack.select(1, cfg.map().frames() - 1).clone();
  d.velocity = torch::rand({n, 2});
  d.goal = torch::rand({n, 2});
  d.action = torch::rand({n, 2}) * 2 - 1;
  d.reward = torch::randn({n});
  return d;
}

config::Config BenchConfig(int64_t batch, config::WorldModelArchitecture architecture) {
  config::Config cfg;
  cfg.mutable_world_model()->set_architecture(architecture);
  cfg.mutable_world_model()->set_ensemble_size(1);
  cfg.mutable_world_model()->set_elites(1);
  cfg.mutable_world_model()->set_batch_size(static_cast<uint32_t>(batch));
  cfg.mutable_world_model()->set_holdout_fraction(0.0);
  return cfg;
}

void TrainBench(benchmark::State& state, config::WorldModelArchitecture architecture) {
  const std::optional<torch::Device> device = bench::BenchDeviceOrSkip(state);
  if (!device) return;
  torch::manual_seed(1);
  const int64_t batch = state.range(0);
  const config::Config cfg = BenchConfig(batch, architecture);
  Ensemble ensemble(cfg, 1, *device);
  WorldModelImpl& model = *ensemble.member(0);
  torch::optim::Adam adam(model.parameters(), torch::optim::AdamOptions(cfg.world_model().lr()));
  const TransitionDataset data = Dataset(batch, cfg);
  const WorldModelInput in{data.stack.to(*device), data.velocity.to(*device), data.goal.to(*device),
                           data.action.to(*device)};
  const torch::Tensor next_map = data.next_map.to(*device);
  const torch::Tensor reward = data.reward.to(*device);
  const auto step = [&] {
    adam.zero_grad();
    model.Loss(model.forward(in), next_map, reward).total.backward();
    adam.step();
    bench::SyncDevice(*device);
  };
  step();  // first-call allocations and oneDNN primitive creation outside the timing
  for (auto _ : state) step();
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["gflop_fwd_per_sample"] = model.FlopsPerSample() / 1e9;
}
void BM_WorldModelTrain(benchmark::State& state) { TrainBench(state, config::LEAN); }
void BM_SeedWorldModelTrain(benchmark::State& state) { TrainBench(state, config::SEED); }
BENCHMARK(BM_WorldModelTrain)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(4.0);
BENCHMARK(BM_SeedWorldModelTrain)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(4.0);

void RolloutBench(benchmark::State& state, config::WorldModelArchitecture architecture) {
  const std::optional<torch::Device> device = bench::BenchDeviceOrSkip(state);
  if (!device) return;
  torch::manual_seed(2);
  const int64_t batch = state.range(0);
  const config::Config cfg = BenchConfig(batch, architecture);
  const Ensemble ensemble(cfg, 1, *device);
  const Rollout rollout(ensemble, cfg);
  StartStates start{SparseStacks(batch, cfg.map()), torch::rand({batch, 2}),
                    torch::full({batch, 2}, 0.9f)};  // goals ~9 m away: no arrivals
  const PolicyFn policy = [](const torch::Tensor& stack, const torch::Tensor&,
                             const torch::Tensor&) {
    return torch::zeros({stack.size(0), 2});
  };
  std::mt19937_64 rng(3);
  rollout.Run(start, 1, policy, rng);  // first-call costs outside the timing
  int64_t items = 0;
  for (auto _ : state) items += rollout.Run(start, 1, policy, rng).size();
  state.SetItemsProcessed(items);
  state.counters["gflop_fwd_per_sample"] = ensemble.member(0)->FlopsPerSample() / 1e9;
}
void BM_WorldModelRollout(benchmark::State& state) { RolloutBench(state, config::LEAN); }
void BM_SeedWorldModelRollout(benchmark::State& state) { RolloutBench(state, config::SEED); }
BENCHMARK(BM_WorldModelRollout)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(8.0);
BENCHMARK(BM_SeedWorldModelRollout)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(8.0);

}  // namespace
}  // namespace socnav::modelserver
