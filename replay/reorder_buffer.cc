#include "replay/reorder_buffer.h"

#include <iterator>
#include <stdexcept>
#include <utility>

namespace socnav::replay {

ReorderBuffer::ReorderBuffer(std::size_t max_per_actor, std::size_t max_total)
    : max_per_actor_(max_per_actor), max_total_(max_total) {
  if (max_per_actor_ == 0 || max_total_ == 0) {
    throw std::invalid_argument("ReorderBuffer: max_per_actor and max_total must be at least 1");
  }
}

uint64_t ReorderBuffer::NextExpected(uint32_t actor, uint64_t watermark) const {
  uint64_t next = watermark + 1;
  const auto a = actors_.find(actor);
  if (a == actors_.end()) return next;
  for (auto it = a->second.find(next); it != a->second.end() && it->first == next && !it->second;
       ++it) {
    ++next;
  }
  return next;
}

void ReorderBuffer::Hold(uint32_t actor, uint64_t sequence,
                         std::vector<common::StepRecord> records) {
  Add(actor, sequence, std::move(records));
}

void ReorderBuffer::Skip(uint32_t actor, uint64_t sequence) { Add(actor, sequence, std::nullopt); }

void ReorderBuffer::Add(uint32_t actor, uint64_t sequence,
                        std::optional<std::vector<common::StepRecord>> entry) {
  Entries& entries = actors_[actor];
  const bool batch = entry.has_value();
  if (!entries.emplace(sequence, std::move(entry)).second) return;
  ++total_;
  if (batch) {
    ++counters_.held;
    ++counters_.held_ever;
  }
  if (entries.size() > max_per_actor_) {
    const auto highest = std::prev(entries.end());
    if (highest->second) ++counters_.overflow;
    Erase(entries, highest);
  }
  if (total_ > max_total_) DropFromLargest();
}

void ReorderBuffer::DropFromLargest() {
  auto largest = actors_.begin();
  for (auto a = actors_.begin(); a != actors_.end(); ++a) {
    if (a->second.size() > largest->second.size()) largest = a;
  }
  Entries& entries = largest->second;
  const auto highest = std::prev(entries.end());
  if (highest->second) ++counters_.overflow;
  Erase(entries, highest);
  if (entries.empty()) actors_.erase(largest);
}

std::optional<HeldBatch> ReorderBuffer::TakeNext(uint32_t actor, uint64_t watermark) {
  const auto a = actors_.find(actor);
  if (a == actors_.end()) return std::nullopt;
  Entries& entries = a->second;
  while (!entries.empty() && entries.begin()->first <= watermark) Erase(entries, entries.begin());
  const uint64_t next = NextExpected(actor, watermark);
  std::optional<HeldBatch> out;
  const auto it = entries.find(next);
  if (it != entries.end()) {
    out = HeldBatch{next, std::move(*it->second)};
    ++counters_.released;
    Erase(entries, it);
  }
  if (entries.empty()) actors_.erase(a);
  return out;
}

void ReorderBuffer::Erase(Entries& entries, Entries::iterator it) {
  if (it->second) --counters_.held;
  --total_;
  entries.erase(it);
}

}  // namespace socnav::replay
