// BM_TransitionThroughput: actor-sized TransitionBatch samples (32 steps x 360 beams, ~25 KB)
// from a batched writer (as DdsActor's) to a BatchingReader (as DdsReplayServer's ingest) taking
// in another thread of this process, on a loopback domain of its own (190), with the
// Transitions() QoS. Items are agent-steps delivered; bytes
// are wire bytes. The reader lags at most its resource limit (back-pressure), and the run fails
// unless every written batch arrives. bench/dds_vs_ddsperf.sh puts it next to ddsperf.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "bench/dds_bench_batch.h"
#include "common/dds/batching_reader.h"
#include "common/dds/cyclone_config.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"

namespace socnav::bench {
namespace {

namespace dds = common::dds;

void BM_TransitionThroughput(benchmark::State& state) {
  const auto steps_per_batch = static_cast<uint32_t>(state.range(0));
  dds::CycloneOptions options;
  options.domain_id = 190;
  options.receive_buffer_bytes = std::min<uint64_t>(
      options.receive_buffer_bytes, dds::GrantableReceiveBuffer(dds::ReadRmemMax()));
  dds::Domain domain(options);
  dds::Participant participant(domain);
  dds::Topic<wire::TransitionBatch> topic(participant);
  dds::BatchingReader<wire::TransitionBatch> reader(participant, topic, dds::qos::Transitions());
  dds::Writer<wire::TransitionBatch> writer(participant, topic, dds::qos::Transitions(),
                                            dds::Sending::kBatched);
  if (!writer.WaitForMatch(1, std::chrono::seconds(5))) {
    state.SkipWithError("writer and reader did not match");
    return;
  }

  std::atomic<uint64_t> received_steps{0};
  std::atomic<bool> stop{false};
  std::thread consumer([&] {
    while (!stop.load(std::memory_order_relaxed)) {
      const dds::Samples<wire::TransitionBatch>& taken = reader.Pop(std::chrono::milliseconds(10));
      uint64_t steps = 0;
      for (std::size_t i = 0; i < taken.size(); ++i) {
        if (taken.valid(i)) steps += dds::StepCount(taken[i]);
      }
      received_steps.fetch_add(steps, std::memory_order_relaxed);
    }
  });

  const std::vector<common::StepRecord> steps = ActorSteps(steps_per_batch, kBeams);
  dds::BatchEncoder encoder;
  uint64_t sequence = 0;
  for (auto _ : state) {
    writer.Write(encoder.Encode(1, ++sequence, steps));
  }
  writer.Flush();
  const uint64_t sent_steps = sequence * steps_per_batch;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (received_steps.load() < sent_steps && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  stop = true;
  consumer.join();
  if (received_steps.load() != sent_steps) {
    state.SkipWithError("not every written batch arrived");
    return;
  }
  const std::size_t wire_bytes = BatchWireBytes(steps_per_batch, kBeams);
  state.SetItemsProcessed(static_cast<int64_t>(sent_steps));
  state.SetBytesProcessed(static_cast<int64_t>(sequence * wire_bytes));
  state.counters["sample_bytes"] = static_cast<double>(wire_bytes);
  state.counters["samples_per_second"] =
      benchmark::Counter(static_cast<double>(sequence), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TransitionThroughput)->Arg(kBatchSteps)->UseRealTime()->MinTime(2.0);

// BM_BatchEncode: BatchEncoder::Encode of an actor-sized batch, the CPU an actor spends per
// batch before dds_write. Items are agent-steps.
void BM_BatchEncode(benchmark::State& state) {
  const auto steps_per_batch = static_cast<uint32_t>(state.range(0));
  const std::vector<common::StepRecord> steps = ActorSteps(steps_per_batch, kBeams);
  dds::BatchEncoder encoder;
  uint64_t sequence = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(&encoder.Encode(1, ++sequence, steps));
  }
  state.SetItemsProcessed(static_cast<int64_t>(sequence * steps_per_batch));
}
BENCHMARK(BM_BatchEncode)->Arg(kBatchSteps);

}  // namespace
}  // namespace socnav::bench
