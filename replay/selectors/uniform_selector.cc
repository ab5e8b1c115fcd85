#include "replay/selectors/uniform_selector.h"

#include <stdexcept>
#include <string>

namespace socnav::replay::selectors {

void UniformSelector::Insert(uint64_t key) {
  if (!position_.emplace(key, keys_.size()).second) {
    throw std::invalid_argument("UniformSelector: key " + std::to_string(key) +
                                " is already present");
  }
  keys_.push_back(key);
}

bool UniformSelector::Delete(uint64_t key) {
  const auto it = position_.find(key);
  if (it == position_.end()) return false;
  const std::size_t hole = it->second;
  position_.erase(it);
  const uint64_t last = keys_.back();
  keys_.pop_back();
  if (hole < keys_.size()) {
    keys_[hole] = last;
    position_[last] = hole;
  }
  return true;
}

uint64_t UniformSelector::Select(std::mt19937_64& rng) {
  if (keys_.empty()) throw std::out_of_range("UniformSelector: selected while empty");
  return keys_[std::uniform_int_distribution<std::size_t>(0, keys_.size() - 1)(rng)];
}

}  // namespace socnav::replay::selectors
