#include "replay/table.h"

namespace socnav::replay {

std::pmr::pool_options ItemPoolOptions() {
  std::pmr::pool_options options;
  options.largest_required_pool_block = std::size_t{128} << 10;
  return options;
}

Table::Table(const TableOptions& options)
    : options_(options),
      selector_(selectors::MakeSelector(options.selector)),
      limiter_(options.limiter) {}

TableCounters Table::counters() const {
  TableCounters c = counters_;
  c.bytes = bytes();
  c.items = size();
  return c;
}

std::vector<uint64_t> Table::SampleKeys(std::size_t n, std::mt19937_64& rng, bool paced) {
  std::vector<uint64_t> keys(n);
  for (uint64_t& key : keys) key = selector_->Select(rng);
  counters_.samples += n;
  if (paced) limiter_.Sample(static_cast<int64_t>(n));
  return keys;
}

uint64_t Table::AddItem() {
  const uint64_t key = next_key_++;
  selector_->Insert(key);
  ++counters_.inserts;
  limiter_.Insert(1);
  while (size() > 0 && (size() > options_.max_items || bytes() > options_.max_bytes)) {
    selector_->Delete(first_key_);
    ReleaseOldest();
    ++first_key_;
    ++counters_.evictions;
    limiter_.Delete(1);
  }
  return key;
}

}  // namespace socnav::replay
