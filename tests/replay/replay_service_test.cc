#include "replay/replay_service.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <map>
#include <string>

#include "test_records.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/wait_until.h"

namespace socnav::replay {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using testing_records::MakeEpisode;
using testing_records::MakeRecord;

constexpr uint32_t kBeams = 16;

// Cancels `service` on destruction, so that no sampler a failed test started stays blocked.
class CancelOnExit {
 public:
  explicit CancelOnExit(ReplayService& service) : service_(service) {}
  ~CancelOnExit() { service_.Cancel(); }
  CancelOnExit(const CancelOnExit&) = delete;
  CancelOnExit& operator=(const CancelOnExit&) = delete;

 private:
  ReplayService& service_;
};

// Whether, within 30 s, the Sample call behind `pending` is seen waiting in the rate limiter
// `limiter` of the service's counters: that limiter counted `waits` calls that had to block while
// the call has not returned.
bool BlockedInSample(const ReplayService& service, const std::future<SampleResult>& pending,
                     RateLimiterCounters ServiceCounters::*limiter, int64_t waits) {
  const auto returned = [&] {
    return pending.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
  };
  bool blocked = false;
  const bool settled = test_support::WaitUntil(
      [&] {
        blocked = (service.Counters().*limiter).sample_waits == waits && !returned();
        return blocked || returned();
      },
      std::chrono::seconds(30));
  return settled && blocked;
}

config::Config Cfg(uint64_t segment_bytes = 1 << 20) {
  config::Config cfg;
  cfg.mutable_laser()->set_beams(kBeams);
  cfg.mutable_map()->set_frames(4);
  config::ReplayConfig* r = cfg.mutable_replay();
  r->set_min_size_to_sample(1);
  r->set_segment_bytes(segment_bytes);
  r->set_fsync(false);
  return cfg;
}

// Batch `seq` of actor `actor`: steps [3 * (seq - 1), 3 * seq) of one long episode.
std::vector<common::StepRecord> Batch(uint32_t actor, uint64_t seq) {
  std::vector<common::StepRecord> out;
  for (uint32_t k = 3 * (seq - 1); k < 3 * seq; ++k) out.push_back(MakeRecord(actor, 1, k, kBeams));
  return out;
}

TEST(ReplayService, InsertSampleAndWatermarks) {
  ReplayService service(Cfg());
  EXPECT_THROW(service.InsertBatch(1, 1, Batch(1, 1)), std::logic_error);
  service.Recover(test_support::ClearedDir("replay_service", "basic"));
  const InsertResult first = service.InsertBatch(1, 1, Batch(1, 1));
  EXPECT_TRUE(first.stored);
  EXPECT_EQ(first.transitions, 2u);
  EXPECT_EQ(first.watermark, 1u);
  EXPECT_EQ(service.InsertBatch(1, 2, Batch(1, 2)).transitions, 3u);
  const InsertResult again = service.InsertBatch(1, 1, Batch(1, 1));
  EXPECT_TRUE(again.duplicate);
  EXPECT_FALSE(again.stored);
  EXPECT_EQ(again.watermark, 2u);
  EXPECT_EQ(service.Watermark(1), 2u);
  EXPECT_EQ(service.Watermark(9), 0u);
  EXPECT_THROW(service.InsertBatch(1, 0, {}), std::invalid_argument);

  std::mt19937_64 rng(1);
  const SampleResult s = service.Sample(kEnvTable, 8, rng);
  ASSERT_EQ(s.wait, WaitStatus::kOk);
  ASSERT_EQ(s.items.size(), 8u);
  for (const SampledItem& item : s.items) {
    const auto& t = std::get<TransitionSample>(item);
    EXPECT_GE(t.step, 1u);
    EXPECT_LE(t.step, 5u);
    EXPECT_EQ(t.frames.size(), std::min<std::size_t>(t.step, 4) + 1);
  }
  EXPECT_THROW(service.Sample("nope", 1, rng), std::invalid_argument);

  EXPECT_EQ(service.InsertImagined({{"blob", 2, 3}}), WaitStatus::kOk);
  const SampleResult m = service.Sample(kModelTable, 2, rng);
  ASSERT_EQ(m.items.size(), 2u);
  EXPECT_EQ(std::get<ImaginedItem>(m.items[0]).data, "blob");
  EXPECT_EQ(std::get<ImaginedItem>(m.items[1]).model_version, 2u);

  const ServiceCounters c = service.Counters();
  EXPECT_EQ(c.env.inserts, 5u);
  EXPECT_EQ(c.env.samples, 8u);
  EXPECT_EQ(c.model.items, 1u);
  EXPECT_EQ(c.batches, 2u);
  EXPECT_EQ(c.duplicate_batches, 1u);
  EXPECT_EQ(c.log.appends, 3u);  // the two batches after segment 0's watermark preamble
  EXPECT_EQ(c.watermarks.at(1), 2u);
}

TEST(ReplayService, SamplingWaitsForMinSizeAndCancels) {
  config::Config cfg = Cfg();
  cfg.mutable_replay()->set_min_size_to_sample(4);
  ReplayService service(cfg);
  service.Recover(test_support::ClearedDir("replay_service", "wait"));
  std::mt19937_64 rng(1);
  service.InsertBatch(1, 1, Batch(1, 1));  // 2 transitions
  EXPECT_EQ(service.Sample(kEnvTable, 1, rng, milliseconds(20)).wait, WaitStatus::kTimeout);
  EXPECT_EQ(service.Counters().env_limiter.sample_waits, 1);
  // Whatever happens below, no sampler is left blocked when the test ends.
  std::future<SampleResult> env_sample, model_sample;
  const CancelOnExit cancel(service);

  // Three samples wait (2 stored, min size 4) until a batch of 3 more is in.
  std::mt19937_64 env_rng(2);
  env_sample = std::async(std::launch::async, [&] {
    return service.Sample(kEnvTable, 3, env_rng, std::chrono::seconds(60));
  });
  ASSERT_TRUE(BlockedInSample(service, env_sample, &ServiceCounters::env_limiter, 2));
  ASSERT_TRUE(service.InsertBatch(1, 2, Batch(1, 2)).stored);
  ASSERT_EQ(env_sample.wait_for(std::chrono::seconds(30)), std::future_status::ready)
      << "the insert did not wake the sampler";
  const SampleResult woken = env_sample.get();
  EXPECT_EQ(woken.wait, WaitStatus::kOk);
  EXPECT_EQ(woken.items.size(), 3u);

  // A sample of the empty "model" table waits until Cancel.
  model_sample =
      std::async(std::launch::async, [&] { return service.Sample(kModelTable, 1, rng); });
  ASSERT_TRUE(BlockedInSample(service, model_sample, &ServiceCounters::model_limiter, 1));
  service.Cancel();
  ASSERT_EQ(model_sample.wait_for(std::chrono::seconds(30)), std::future_status::ready)
      << "Cancel did not wake the sampler";
  EXPECT_EQ(model_sample.get().wait, WaitStatus::kCancelled);
  EXPECT_EQ(service.Counters().env_limiter.sample_timeouts, 1);
}

TEST(ReplayService, StrictScheduleHoldsGUpdatesPerInsertAndUnpacedSamplesDoNotCount) {
  config::Config cfg = Cfg();
  cfg.mutable_mbpo()->set_schedule(config::STRICT);
  cfg.mutable_mbpo()->set_updates_per_step(2);
  cfg.mutable_mbpo()->set_real_ratio(0.25);
  cfg.mutable_td3()->set_batch_size(8);  // 2 real items per update: 4 samples per insert
  cfg.mutable_replay()->set_samples_per_insert(100.0);  // ignored under STRICT
  cfg.mutable_replay()->set_min_size_to_sample(2);
  cfg.mutable_replay()->set_error_buffer(8.0);  // two inserts' worth, the narrowest STRICT takes
  ReplayService service(cfg);
  service.Recover(test_support::ClearedDir("replay_service", "strict"));
  ASSERT_TRUE(service.InsertBatch(1, 1, Batch(1, 1)).stored);  // 2 transitions: the minimum
  std::mt19937_64 rng(3);
  const auto now = std::chrono::nanoseconds::zero();
  // The model server's unpaced samples neither wait for nor use up the learner's allowance.
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(service.Sample(kEnvTable, 64, rng, now, Pacing::kUnpaced).wait, WaitStatus::kOk);
  }
  // With 5 stored, updates of 2 real items may go on until G x (5 - 2) = 6 updates plus the
  // buffer's 8 samples (4 updates) ahead: 10.
  ASSERT_TRUE(service.InsertBatch(1, 2, Batch(1, 2)).stored);
  int updates = 0;
  while (service.Sample(kEnvTable, 2, rng, now).wait == WaitStatus::kOk) ++updates;
  EXPECT_EQ(updates, 10);
  // Inserts go on while the learner is at most the buffer behind (diff <= 4 x 2 + 8 = 16 samples
  // owed), then wait, and go on after it samples.
  ASSERT_TRUE(service.InsertBatch(1, 3, Batch(1, 3)).stored);
  ASSERT_TRUE(service.InsertBatch(1, 4, Batch(1, 4)).stored);
  EXPECT_EQ(service.InsertBatch(1, 5, Batch(1, 5), milliseconds(20)).wait, WaitStatus::kTimeout);
  while (service.Sample(kEnvTable, 2, rng, now).wait == WaitStatus::kOk) ++updates;
  EXPECT_EQ(updates, 2 * (11 - 2) + 4);
  EXPECT_TRUE(service.InsertBatch(1, 5, Batch(1, 5), milliseconds(20)).stored);
  // An unpaced sample below the minimum size is refused at once.
  ReplayService empty(cfg);
  empty.Recover(test_support::ClearedDir("replay_service", "strict_empty"));
  EXPECT_EQ(empty.Sample(kEnvTable, 1, rng, std::chrono::hours(1), Pacing::kUnpaced).wait,
            WaitStatus::kTimeout);
}

TEST(ReplayService, RecoveryRestoresEveryAcknowledgedBatch) {
  const std::string dir = test_support::ClearedDir("replay_service", "recover");
  const config::Config cfg = Cfg(2048);  // several segments
  std::map<uint32_t, uint64_t> acked;
  {
    ReplayService service(cfg);
    service.Recover(dir);
    for (uint64_t seq = 1; seq <= 8; ++seq) {
      for (uint32_t actor : {1u, 2u})
        acked[actor] = service.InsertBatch(actor, seq, Batch(actor, seq)).watermark;
    }
    EXPECT_GT(service.Counters().log.segments, 2u);
  }  // dropped without any close: what is on disk is all there is
  ReplayService service(cfg);
  const RecoveryReport report = service.Recover(dir);
  EXPECT_EQ(report.corrupt_records, 0u);
  EXPECT_EQ(service.Watermark(1), acked[1]);
  EXPECT_EQ(service.Watermark(2), acked[2]);
  const ServiceCounters c = service.Counters();
  EXPECT_EQ(c.env.items, 2u * (3 * 8 - 1));
  EXPECT_EQ(c.episodes.records, 2u * 3 * 8);
  EXPECT_EQ(c.env_limiter.inserts, static_cast<int64_t>(c.env.items));
  // Resent batches are duplicates after the restart too; the next one goes on.
  EXPECT_TRUE(service.InsertBatch(1, 8, Batch(1, 8)).duplicate);
  EXPECT_TRUE(service.InsertBatch(2, 3, Batch(2, 3)).duplicate);
  const InsertResult next = service.InsertBatch(1, 9, Batch(1, 9));
  EXPECT_TRUE(next.stored);
  EXPECT_EQ(next.transitions, 3u);
  std::mt19937_64 rng(2);
  const SampleResult s = service.Sample(kEnvTable, 4, rng);
  EXPECT_EQ(s.items.size(), 4u);
}

TEST(ReplayService, GroupCommitStoresEveryBatchWithOneFsync) {
  const std::string dir = test_support::ClearedDir("replay_service", "group");
  config::Config cfg = Cfg();
  cfg.mutable_replay()->set_fsync(true);
  {
    ReplayService service(cfg);
    service.Recover(dir);
    ASSERT_TRUE(service.InsertBatch(1, 1, Batch(1, 1)).stored);
    const uint64_t fsyncs = service.Counters().log.fsyncs;
    const std::vector<common::StepRecord> b12 = Batch(1, 2), b13 = Batch(1, 3), b21 = Batch(2, 1);
    const std::vector<common::StepRecord> b11 = Batch(1, 1);
    const std::vector<InsertResult> r = service.InsertBatches({{1, 2, &b12},
                                                               {2, 1, &b21},
                                                               {1, 1, &b11},  // duplicate
                                                               {1, 3, &b13},
                                                               {1, 3, &b13}});  // in-group
    ASSERT_EQ(r.size(), 5u);
    EXPECT_EQ(service.Counters().log.fsyncs, fsyncs + 1);
    EXPECT_TRUE(r[0].stored);
    EXPECT_EQ(r[0].watermark, 2u);
    EXPECT_EQ(r[0].transitions, 3u);
    EXPECT_TRUE(r[1].stored);
    EXPECT_EQ(r[1].watermark, 1u);
    EXPECT_TRUE(r[2].duplicate);
    EXPECT_EQ(r[2].watermark, 2u);
    EXPECT_TRUE(r[3].stored);
    EXPECT_EQ(r[3].watermark, 3u);
    EXPECT_TRUE(r[4].duplicate);
    EXPECT_FALSE(r[4].stored);
    EXPECT_EQ(service.Watermark(1), 3u);
    EXPECT_EQ(service.Watermark(2), 1u);
    const ServiceCounters c = service.Counters();
    EXPECT_EQ(c.batches, 4u);
    EXPECT_EQ(c.duplicate_batches, 2u);
    EXPECT_EQ(c.env.items, 2u + 3 + 3 + 2);
  }
  ReplayService service(cfg);
  service.Recover(dir);
  EXPECT_EQ(service.Watermark(1), 3u);
  EXPECT_EQ(service.Watermark(2), 1u);
  EXPECT_EQ(service.Counters().env.items, 2u + 3 + 3 + 2);
}

TEST(ReplayService, GroupCommitStopsAtACancelledWait) {
  ReplayService service(Cfg());
  service.Recover(test_support::ClearedDir("replay_service", "group_cancel"));
  const std::vector<common::StepRecord> b1 = Batch(1, 1), b2 = Batch(1, 2);
  service.Cancel();
  const std::vector<InsertResult> r = service.InsertBatches({{1, 1, &b1}, {1, 2, &b2}});
  ASSERT_EQ(r.size(), 2u);
  for (const InsertResult& one : r) {
    EXPECT_EQ(one.wait, WaitStatus::kCancelled);
    EXPECT_FALSE(one.stored);
  }
  EXPECT_EQ(service.Watermark(1), 0u);
  EXPECT_EQ(service.Counters().log.appends, 0u);
}

TEST(ReplayService, TornLastBatchIsNotAcknowledgedAndResendIsStored) {
  const std::string dir = test_support::ClearedDir("replay_service", "torn");
  const config::Config cfg = Cfg();
  {
    ReplayService service(cfg);
    service.Recover(dir);
    for (uint64_t seq = 1; seq <= 3; ++seq) service.InsertBatch(7, seq, Batch(7, seq));
  }
  const std::string path = SegmentLog::SegmentPath(dir, 0);
  fs::resize_file(path, fs::file_size(path) - 10);  // a crash inside the write of batch 3
  ReplayService service(cfg);
  const RecoveryReport report = service.Recover(dir);
  EXPECT_EQ(report.torn_tail_bytes, 12u + EncodeStepBatch(7, 3, Batch(7, 3)).size() - 10);
  EXPECT_EQ(service.Watermark(7), 2u);
  EXPECT_TRUE(service.InsertBatch(7, 3, Batch(7, 3)).stored);
  EXPECT_EQ(service.Counters().env.items, 8u);
}

TEST(ReplayService, EvictedSegmentsAreDeletedAndWatermarksSurvive) {
  const std::string dir = test_support::ClearedDir("replay_service", "delete");
  config::Config cfg = Cfg(4096);
  cfg.mutable_replay()->set_env_max_items(20);
  {
    ReplayService service(cfg);
    service.Recover(dir);
    // Short episodes (one per batch) so that whole episodes, and then segments, fall out.
    for (uint64_t seq = 1; seq <= 60; ++seq) {
      service.InsertBatch(3, seq, MakeEpisode(3, seq, 4, kBeams));
    }
    const ServiceCounters c = service.Counters();
    EXPECT_EQ(c.env.items, 20u);
    EXPECT_GT(c.log.segments_deleted, 0u);
    EXPECT_LT(c.log.segments, c.log.segments_created);
  }
  ReplayService service(cfg);
  service.Recover(dir);
  EXPECT_EQ(service.Watermark(3), 60u);
  EXPECT_EQ(service.Counters().env.items, 20u);
  EXPECT_TRUE(service.InsertBatch(3, 1, MakeEpisode(3, 1, 4, kBeams)).duplicate);
}

// Every file in `dir` with its size.
std::map<std::string, uintmax_t> FilesIn(const std::string& dir) {
  std::map<std::string, uintmax_t> out;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    out[e.path().filename().string()] = e.file_size();
  }
  return out;
}

TEST(ReplayService, ALogOfOtherLaserSettingsIsRefusedAndNothingIsDeleted) {
  const std::string dir = test_support::ClearedDir("replay_service", "mismatch");
  const config::Config cfg = Cfg(4096);
  {
    ReplayService service(cfg);
    service.Recover(dir);
    for (uint64_t seq = 1; seq <= 30; ++seq) service.InsertBatch(2, seq, Batch(2, seq));
  }
  const std::map<std::string, uintmax_t> before = FilesIn(dir);
  ASSERT_GT(before.size(), 2u) << "several segments, so that deleting them would show";

  config::Config other = cfg;
  other.mutable_laser()->set_beams(kBeams * 2);
  ReplayService wrong(other);
  try {
    wrong.Recover(dir);
    FAIL() << "a log of 16-beam scans was recovered under laser.beams 32";
  } catch (const LogConfigMismatch& e) {
    EXPECT_NE(std::string(e.what()).find("laser.beams is 32"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("scans of 16 beams"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FilesIn(dir), before);

  ReplayService right(cfg);
  right.Recover(dir);
  EXPECT_EQ(right.Watermark(2), 30u);
  EXPECT_EQ(right.Counters().env.items, 30u * 3 - 1);
}

}  // namespace
}  // namespace socnav::replay
