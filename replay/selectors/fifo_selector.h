#pragma once
// Always the oldest live key (Reverb's Fifo selector): keys in insertion order in a list, list
// positions in a hash map. Insert, Delete and Sample are O(1).

#include <list>
#include <unordered_map>

#include "replay/selectors/selector.h"

namespace socnav::replay::selectors {

class FifoSelector : public Selector {
 public:
  void Insert(uint64_t key) override;
  bool Delete(uint64_t key) override;
  uint64_t Select(std::mt19937_64& rng) override;
  std::size_t size() const override { return keys_.size(); }

 private:
  std::list<uint64_t> keys_;
  std::unordered_map<uint64_t, std::list<uint64_t>::iterator> position_;
};

}  // namespace socnav::replay::selectors
