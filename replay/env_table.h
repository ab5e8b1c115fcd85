#pragma once
// The "env" table: real transitions over an EpisodeStore. Records go in per episode in step
// order; each stored record k >= 1 adds transition k as an item. Evicting a transition releases
// it from its episode, and the episode's storage goes with its last transition. The store and the
// item index allocate from the table's own pool (ItemPoolOptions).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory_resource>
#include <vector>

#include "common/step_record.h"
#include "replay/episode_store.h"
#include "replay/sample.h"
#include "replay/table.h"

namespace socnav::replay {

class EnvTable : public Table {
 public:
  // Scans of `beams` readings; samples carry the frames for `frames`-frame stacks. The item pool
  // takes its chunks from `upstream`.
  EnvTable(const TableOptions& options, uint32_t beams, uint32_t frames,
           std::pmr::memory_resource* upstream = std::pmr::new_delete_resource());

  // Stores `records` in order (`origin` tags episodes they start); returns the transitions added.
  std::size_t Insert(const std::vector<common::StepRecord>& records, uint64_t origin);

  // The transition under a live key; throws std::out_of_range for any other key.
  TransitionSample Get(uint64_t key) const;

  uint64_t bytes() const override { return store_.counters().bytes; }
  const EpisodeStore& store() const { return store_; }

 private:
  struct Ref {
    Episode* episode;
    uint32_t step;
  };

  void ReleaseOldest() override;

  std::pmr::unsynchronized_pool_resource pool_;  // first: it outlives what it holds
  EpisodeStore store_;
  uint32_t frames_;
  std::pmr::deque<Ref> items_;  // items_[key - first_key()]
};

}  // namespace socnav::replay
