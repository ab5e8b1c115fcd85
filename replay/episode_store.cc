#include "replay/episode_store.h"

#include <algorithm>
#include <stdexcept>

namespace socnav::replay {

std::size_t EpisodeKeyHash::operator()(const EpisodeKey& k) const {
  uint64_t h = k.episode * 0x9E3779B97F4A7C15ull;
  h ^= (static_cast<uint64_t>(k.actor) << 32 | k.world) + 0x7F4A7C159E3779B9ull + (h << 6) +
       (h >> 2);
  h ^= static_cast<uint64_t>(k.agent) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
  return static_cast<std::size_t>(h);
}

EpisodeStore::EpisodeStore(uint32_t beams, std::size_t max_headless,
                           std::pmr::memory_resource* memory)
    : memory_(memory),
      max_headless_(max_headless),
      headless_(memory),
      beams_(beams),
      episodes_(memory),
      origins_(memory) {
  if (max_headless == 0) throw std::invalid_argument("EpisodeStore: max_headless must be >= 1");
}

EpisodeStore::~EpisodeStore() {
  for (auto& [key, episode] : episodes_) FreeScans(episode);
}

void EpisodeStore::FreeScans(Episode& episode) {
  for (StoredStep& step : episode.steps_) {
    memory_->deallocate(step.scan_mm, beams_ * sizeof(uint16_t), alignof(uint16_t));
  }
}

uint64_t EpisodeStore::Bytes(const Episode& e) const {
  return sizeof(Episode) + e.steps_.size() * (sizeof(StoredStep) + beams_ * sizeof(uint16_t));
}

void EpisodeStore::Reject(bool gap) {
  ++counters_.rejected;
  if (gap) ++counters_.gaps;
}

AppendResult EpisodeStore::Append(const common::StepRecord& r, uint64_t origin) {
  if (r.scan_mm.size() != beams_) {
    Reject(false);
    return {};
  }
  const EpisodeKey key{r.actor, r.world, r.agent, r.episode};
  auto it = episodes_.find(key);
  if (it == episodes_.end()) {
    if (r.step != 0) {
      Reject(true);
      return {};
    }
    it = episodes_.try_emplace(key, memory_).first;
    Episode& episode = it->second;
    episode.key_ = key;
    episode.origin_ = origin;
    counters_.bytes += Bytes(episode);
    episode.headless_since_ = ++headless_created_;
    headless_.emplace(episode.headless_since_, &episode);
    ++origins_[origin];
    ++counters_.episodes;
    if (headless_.size() > max_headless_) {
      ++counters_.headless_freed;
      Free(headless_.begin()->second);
    }
  }
  Episode& e = it->second;
  if (r.step < e.size()) {
    ++counters_.duplicates;
    return {AppendStatus::kDuplicate, nullptr};
  }
  if (e.cut_ || e.ended()) {
    Reject(false);
    return {};
  }
  if (r.step > e.size()) {
    e.cut_ = true;
    Reject(true);
    return {};
  }
  const uint64_t before = Bytes(e);
  StoredStep s;
  s.scan_mm =
      static_cast<uint16_t*>(memory_->allocate(beams_ * sizeof(uint16_t), alignof(uint16_t)));
  std::copy(r.scan_mm.begin(), r.scan_mm.end(), s.scan_mm);
  s.pose = r.pose;
  s.velocity = r.velocity;
  s.goal_local = r.goal_local;
  s.action = r.action;
  s.reward = r.reward;
  s.policy_version = r.policy_version;
  s.terminal = r.terminal;
  s.truncated = r.truncated;
  e.steps_.push_back(s);
  if (r.step >= 1) {
    ++e.live_transitions_;
    if (e.headless_since_ != 0) {
      headless_.erase(e.headless_since_);
      e.headless_since_ = 0;
    }
  }
  counters_.bytes += Bytes(e) - before;
  ++counters_.records;
  return {AppendStatus::kStored, &e};
}

void EpisodeStore::ReleaseTransition(Episode* episode) {
  if (--episode->live_transitions_ != 0) return;
  Free(episode);
}

void EpisodeStore::Free(Episode* episode) {
  if (episode->headless_since_ != 0) headless_.erase(episode->headless_since_);
  counters_.bytes -= Bytes(*episode);
  counters_.records -= episode->size();
  --counters_.episodes;
  const auto origin = origins_.find(episode->origin_);
  if (--origin->second == 0) origins_.erase(origin);
  FreeScans(*episode);
  const EpisodeKey key = episode->key_;
  episodes_.erase(key);
}

std::optional<uint64_t> EpisodeStore::MinLiveOrigin() const {
  if (origins_.empty()) return std::nullopt;
  return origins_.begin()->first;
}

const Episode* EpisodeStore::Find(const EpisodeKey& key) const {
  const auto it = episodes_.find(key);
  return it == episodes_.end() ? nullptr : &it->second;
}

}  // namespace socnav::replay
