#pragma once
// The "model" table: imagined transitions as opaque byte blobs (the world model's encoding, in
// map space) with the model and policy versions that made them. Held in memory only: their
// bytes end to end in a FifoBytes (the table evicts oldest first), their index in the table's
// own pool (ItemPoolOptions).

#include <cstdint>
#include <deque>
#include <memory_resource>
#include <string>
#include <string_view>

#include "replay/fifo_bytes.h"
#include "replay/table.h"

namespace socnav::replay {

struct ImaginedItem {
  std::string data;
  uint64_t model_version = 0;
  uint64_t policy_version = 0;
};

class ModelTable : public Table {
 public:
  // The item bytes' blocks and the index pool's chunks come from `upstream`.
  explicit ModelTable(const TableOptions& options,
                      std::pmr::memory_resource* upstream = std::pmr::new_delete_resource());

  // Stores a copy of `item` in the pool; its data bytes count against max_bytes. Returns its key.
  uint64_t Insert(const ImaginedItem& item);

  // A copy of the item under a live key; throws std::out_of_range for any other key.
  ImaginedItem Get(uint64_t key) const;

  uint64_t bytes() const override { return bytes_; }

 private:
  struct StoredItem {
    std::string_view data;  // in data_
    uint64_t model_version = 0;
    uint64_t policy_version = 0;
  };

  void ReleaseOldest() override;

  FifoBytes data_;
  std::pmr::unsynchronized_pool_resource pool_;  // before items_: it outlives them
  std::pmr::deque<StoredItem> items_;            // items_[key - first_key()]
  uint64_t bytes_ = 0;
};

}  // namespace socnav::replay
