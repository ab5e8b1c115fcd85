#include "replay/ingest_queue.h"

#include <algorithm>
#include <exception>
#include <utility>

namespace socnav::replay {

IngestQueue::IngestQueue(ReplayService* service, std::size_t reorder_max_per_actor)
    : service_(service), reorder_(reorder_max_per_actor) {}

void IngestQueue::Add(uint32_t actor, uint64_t sequence,
                      const std::function<void(std::vector<common::StepRecord>*)>& fill) {
  const uint64_t next = reorder_.NextExpected(actor, QueuedWatermark(actor));
  QueuedBatch& slot = QueueSlot(actor, sequence);
  fill(&slot.records);
  if (sequence > next) {
    reorder_.Hold(actor, sequence, std::move(slot.records));
    --queued_;
    return;
  }
  uint64_t& mark = queued_marks_[actor];
  mark = std::max(mark, sequence);
  ReleaseHeld(actor);
}

void IngestQueue::Skip(uint32_t actor, uint64_t sequence) {
  reorder_.Skip(actor, sequence);
  ReleaseHeld(actor);
}

uint64_t IngestQueue::QueuedWatermark(uint32_t actor) const {
  const auto queued = queued_marks_.find(actor);
  const uint64_t stored = service_->Watermark(actor);
  return queued == queued_marks_.end() ? stored : std::max(stored, queued->second);
}

IngestQueue::QueuedBatch& IngestQueue::QueueSlot(uint32_t actor, uint64_t sequence) {
  if (queued_ == queue_.size()) queue_.emplace_back();
  QueuedBatch& slot = queue_[queued_++];
  slot.actor = actor;
  slot.sequence = sequence;
  return slot;
}

void IngestQueue::ReleaseHeld(uint32_t actor) {
  for (;;) {
    std::optional<HeldBatch> held = reorder_.TakeNext(actor, QueuedWatermark(actor));
    if (!held) return;
    QueuedBatch& slot = QueueSlot(actor, held->sequence);
    slot.records = std::move(held->records);
    queued_marks_[actor] = held->sequence;
  }
}

IngestCommit IngestQueue::Commit() {
  IngestCommit commit;
  std::vector<BatchToInsert> batches(queued_);
  for (std::size_t i = 0; i < queued_; ++i) {
    batches[i] = BatchToInsert{queue_[i].actor, queue_[i].sequence, &queue_[i].records};
  }
  queued_ = 0;
  queued_marks_.clear();
  commit.batches = batches.size();
  if (batches.empty()) return commit;
  commit.first_actor = batches.front().actor;
  commit.first_sequence = batches.front().sequence;
  try {
    const std::vector<InsertResult> results = service_->InsertBatches(batches);
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (results[i].stored || results[i].duplicate) {
        uint64_t& mark = commit.acknowledged[batches[i].actor];
        mark = std::max(mark, results[i].watermark);
      }
    }
  } catch (const std::exception& e) {
    commit.acknowledged.clear();
    commit.error = e.what();
  }
  return commit;
}

}  // namespace socnav::replay
