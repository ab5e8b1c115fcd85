#include "replay/selectors/fifo_selector.h"

#include <stdexcept>
#include <string>

namespace socnav::replay::selectors {

void FifoSelector::Insert(uint64_t key) {
  if (position_.count(key) != 0) {
    throw std::invalid_argument("FifoSelector: key " + std::to_string(key) + " is already present");
  }
  position_.emplace(key, keys_.insert(keys_.end(), key));
}

bool FifoSelector::Delete(uint64_t key) {
  const auto it = position_.find(key);
  if (it == position_.end()) return false;
  keys_.erase(it->second);
  position_.erase(it);
  return true;
}

uint64_t FifoSelector::Select(std::mt19937_64& /*rng*/) {
  if (keys_.empty()) throw std::out_of_range("FifoSelector: selected while empty");
  return keys_.front();
}

}  // namespace socnav::replay::selectors
