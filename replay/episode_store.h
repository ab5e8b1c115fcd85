#pragma once
// Episodes of StepRecords, keyed by (actor, world, agent, episode), each scan stored once. An
// episode grows one record at a time in step order: a repeated step is a dropped duplicate, a
// skipped step is a gap that cuts the episode there (it takes no further records). Record k >= 1
// completes transition k; the store counts each episode's live transitions and frees the whole
// episode when its last one is released. Episodes that have no transition (only record 0, from a
// sender that stopped there or a broken one) are kept up to a bound and then freed oldest first,
// so they can neither grow memory nor pin their log segment for ever. Everything an episode holds
// (the episode, its steps, their scans) and the store's indexes come from one memory resource,
// the owning table's item pool.

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory_resource>
#include <optional>
#include <unordered_map>
#include <vector>

#include "common/step_record.h"

namespace socnav::replay {

struct EpisodeKey {
  uint32_t actor = 0;
  uint32_t world = 0;
  uint32_t agent = 0;
  uint64_t episode = 0;
  bool operator==(const EpisodeKey& o) const {
    return actor == o.actor && world == o.world && agent == o.agent && episode == o.episode;
  }
};

struct EpisodeKeyHash {
  std::size_t operator()(const EpisodeKey& k) const;
};

// One stored record: its fixed fields, and its scan of beams() readings in a block of the store's
// memory resource, which the store frees with the episode.
struct StoredStep {
  uint16_t* scan_mm = nullptr;
  std::array<float, 3> pose{};
  std::array<float, 2> velocity{};
  std::array<float, 2> goal_local{};
  std::array<float, 2> action{};
  float reward = 0.0f;
  uint64_t policy_version = 0;
  bool terminal = false;
  bool truncated = false;
};

class Episode {
 public:
  // An empty episode whose steps come from `memory`.
  explicit Episode(std::pmr::memory_resource* memory) : steps_(memory) {}

  const EpisodeKey& key() const { return key_; }
  // Records stored, steps 0 .. size() - 1.
  std::size_t size() const { return steps_.size(); }
  const StoredStep& step(std::size_t k) const { return steps_[k]; }
  // True when the newest record ended the episode (terminal or truncated).
  bool ended() const {
    return !steps_.empty() && (steps_.back().terminal || steps_.back().truncated);
  }

 private:
  friend class EpisodeStore;
  EpisodeKey key_;
  uint64_t origin_ = 0;  // caller's tag for where record 0 came from (the log segment)
  // In blocks of one size whatever the length: a growing vector would leave blocks of every size
  // it passed through in the pool.
  std::pmr::deque<StoredStep> steps_;
  uint64_t live_transitions_ = 0;
  uint64_t headless_since_ = 0;  // creation order while it has no transition yet; 0 after
  bool cut_ = false;
};

enum class AppendStatus {
  kStored,     // appended; a transition when step >= 1
  kDuplicate,  // this step is already stored: dropped
  kRejected,   // gap, record after the episode's end or after a cut, or wrong scan size
};

struct AppendResult {
  AppendStatus status = AppendStatus::kRejected;
  Episode* episode = nullptr;  // set when kStored
};

struct EpisodeStoreCounters {
  uint64_t records = 0;         // records held now
  uint64_t episodes = 0;        // episodes held now
  uint64_t bytes = 0;           // held now: scans + StoredSteps + Episode
  uint64_t duplicates = 0;      // records dropped as duplicates, ever
  uint64_t gaps = 0;            // records that skipped a step (each cut an episode, or found none)
  uint64_t rejected = 0;        // records refused, ever (gaps included)
  uint64_t headless_freed = 0;  // episodes freed with no transition, past max_headless, ever
};

class EpisodeStore {
 public:
  // Scans must hold exactly `beams` readings; at most `max_headless` (>= 1) episodes without a
  // transition are held, the oldest freed past it (a legitimate one is one in progress per
  // agent, whose next record comes a step later). Everything is allocated from `memory`, which
  // must outlive the store. Throws std::invalid_argument on 0.
  explicit EpisodeStore(uint32_t beams, std::size_t max_headless = kDefaultMaxHeadless,
                        std::pmr::memory_resource* memory = std::pmr::get_default_resource());
  ~EpisodeStore();
  EpisodeStore(const EpisodeStore&) = delete;
  EpisodeStore& operator=(const EpisodeStore&) = delete;

  static constexpr std::size_t kDefaultMaxHeadless = 4096;

  // Stores `record` after its predecessor; `origin` tags a new episode (see MinLiveOrigin).
  AppendResult Append(const common::StepRecord& record, uint64_t origin);

  // Releases one transition of `episode`; frees the episode when none is left.
  void ReleaseTransition(Episode* episode);

  // The smallest origin among held episodes, none when the store is empty.
  std::optional<uint64_t> MinLiveOrigin() const;

  // The episode under `key`, or nullptr.
  const Episode* Find(const EpisodeKey& key) const;

  const EpisodeStoreCounters& counters() const { return counters_; }
  uint32_t beams() const { return beams_; }

 private:
  uint64_t Bytes(const Episode& e) const;
  void Reject(bool gap);
  // Removes `episode` from the store (its records, origin tag and counters).
  void Free(Episode* episode);
  // Gives the scans of `episode` back to memory_.
  void FreeScans(Episode& episode);

  std::pmr::memory_resource* memory_;
  std::size_t max_headless_;
  uint64_t headless_created_ = 0;
  std::pmr::map<uint64_t, Episode*> headless_;  // headless_since_ -> episode, oldest first

  uint32_t beams_;
  std::pmr::unordered_map<EpisodeKey, Episode, EpisodeKeyHash> episodes_;
  std::pmr::map<uint64_t, uint64_t> origins_;  // origin -> held episodes tagged with it
  EpisodeStoreCounters counters_;
};

}  // namespace socnav::replay
