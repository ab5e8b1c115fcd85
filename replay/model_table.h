#pragma once
// The "model" table: imagined transitions as opaque byte blobs (the world model's encoding, in
// map space) with the model and policy versions that made them. Held in memory only.

#include <cstdint>
#include <deque>
#include <string>

#include "replay/table.h"

namespace socnav::replay {

struct ImaginedItem {
  std::string data;
  uint64_t model_version = 0;
  uint64_t policy_version = 0;
};

class ModelTable : public Table {
 public:
  explicit ModelTable(const TableOptions& options);

  // Stores one item; its data bytes count against max_bytes. Returns its key.
  uint64_t Insert(ImaginedItem item);

  // The item under a live key; throws std::out_of_range for any other key.
  const ImaginedItem& Get(uint64_t key) const;

  uint64_t bytes() const override { return bytes_; }

 private:
  void ReleaseOldest() override;

  std::deque<ImaginedItem> items_;  // items_[key - first_key()]
  uint64_t bytes_ = 0;
};

}  // namespace socnav::replay
