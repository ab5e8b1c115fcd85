// IngestQueue: the replay's group commit without DDS. Batches are queued in sequence order per
// actor, held across gaps, skipped when malformed, stored by one InsertBatches call per Commit,
// and acknowledged only as far as they are contiguous and stored.

#include "replay/ingest_queue.h"

#include <gtest/gtest.h>

#include <vector>

#include "test_records.h"
#include "tests/support/scratch_dir.h"

namespace socnav::replay {
namespace {

using testing_records::MakeRecord;

constexpr uint32_t kBeams = 16;

config::Config Cfg() {
  config::Config cfg;
  cfg.mutable_laser()->set_beams(kBeams);
  cfg.mutable_map()->set_frames(4);
  cfg.mutable_replay()->set_min_size_to_sample(1);
  cfg.mutable_replay()->set_fsync(false);
  return cfg;
}

// Fills batch `seq` of `actor`: steps [3 * (seq - 1), 3 * seq) of one long episode.
auto Fill(uint32_t actor, uint64_t seq) {
  return [actor, seq](std::vector<common::StepRecord>* records) {
    records->clear();
    for (uint32_t k = 3 * (seq - 1); k < 3 * seq; ++k) {
      records->push_back(MakeRecord(actor, 1, k, kBeams));
    }
  };
}

TEST(IngestQueue, ContiguousBatchesAreCommittedTogetherAndAcknowledgedOncePerActor) {
  ReplayService service(Cfg());
  service.Recover(test_support::ClearedDir("ingest_queue", "contiguous"));
  IngestQueue queue(&service, 16);
  queue.Add(1, 1, Fill(1, 1));
  queue.Add(1, 2, Fill(1, 2));
  queue.Add(2, 1, Fill(2, 1));
  EXPECT_EQ(queue.queued(), 3u);
  EXPECT_EQ(service.Watermark(1), 0u);  // nothing stored before Commit

  const IngestCommit commit = queue.Commit();
  EXPECT_EQ(commit.batches, 3u);
  EXPECT_FALSE(commit.error);
  EXPECT_EQ(commit.acknowledged, (std::map<uint32_t, uint64_t>{{1, 2}, {2, 1}}));
  EXPECT_EQ(service.Watermark(1), 2u);
  EXPECT_EQ(service.Watermark(2), 1u);
  EXPECT_EQ(queue.queued(), 0u);
  EXPECT_EQ(queue.Commit().batches, 0u);
}

TEST(IngestQueue, ABatchAboveAGapWaitsUntilTheGapFills) {
  ReplayService service(Cfg());
  service.Recover(test_support::ClearedDir("ingest_queue", "gap"));
  IngestQueue queue(&service, 16);
  queue.Add(1, 1, Fill(1, 1));
  queue.Add(1, 3, Fill(1, 3));  // 2 is missing
  EXPECT_EQ(queue.queued(), 1u);
  EXPECT_EQ(queue.reorder_counters().held, 1u);
  EXPECT_EQ(queue.Commit().acknowledged.at(1), 1u);
  EXPECT_EQ(service.Watermark(1), 1u);

  queue.Add(1, 2, Fill(1, 2));  // fills the gap: 2 and the held 3 go in this pass
  EXPECT_EQ(queue.queued(), 2u);
  EXPECT_EQ(queue.reorder_counters().held, 0u);
  EXPECT_EQ(queue.reorder_counters().released, 1u);
  const IngestCommit commit = queue.Commit();
  EXPECT_EQ(commit.batches, 2u);
  EXPECT_EQ(commit.acknowledged.at(1), 3u);
  EXPECT_EQ(service.Watermark(1), 3u);
}

TEST(IngestQueue, AMalformedBatchCountsAsArrivedAndReleasesTheOnesAfterIt) {
  ReplayService service(Cfg());
  service.Recover(test_support::ClearedDir("ingest_queue", "skip"));
  IngestQueue queue(&service, 16);
  queue.Add(1, 1, Fill(1, 1));
  queue.Add(1, 3, Fill(1, 3));
  EXPECT_EQ(queue.queued(), 1u);
  queue.Skip(1, 2);  // batch 2 was dropped by validation: 3 may follow 1
  EXPECT_EQ(queue.queued(), 2u);
  const IngestCommit commit = queue.Commit();
  EXPECT_EQ(commit.acknowledged.at(1), 3u);
  EXPECT_EQ(service.Watermark(1), 3u);
}

TEST(IngestQueue, ADuplicateIsAcknowledgedButNotStoredAgain) {
  ReplayService service(Cfg());
  service.Recover(test_support::ClearedDir("ingest_queue", "duplicate"));
  IngestQueue queue(&service, 16);
  queue.Add(1, 1, Fill(1, 1));
  queue.Add(1, 2, Fill(1, 2));
  queue.Commit();
  const uint64_t inserts = service.EnvInserts();

  queue.Add(1, 2, Fill(1, 2));  // the actor resent what was already stored
  const IngestCommit commit = queue.Commit();
  EXPECT_EQ(commit.batches, 1u);
  EXPECT_EQ(commit.acknowledged.at(1), 2u);  // the actor learns its watermark again
  EXPECT_EQ(service.EnvInserts(), inserts);
}

TEST(IngestQueue, AFailedCommitAcknowledgesNothing) {
  ReplayService service(Cfg());  // never recovered: inserting throws
  IngestQueue queue(&service, 16);
  queue.Add(4, 1, Fill(4, 1));
  const IngestCommit commit = queue.Commit();
  ASSERT_TRUE(commit.error);
  EXPECT_TRUE(commit.acknowledged.empty());
  EXPECT_EQ(commit.first_actor, 4u);
  EXPECT_EQ(commit.first_sequence, 1u);
  EXPECT_EQ(queue.queued(), 0u);  // the actor sends it again
}

}  // namespace
}  // namespace socnav::replay
