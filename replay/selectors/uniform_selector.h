#pragma once
// Every live key equally likely: keys in a dense vector, positions in a hash map; delete swaps
// the last key into the hole. Insert, Delete and Sample are O(1).

#include <unordered_map>
#include <vector>

#include "replay/selectors/selector.h"

namespace socnav::replay::selectors {

class UniformSelector : public Selector {
 public:
  void Insert(uint64_t key) override;
  bool Delete(uint64_t key) override;
  uint64_t Select(std::mt19937_64& rng) override;
  std::size_t size() const override { return keys_.size(); }

 private:
  std::vector<uint64_t> keys_;
  std::unordered_map<uint64_t, std::size_t> position_;
};

}  // namespace socnav::replay::selectors
