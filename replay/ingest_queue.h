#pragma once
// The replay's group commit of actor batches (docs/ARCHITECTURE.md §3), DDS-free: valid batches
// of one ingest pass are queued in sequence order per actor (a batch above the next expected
// sequence waits in a ReorderBuffer until the gap fills; a malformed one counts as arrived), and
// Commit stores them with one log fsync through ReplayService::InsertBatches and says which
// watermark to acknowledge per actor. Not thread-safe: the ingest thread owns it.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/step_record.h"
#include "replay/reorder_buffer.h"
#include "replay/replay_service.h"

namespace socnav::replay {

// What one Commit did.
struct IngestCommit {
  std::size_t batches = 0;                    // batches handed to the service
  std::map<uint32_t, uint64_t> acknowledged;  // per actor: the watermark to publish
  std::optional<std::string> error;           // the service threw: nothing acknowledged
  uint32_t first_actor = 0;                   // the first batch of the pass, for the error
  uint64_t first_sequence = 0;
};

class IngestQueue {
 public:
  // Commits into `service` (must outlive this); holds at most `reorder_max_per_actor` batches
  // per actor ahead of a gap.
  IngestQueue(ReplayService* service, std::size_t reorder_max_per_actor);

  // Queues batch `sequence` of `actor`, whose records `fill` writes into reused storage, or
  // holds it while an earlier sequence is missing; releases held batches it makes contiguous.
  void Add(uint32_t actor, uint64_t sequence,
           const std::function<void(std::vector<common::StepRecord>*)>& fill);

  // Records that batch `sequence` of `actor` was dropped as malformed (it counts as arrived) and
  // releases the held batches after it.
  void Skip(uint32_t actor, uint64_t sequence);

  // Stores the queued batches with one fsync, then empties the queue. A batch stored or found a
  // duplicate moves its actor's acknowledged watermark; a failure acknowledges nothing (the
  // actors send the batches again).
  IngestCommit Commit();

  // Batches queued for the next Commit.
  std::size_t queued() const { return queued_; }

  ReorderCounters reorder_counters() const { return reorder_.counters(); }

 private:
  struct QueuedBatch {
    uint32_t actor = 0;
    uint64_t sequence = 0;
    std::vector<common::StepRecord> records;
  };

  // The watermark of `actor` once the batches queued in this pass are stored.
  uint64_t QueuedWatermark(uint32_t actor) const;
  // A queue slot for one more batch (its records' storage reused from earlier passes).
  QueuedBatch& QueueSlot(uint32_t actor, uint64_t sequence);
  // Queues the held batches of `actor` that are contiguous with its queued watermark now.
  void ReleaseHeld(uint32_t actor);

  ReplayService* service_;
  ReorderBuffer reorder_;
  // This pass's batches, [0, queued_) in use, and the highest contiguous sequence per actor.
  std::vector<QueuedBatch> queue_;
  std::size_t queued_ = 0;
  std::map<uint32_t, uint64_t> queued_marks_;
};

}  // namespace socnav::replay
