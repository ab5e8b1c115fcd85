#pragma once
// What the replay's tables share: items under increasing keys, kept in insertion order and
// evicted oldest first once the table holds more than max_items items or max_bytes bytes; a
// sampler over the live keys; a rate limiter; counters. Two tables sit behind this interface,
// each owning its payload: EnvTable (real transitions over an episode store) and ModelTable
// (imagined transitions as versioned byte blobs). Each table allocates its items from a pool of
// its own (ItemPoolOptions), not from the process heap: the items live long and leave oldest
// first, and in the heap they would sit between the DDS layer's short-lived buffers and fragment
// it, so the heap would grow while the bytes in use stay flat. Not thread-safe: the owner locks.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <memory_resource>
#include <random>
#include <string>
#include <vector>

#include "replay/rate_limiter.h"
#include "replay/selectors/selector.h"

namespace socnav::replay {

struct TableOptions {
  std::string name;
  uint64_t max_items = 1000000;
  uint64_t max_bytes = UINT64_MAX;
  selectors::SelectorKind selector = selectors::SelectorKind::kUniform;
  RateLimiterOptions limiter = RateLimiterOptions::MinSize(1);
};

struct TableCounters {
  uint64_t inserts = 0;             // items added, ever
  uint64_t samples = 0;             // items handed out, ever
  uint64_t evictions = 0;           // items evicted, ever
  uint64_t bytes = 0;               // payload held now
  uint64_t items = 0;               // items held now
  uint64_t dropped_duplicates = 0;  // inputs dropped as already stored, ever
  uint64_t rejected = 0;            // inputs refused, ever
};

// The pool options of a table's item pool: blocks up to 128 KiB (an episode's step vector) come
// from the pool's own chunks; freed blocks are reused for the next items, so a full table's pool
// stops growing.
std::pmr::pool_options ItemPoolOptions();

class Table {
 public:
  explicit Table(const TableOptions& options);
  virtual ~Table() = default;
  Table(const Table&) = delete;
  Table& operator=(const Table&) = delete;

  const std::string& name() const { return options_.name; }
  // Live items.
  std::size_t size() const { return next_key_ - first_key_; }
  // Payload bytes held now (what max_bytes bounds).
  virtual uint64_t bytes() const = 0;
  TableCounters counters() const;
  RateLimiter& limiter() { return limiter_; }
  const RateLimiter& limiter() const { return limiter_; }

  // Draws n live keys (throws std::out_of_range when empty) and counts them as samples here and,
  // when `paced`, in the rate limiter; the caller consults the limiter first.
  std::vector<uint64_t> SampleKeys(std::size_t n, std::mt19937_64& rng, bool paced = true);

 protected:
  // Registers the item a subclass has just stored as the newest key, then evicts oldest items
  // while past capacity; returns the new item's key.
  uint64_t AddItem();
  // The oldest live key.
  uint64_t first_key() const { return first_key_; }
  // Frees the payload of the oldest item (first_key()).
  virtual void ReleaseOldest() = 0;

  TableCounters counters_;  // subclasses count dropped_duplicates and rejected

 private:
  TableOptions options_;
  std::unique_ptr<selectors::Selector> selector_;
  RateLimiter limiter_;
  uint64_t first_key_ = 0;
  uint64_t next_key_ = 0;
};

}  // namespace socnav::replay
