#pragma once
// Per-actor batches that arrived ahead of a gap (DESIGN.md §3): when a replay (re)matches, the
// actor resends everything above the watermark, but the newest batch may reach the replay before
// the resent older ones. Such a batch is held here, neither logged nor acknowledged, until every
// sequence between the watermark and it has arrived, so the watermark stays "the highest
// contiguous sequence durably stored". Sequences dropped as malformed count as arrived (the
// actor would only send the same bytes again). Bounded per actor and over all actors (so a
// sender inventing actor ids cannot grow it): past a bound the highest held sequence goes, of
// that actor or of the actor holding the most (it is the last one a filled gap would release;
// the actor resends it on its next rematch or resend timeout). Not thread-safe: one ingest thread
// owns it.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "common/step_record.h"

namespace socnav::replay {

struct ReorderCounters {
  uint64_t held = 0;       // batches held now, all actors
  uint64_t held_ever = 0;  // batches that had to wait for a gap
  uint64_t released = 0;   // held batches handed back in order
  uint64_t overflow = 0;   // held batches dropped past a bound
};

struct HeldBatch {
  uint64_t sequence = 0;
  std::vector<common::StepRecord> records;
};

class ReorderBuffer {
 public:
  // Holds at most `max_per_actor` entries per actor and `max_total` over all actors (both >= 1);
  // throws std::invalid_argument on 0.
  explicit ReorderBuffer(std::size_t max_per_actor = 1024, std::size_t max_total = 8192);

  // The sequence `actor` needs next to stay contiguous after `watermark`: watermark + 1, past
  // any sequences recorded by Skip.
  uint64_t NextExpected(uint32_t actor, uint64_t watermark) const;

  // Holds a batch above NextExpected until the gap before it fills; a sequence already held is
  // kept as first received. Past the bound the highest held sequence is dropped (counted).
  void Hold(uint32_t actor, uint64_t sequence, std::vector<common::StepRecord> records);

  // Records that `sequence` of `actor` was dropped as malformed, so it does not block the batches
  // after it.
  void Skip(uint32_t actor, uint64_t sequence);

  // Forgets everything of `actor` at or below `watermark`, then hands out the held batch of
  // sequence NextExpected(actor, watermark), if it is here.
  std::optional<HeldBatch> TakeNext(uint32_t actor, uint64_t watermark);

  ReorderCounters counters() const { return counters_; }

 private:
  // Per actor, by sequence: a held batch, or nullopt for a skipped sequence.
  using Entries = std::map<uint64_t, std::optional<std::vector<common::StepRecord>>>;

  void Add(uint32_t actor, uint64_t sequence, std::optional<std::vector<common::StepRecord>> entry);
  void Erase(Entries& entries, Entries::iterator it);
  // Drops the highest entry of the actor holding the most (past max_total).
  void DropFromLargest();

  std::size_t max_per_actor_;
  std::size_t max_total_;
  std::size_t total_ = 0;  // entries over all actors
  std::map<uint32_t, Entries> actors_;
  ReorderCounters counters_;
};

}  // namespace socnav::replay
