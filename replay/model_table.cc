#include "replay/model_table.h"

#include <stdexcept>
#include <string>
#include <utility>

namespace socnav::replay {

ModelTable::ModelTable(const TableOptions& options) : Table(options) {}

uint64_t ModelTable::Insert(ImaginedItem item) {
  bytes_ += item.data.size();
  items_.push_back(std::move(item));
  return AddItem();
}

const ImaginedItem& ModelTable::Get(uint64_t key) const {
  if (key < first_key() || key - first_key() >= items_.size()) {
    throw std::out_of_range("ModelTable: no live item under key " + std::to_string(key));
  }
  return items_[key - first_key()];
}

void ModelTable::ReleaseOldest() {
  bytes_ -= items_.front().data.size();
  items_.pop_front();
}

}  // namespace socnav::replay
