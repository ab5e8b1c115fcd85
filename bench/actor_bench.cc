// BM_ActorStep/W: the real actors::ActorLoop stepping W crowd worlds of the default config (the
// paper's: 4 policy-sharing agents per world, 10 obstacles, 360 beams, 10 x 80 x 160 obstacle-map
// stacks, the 3D-CNN PolicyActor) with one batched forward pass of the untrained default policy
// per step over every running agent of every world; no warm-up (every step runs the policy), no
// DDS (records go to a sink that drops them), every agent recorded.
// An "env-step" here is one agent-step: one agent observing (laser), having its stack encoded,
// acting on the batched inference and being moved one 0.1 s step; each produces one transition.
// items_per_second and agent_steps_per_s count those per wall second; world_steps_per_s counts
// worlds advanced by one step (4 agent-steps while all agents run); agent_steps_per_cpu_s divides
// by the stepping thread's CPU time, the per-core rate on a shared machine. One intra-op thread;
// run with OPENBLAS_NUM_THREADS=1 (DESIGN §7). Issue 4's target: >= 200 agent-steps/s per core.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <ctime>
#include <memory>
#include <vector>

#include "actors/actor_loop.h"
#include "actors/torch_policy.h"
#include "common/nn/compute.h"
#include "common/nn/policy_net.h"

namespace socnav::actors {
namespace {

// CPU time of the calling thread, which does all the work with one intra-op thread.
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Drops what the loop emits.
class DroppingSink : public ActorSink {
 public:
  void OnBatch(std::vector<common::StepRecord>) override {}
  void OnEpisode(const EpisodeReport&) override {}
};

void BM_ActorStep(benchmark::State& state) {
  config::ComputeConfig compute;
  compute.set_intra_op_threads(1);
  const torch::Device device = common::nn::ApplyComputeConfig(compute);
  const config::Config cfg;
  torch::manual_seed(1);
  auto net = std::make_shared<common::nn::PolicyActor>(cfg);
  net->to(device);
  ActorOptions options;
  options.actor_id = 1;
  options.worlds = static_cast<uint32_t>(state.range(0));
  options.all_agents = true;
  options.batch_steps = 10;
  DroppingSink sink;
  ActorLoop loop(cfg, options, std::make_shared<TorchPolicy>(net, 0, device), &sink);
  loop.Step();  // first-call allocations outside the timing
  const ActorCounters before = loop.counters();
  const double cpu_before = ThreadCpuSeconds();
  for (auto _ : state) loop.Step();
  const double cpu_seconds = ThreadCpuSeconds() - cpu_before;
  const ActorCounters after = loop.counters();
  const auto agent_steps = static_cast<double>(after.agent_steps - before.agent_steps);
  const auto world_steps = static_cast<double>(after.env_steps - before.env_steps);
  state.SetItemsProcessed(static_cast<int64_t>(agent_steps));
  state.counters["agent_steps_per_s"] =
      benchmark::Counter(agent_steps, benchmark::Counter::kIsRate);
  state.counters["world_steps_per_s"] =
      benchmark::Counter(world_steps, benchmark::Counter::kIsRate);
  state.counters["agent_steps_per_cpu_s"] = agent_steps / cpu_seconds;
}
BENCHMARK(BM_ActorStep)->Arg(1)->Arg(2)->Arg(4)->Arg(8)->UseRealTime()->MinTime(3.0);

}  // namespace
}  // namespace socnav::actors
