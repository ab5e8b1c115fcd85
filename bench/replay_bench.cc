// Replay service: ingest of actor batches through the segment log (BM_ReplayInsert, one item =
// one agent-step; BM_ReplayInsertGroup, several batches per fsync) and sampling with both
// obstacle-map stacks rebuilt (BM_ReplaySampleRebuild, one item = one transition), at the reference
// settings: 360 beams, 10 x 80 x 160 stacks; and the "model" table turning over when full
// (BM_ReplayImaginedTurnover, one item = one imagined transition inserted, and one sampled).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "replay/replay_service.h"
#include "replay/sample.h"
#include "sim/scan_codec.h"

namespace socnav::replay {
namespace {

constexpr uint32_t kWorlds = 16;
constexpr uint32_t kAgents = 4;
constexpr uint32_t kEpisodeSteps = 100;

std::string BenchDir(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("socnav_bench_replay_" + std::string(name) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

config::Config BenchConfig(bool fsync) {
  config::Config cfg;
  config::ReplayConfig* r = cfg.mutable_replay();
  r->set_env_max_items(100000);
  r->set_min_size_to_sample(1);
  r->set_segment_bytes(16u << 20);
  r->set_fsync(fsync);
  return cfg;
}

// A scan of a robot in a corridor with a few pedestrians: about half the beams return.
std::vector<uint16_t> SyntheticScan(const config::LaserConfig& laser, std::mt19937& rng) {
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  sim::Scan scan(laser.beams());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const float a = -1.5708f + 3.1416f * i / (scan.size() - 1);
    const float wall = 1.5f / std::max(0.05f, std::fabs(std::sin(a)));
    scan[i] = std::min<float>(laser.range_max_m(), wall + 0.05f * uni(rng));
    if (uni(rng) < 0.05f) scan[i] = 0.8f + 2.0f * uni(rng);
  }
  return sim::ScanToMm(scan, laser.range_max_m());
}

// Steps `step0 .. step0 + steps - 1` of every agent of every world of one actor.
class BatchMaker {
 public:
  BatchMaker(const config::LaserConfig& laser, uint32_t steps) : steps_(steps) {
    std::mt19937 rng(1);
    for (int i = 0; i < 64; ++i) scans_.push_back(SyntheticScan(laser, rng));
    batch_.resize(kWorlds * kAgents * steps);
  }

  const std::vector<common::StepRecord>& Next() {
    std::size_t i = 0;
    for (uint32_t w = 0; w < kWorlds; ++w) {
      for (uint32_t a = 0; a < kAgents; ++a) {
        for (uint32_t s = 0; s < steps_; ++s, ++i) {
          const uint64_t t = tick_ + s;
          common::StepRecord& r = batch_[i];
          r.world = w;
          r.agent = a;
          r.episode = t / kEpisodeSteps;
          r.step = static_cast<uint32_t>(t % kEpisodeSteps);
          r.scan_mm = scans_[(t + 7 * a + 13 * w) % scans_.size()];
          r.pose = {0.05f * r.step, 0.01f * a, 0.02f * r.step};
          r.velocity = {0.5f, 0.1f};
          r.goal_local = {4.0f, 0.5f};
          r.action = {0.1f, -0.2f};
          r.reward = 0.01f;
          r.truncated = r.step == kEpisodeSteps - 1;
        }
      }
    }
    tick_ += steps_;
    return batch_;
  }

 private:
  uint32_t steps_;
  uint64_t tick_ = 0;
  std::vector<std::vector<uint16_t>> scans_;
  std::vector<common::StepRecord> batch_;
};

void BM_ReplayInsert(benchmark::State& state) {
  const bool fsync = state.range(0) != 0;
  const auto steps = static_cast<uint32_t>(state.range(1));
  const std::string dir = BenchDir("insert");
  const config::Config cfg = BenchConfig(fsync);
  {
    ReplayService service(cfg);
    service.Recover(dir);
    BatchMaker maker(cfg.laser(), steps);
    uint64_t sequence = 0;
    for (auto _ : state) {
      benchmark::DoNotOptimize(service.InsertBatch(0, ++sequence, maker.Next()));
    }
    const ServiceCounters c = service.Counters();
    state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kWorlds * kAgents * steps);
    state.counters["log_MB_per_s"] =
        benchmark::Counter(static_cast<double>(c.log.bytes) / 1e6, benchmark::Counter::kIsRate);
    state.counters["bytes_per_step"] =
        static_cast<double>(c.episodes.bytes) / std::max<uint64_t>(1, c.episodes.records);
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ReplayInsert)
    ->ArgNames({"fsync", "steps"})
    ->Args({0, 4})
    ->Args({1, 4})
    ->Args({1, 16})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// Group commit: `group` batches per InsertBatches call, one fsync for all of them (what the
// replay's ingest thread does with the batches of one take).
void BM_ReplayInsertGroup(benchmark::State& state) {
  const auto steps = static_cast<uint32_t>(state.range(0));
  const auto group = static_cast<std::size_t>(state.range(1));
  const std::string dir = BenchDir("insert_group");
  const config::Config cfg = BenchConfig(true);
  {
    ReplayService service(cfg);
    service.Recover(dir);
    BatchMaker maker(cfg.laser(), steps);
    std::vector<std::vector<common::StepRecord>> records(group);
    std::vector<BatchToInsert> batches(group);
    uint64_t sequence = 0;
    for (auto _ : state) {
      state.PauseTiming();
      for (std::size_t i = 0; i < group; ++i) {
        records[i] = maker.Next();
        batches[i] = BatchToInsert{0, ++sequence, &records[i]};
      }
      state.ResumeTiming();
      benchmark::DoNotOptimize(service.InsertBatches(batches));
    }
    const ServiceCounters c = service.Counters();
    state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * group) * kWorlds * kAgents *
                            steps);
    state.counters["fsyncs_per_batch"] =
        static_cast<double>(c.log.fsyncs) / std::max<uint64_t>(1, c.batches);
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ReplayInsertGroup)
    ->ArgNames({"steps", "group"})
    ->Args({4, 4})
    ->Args({4, 16})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

void BM_ReplaySampleRebuild(benchmark::State& state) {
  const auto batch = static_cast<std::size_t>(state.range(0));
  const std::string dir = BenchDir("sample");
  const config::Config cfg = BenchConfig(false);
  {
    ReplayService service(cfg);
    service.Recover(dir);
    BatchMaker maker(cfg.laser(), 10);
    for (uint64_t seq = 1; seq <= 30; ++seq) service.InsertBatch(0, seq, maker.Next());
    const sim::ObstacleMapEncoder encoder(cfg.map(), cfg.laser());
    const std::size_t stack =
        static_cast<std::size_t>(cfg.map().frames()) * cfg.map().rows() * cfg.map().cols();
    std::vector<uint8_t> obs(batch * stack);
    std::vector<uint8_t> next(batch * stack);
    std::mt19937_64 rng(1);
    for (auto _ : state) {
      const SampleResult result = service.Sample(kEnvTable, batch, rng);
      for (std::size_t i = 0; i < result.items.size(); ++i) {
        RebuildStacks(std::get<TransitionSample>(result.items[i]), encoder, cfg.laser(),
                      obs.data() + i * stack, next.data() + i * stack);
      }
      benchmark::DoNotOptimize(obs.data());
      benchmark::DoNotOptimize(next.data());
    }
    state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * batch));
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ReplaySampleRebuild)->Arg(32)->Unit(benchmark::kMillisecond);

// A full "model" table (the default 100 000 items) taking batches of `batch` imagined transitions
// of 845 bytes (a quickstart one) and handing out as many: the table's steady state.
void BM_ReplayImaginedTurnover(benchmark::State& state) {
  constexpr std::size_t kItemBytes = 845;
  const auto batch = static_cast<std::size_t>(state.range(0));
  const std::string dir = BenchDir("imagined");
  const config::Config cfg = BenchConfig(false);
  {
    ReplayService service(cfg);
    service.Recover(dir);
    const std::vector<ImaginedItem> items(batch, ImaginedItem{std::string(kItemBytes, 'x'), 1, 1});
    for (uint64_t stored = 0; stored < cfg.replay().model_max_items(); stored += batch) {
      service.InsertImagined(items);
    }
    std::mt19937_64 rng(1);
    for (auto _ : state) {
      service.InsertImagined(items);
      benchmark::DoNotOptimize(service.Sample(kModelTable, batch, rng));
    }
    state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * batch));
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ReplayImaginedTurnover)->Arg(256)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace socnav::replay
