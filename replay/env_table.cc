#include "replay/env_table.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace socnav::replay {

EnvTable::EnvTable(const TableOptions& options, uint32_t beams, uint32_t frames,
                   std::pmr::memory_resource* upstream)
    : Table(options),
      pool_(ItemPoolOptions(), upstream),
      store_(beams, EpisodeStore::kDefaultMaxHeadless, &pool_),
      frames_(frames),
      items_(&pool_) {}

std::size_t EnvTable::Insert(const std::vector<common::StepRecord>& records, uint64_t origin) {
  std::size_t added = 0;
  for (const common::StepRecord& r : records) {
    const AppendResult result = store_.Append(r, origin);
    if (result.status == AppendStatus::kDuplicate) ++counters_.dropped_duplicates;
    if (result.status == AppendStatus::kRejected) ++counters_.rejected;
    if (result.status != AppendStatus::kStored || r.step == 0) continue;
    items_.push_back({result.episode, r.step});
    AddItem();
    ++added;
  }
  return added;
}

TransitionSample EnvTable::Get(uint64_t key) const {
  if (key < first_key() || key - first_key() >= items_.size()) {
    throw std::out_of_range("EnvTable: no live transition under key " + std::to_string(key));
  }
  const Ref& ref = items_[key - first_key()];
  const Episode& e = *ref.episode;
  const uint32_t k = ref.step;
  TransitionSample s;
  s.key = key;
  s.actor = e.key().actor;
  s.world = e.key().world;
  s.agent = e.key().agent;
  s.episode = e.key().episode;
  s.step = k;
  const uint32_t first = k > frames_ ? k - frames_ : 0;
  const uint32_t beams = store_.beams();
  s.frames.resize(k - first + 1);
  for (uint32_t i = first; i <= k; ++i) {
    const StoredStep& step = e.step(i);
    SampleFrame& f = s.frames[i - first];
    f.scan_mm.assign(step.scan_mm, step.scan_mm + beams);
    f.pose = step.pose;
  }
  const StoredStep& prev = e.step(k - 1);
  const StoredStep& next = e.step(k);
  s.obs_velocity = prev.velocity;
  s.obs_goal = prev.goal_local;
  s.next_velocity = next.velocity;
  s.next_goal = next.goal_local;
  s.action = next.action;
  s.reward = next.reward;
  s.terminal = next.terminal;
  s.truncated = next.truncated;
  s.policy_version = next.policy_version;
  return s;
}

void EnvTable::ReleaseOldest() {
  store_.ReleaseTransition(items_.front().episode);
  items_.pop_front();
}

}  // namespace socnav::replay
