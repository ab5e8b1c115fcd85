#pragma once
// How a table picks items to sample (Reverb's selectors): a set of live keys with O(1) updates.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>

namespace socnav::replay::selectors {

class Selector {
 public:
  virtual ~Selector() = default;
  // Adds `key`; throws std::invalid_argument when it is already present.
  virtual void Insert(uint64_t key) = 0;
  // Removes `key`; returns false (and changes nothing) when it is not present.
  virtual bool Delete(uint64_t key) = 0;
  // One live key; throws std::out_of_range when there is none.
  virtual uint64_t Select(std::mt19937_64& rng) = 0;
  // Number of live keys.
  virtual std::size_t size() const = 0;
};

enum class SelectorKind { kUniform, kFifo };

// A new, empty selector of the given kind.
std::unique_ptr<Selector> MakeSelector(SelectorKind kind);

}  // namespace socnav::replay::selectors
