#pragma once
// The replay's facade for the socnav-replay process (DDS-free): actors' step batches go to the
// segment log first, then to the "env" table; imagined transitions go to the "model" table (in
// memory only); clients sample either table. A batch is acknowledged through the per-actor
// watermark: the highest sequence durably stored, every batch at or below it is a duplicate.
// Sequences per actor start at 1 and increase.
//
// Thread-safe. Two mutexes, always taken in this order when both are: log_mu_ serializes
// InsertBatch(es) and Recover (the log, the watermark checks) and is held across the log writes
// and their one fsync; mu_ guards the tables, rate limiters, watermarks and counters and is held
// only while they are read or changed (rate-limited waits release it), so sampling goes on during
// an fsync.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "common/names.h"
#include "common/step_record.h"
#include "common/thread_annotations.h"
#include "idl/config.pb.h"
#include "replay/env_table.h"
#include "replay/log_codec.h"
#include "replay/model_table.h"
#include "replay/rate_limiter.h"
#include "replay/sample.h"
#include "replay/segment_log.h"
#include "replay/table.h"

namespace socnav::replay {

using common::kEnvTable;
using common::kModelTable;

struct InsertResult {
  WaitStatus wait = WaitStatus::kOk;  // kTimeout / kCancelled: nothing stored, send it again
  bool stored = false;                // written to the log and the table now
  bool duplicate = false;             // at or below the watermark: dropped
  std::size_t transitions = 0;        // items the batch added to "env"
  uint64_t watermark = 0;             // the actor's watermark after this call (0: none yet)
};

// One batch for ReplayService::InsertBatches; `records` must outlive the call.
struct BatchToInsert {
  uint32_t actor = 0;
  uint64_t sequence = 0;
  const std::vector<common::StepRecord>* records = nullptr;
};

using SampledItem = std::variant<TransitionSample, ImaginedItem>;

// The log on disk was written with a config this one does not match (laser.beams): its records
// cannot be stored, and recovery stops before anything is deleted.
class LogConfigMismatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Whether a sample counts toward the "env" rate limiter's samples per insert. The learner's
// samples are paced (they are the updates of mbpo.schedule); the model server's training data
// and rollout start states are not, so its appetite does not change the update-to-data ratio.
enum class Pacing { kPaced, kUnpaced };

struct SampleResult {
  WaitStatus wait = WaitStatus::kOk;  // kTimeout / kCancelled: no items
  std::vector<SampledItem> items;     // TransitionSample from "env", ImaginedItem from "model"
};

struct ServiceCounters {
  TableCounters env;
  TableCounters model;
  RateLimiterCounters env_limiter;
  RateLimiterCounters model_limiter;
  EpisodeStoreCounters episodes;
  SegmentLogCounters log;
  RecoveryReport recovery;
  uint64_t batches = 0;            // stored by InsertBatch since start
  uint64_t duplicate_batches = 0;  // dropped by InsertBatch since start
  Watermarks watermarks;
};

class ReplayService {
 public:
  // Tables and limits from cfg.replay() with the "env" samples per insert of cfg.mbpo().schedule
  // (common::EnvSamplesPerInsert), scans of cfg.laser().beams(), stacks of cfg.map().frames().
  // Throws std::invalid_argument on an unusable rate limiter setting.
  explicit ReplayService(const config::Config& cfg);
  ~ReplayService();

  // Opens (or creates) the segment log in `dir`, replays it into "env" and restores the
  // watermarks; call once, before InsertBatch. Throws SegmentLogError or CodecError naming the
  // file on data it cannot use, and LogConfigMismatch on records written under other laser
  // settings; a torn tail is cut and reported, not thrown. Nothing on disk changes when it throws
  // (no segment is deleted before all of them were read and their records stored).
  RecoveryReport Recover(const std::string& dir);

  // Stores one actor batch: waits (up to `timeout`) until the "env" rate limiter lets one insert
  // go ahead, appends the whole batch to the log (durable on return when fsync is on), then
  // inserts it into "env". A batch is atomic, so it may overshoot max_diff by its size - 1.
  InsertResult InsertBatch(uint32_t actor, uint64_t sequence,
                           const std::vector<common::StepRecord>& records,
                           std::chrono::nanoseconds timeout = std::chrono::nanoseconds::max());

  // InsertBatch for several batches with one log fsync (group commit): in order, each is checked
  // (a duplicate of the watermark or of an earlier batch of the group is dropped), waits for the
  // rate limiter (which counts transitions) and is appended; then the log is synced once and
  // every appended batch goes into "env" and moves its actor's watermark. When the rate limiter
  // holds a batch back behind appended ones, those are synced and stored first (a second fsync).
  // A wait that ends without kOk ends the group there: that batch and the later ones carry its
  // status and are not stored. One result per batch.
  std::vector<InsertResult> InsertBatches(
      const std::vector<BatchToInsert>& batches,
      std::chrono::nanoseconds timeout = std::chrono::nanoseconds::max());

  // Stores imagined items in "model" once its rate limiter lets one insert go ahead (waiting up
  // to `timeout`); the items go in whole.
  WaitStatus InsertImagined(std::vector<ImaginedItem> items,
                            std::chrono::nanoseconds timeout = std::chrono::nanoseconds::max());

  // Draws n items from `table` ("env" or "model", else std::invalid_argument) once its rate
  // limiter allows n samples, waiting up to `timeout`. Unpaced samples skip the ratio and do not
  // count in it: they need only min_size_to_sample live items, and are refused (kTimeout) at once
  // without them.
  SampleResult Sample(const std::string& table, std::size_t n, std::mt19937_64& rng,
                      std::chrono::nanoseconds timeout = std::chrono::nanoseconds::max(),
                      Pacing pacing = Pacing::kPaced);

  // Transitions inserted into "env" since start, recovered ones included.
  uint64_t EnvInserts() const;

  // The actor's watermark (0: nothing stored).
  uint64_t Watermark(uint32_t actor) const;

  // A consistent snapshot of every counter.
  ServiceCounters Counters() const;

  // Wakes every rate-limited wait with kCancelled, now and later (for shutdown).
  void Cancel();

 private:
  void ReplayRecord(const LogPosition& where, std::string_view payload)
      SOCNAV_REQUIRES(log_mu_, mu_);
  // Syncs the log, then puts the appended (not duplicate) batches [from, to) into "env" and
  // moves their actors' watermarks. Call with log_mu_ held and mu_ not.
  void CommitAppended(const std::vector<BatchToInsert>& batches,
                      const std::vector<LogPosition>& where, std::size_t from, std::size_t to,
                      std::vector<InsertResult>* results) SOCNAV_REQUIRES(log_mu_)
      SOCNAV_EXCLUDES(mu_);
  void DeleteEvictedSegments() SOCNAV_REQUIRES(log_mu_, mu_);

  config::ReplayConfig cfg_;
  common::Mutex log_mu_;
  mutable common::Mutex mu_;
  std::unique_ptr<SegmentLog> log_ SOCNAV_GUARDED_BY(log_mu_);
  std::string dir_ SOCNAV_GUARDED_BY(log_mu_);
  EnvTable env_ SOCNAV_GUARDED_BY(mu_);
  ModelTable model_ SOCNAV_GUARDED_BY(mu_);
  // Written under both mutexes, so read under either: the analysis checks mu_ (the log's segment
  // preamble reads it under log_mu_ alone).
  Watermarks watermarks_ SOCNAV_GUARDED_BY(mu_);
  SegmentLogCounters log_counters_ SOCNAV_GUARDED_BY(mu_);
  RecoveryReport recovery_ SOCNAV_GUARDED_BY(mu_);
  uint64_t batches_ SOCNAV_GUARDED_BY(mu_) = 0;
  uint64_t duplicate_batches_ SOCNAV_GUARDED_BY(mu_) = 0;
};

}  // namespace socnav::replay
