#include "replay/model_table.h"

#include <stdexcept>
#include <string>

namespace socnav::replay {

ModelTable::ModelTable(const TableOptions& options, std::pmr::memory_resource* upstream)
    : Table(options),
      data_(FifoBytes::kDefaultBlockBytes, upstream),
      pool_(ItemPoolOptions(), upstream),
      items_(&pool_) {}

uint64_t ModelTable::Insert(const ImaginedItem& item) {
  bytes_ += item.data.size();
  items_.push_back(StoredItem{data_.PushBack(item.data), item.model_version, item.policy_version});
  return AddItem();
}

ImaginedItem ModelTable::Get(uint64_t key) const {
  if (key < first_key() || key - first_key() >= items_.size()) {
    throw std::out_of_range("ModelTable: no live item under key " + std::to_string(key));
  }
  const StoredItem& item = items_[key - first_key()];
  return ImaginedItem{std::string(item.data), item.model_version, item.policy_version};
}

void ModelTable::ReleaseOldest() {
  bytes_ -= items_.front().data.size();
  items_.pop_front();
  data_.PopFront();
}

}  // namespace socnav::replay
