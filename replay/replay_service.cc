#include "replay/replay_service.h"

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/schedule.h"

namespace socnav::replay {
namespace {

TableOptions EnvOptions(const config::Config& cfg) {
  const config::ReplayConfig& r = cfg.replay();
  TableOptions o;
  o.name = kEnvTable;
  o.max_items = r.env_max_items();
  o.max_bytes = r.env_max_bytes();
  const auto min_size = static_cast<int64_t>(r.min_size_to_sample());
  const double spi = common::EnvSamplesPerInsert(cfg);
  o.limiter = spi > 0.0 ? RateLimiterOptions::SampleToInsertRatio(spi, min_size,
                                                                  common::EnvErrorBuffer(cfg))
                        : RateLimiterOptions::MinSize(min_size);
  return o;
}

TableOptions ModelOptions(const config::ReplayConfig& r) {
  TableOptions o;
  o.name = kModelTable;
  o.max_items = r.model_max_items();
  o.max_bytes = r.model_max_bytes();
  o.selector = r.model_sampler() == config::ReplayConfig::FIFO ? selectors::SelectorKind::kFifo
                                                               : selectors::SelectorKind::kUniform;
  o.limiter = RateLimiterOptions::MinSize(static_cast<int64_t>(r.model_min_size_to_sample()));
  return o;
}

// Records with step >= 1: each completes one transition ("env" item).
int64_t CountTransitions(const std::vector<common::StepRecord>& records) {
  int64_t n = 0;
  for (const common::StepRecord& r : records) n += r.step >= 1 ? 1 : 0;
  return n;
}

}  // namespace

ReplayService::ReplayService(const config::Config& cfg)
    : cfg_(cfg.replay()),
      env_(EnvOptions(cfg), cfg.laser().beams(), cfg.map().frames()),
      model_(ModelOptions(cfg.replay())) {}

ReplayService::~ReplayService() = default;

RecoveryReport ReplayService::Recover(const std::string& dir) {
  common::MutexLock log_lock(log_mu_);
  common::MutexLock lock(mu_);
  if (log_) throw std::logic_error("ReplayService::Recover: the log is already open");
  SegmentLogOptions options;
  options.directory = dir;
  options.segment_bytes = cfg_.segment_bytes();
  options.fsync = cfg_.fsync();
  // Runs inside log_->Append, under log_mu_, which every writer of watermarks_ holds; the
  // analysis checks watermarks_ against mu_ alone, which this read does not need.
  options.segment_preamble = [this]() SOCNAV_NO_THREAD_SAFETY_ANALYSIS {
    return EncodeWatermarks(watermarks_);
  };
  RecoveryReport report;
  dir_ = dir;
  log_ = SegmentLog::Open(
      options,
      // Runs inside SegmentLog::Open, under both locks this function holds.
      [this](const LogPosition& where, std::string_view p)
          SOCNAV_REQUIRES(log_mu_, mu_) { ReplayRecord(where, p); },
      &report);
  env_.limiter().Restore(static_cast<int64_t>(env_.size()));
  recovery_ = report;
  DeleteEvictedSegments();
  log_counters_ = log_->counters();
  return report;
}

void ReplayService::ReplayRecord(const LogPosition& where, std::string_view payload) {
  try {
    if (PeekPayloadKind(payload) == PayloadKind::kWatermarks) {
      for (const auto& [actor, sequence] : DecodeWatermarks(payload)) {
        uint64_t& mark = watermarks_[actor];
        mark = std::max(mark, sequence);
      }
      return;
    }
    const StepBatch batch = DecodeStepBatch(payload);
    const uint32_t beams = env_.store().beams();
    for (const common::StepRecord& r : batch.records) {
      if (r.scan_mm.size() == beams) continue;
      throw LogConfigMismatch(
          SegmentLog::SegmentPath(dir_, where.segment) + " offset " + std::to_string(where.offset) +
          ": batch " + std::to_string(batch.sequence) + " of actor " + std::to_string(batch.actor) +
          " has scans of " + std::to_string(r.scan_mm.size()) +
          " beams, the config's laser.beams is " + std::to_string(beams) +
          ": the log was written with other laser settings. Start the replay with the config "
          "it was written with, or on a new run directory; nothing in the log was changed");
    }
    uint64_t& mark = watermarks_[batch.actor];
    if (batch.sequence <= mark) return;
    env_.Insert(batch.records, where.segment);
    mark = batch.sequence;
  } catch (const CodecError& e) {
    throw CodecError(SegmentLog::SegmentPath(dir_, where.segment) + " offset " +
                     std::to_string(where.offset) + ": " + e.what());
  }
}

InsertResult ReplayService::InsertBatch(uint32_t actor, uint64_t sequence,
                                        const std::vector<common::StepRecord>& records,
                                        std::chrono::nanoseconds timeout) {
  return InsertBatches({BatchToInsert{actor, sequence, &records}}, timeout).front();
}

std::vector<InsertResult> ReplayService::InsertBatches(const std::vector<BatchToInsert>& batches,
                                                       std::chrono::nanoseconds timeout) {
  common::MutexLock log_lock(log_mu_);
  if (!log_) throw std::logic_error("ReplayService::InsertBatch: call Recover(dir) first");
  for (const BatchToInsert& b : batches) {
    if (b.sequence == 0) {
      throw std::invalid_argument("ReplayService::InsertBatch: actor " + std::to_string(b.actor) +
                                  " sent sequence 0; sequences start at 1");
    }
  }
  std::vector<InsertResult> results(batches.size());
  std::vector<LogPosition> where(batches.size());
  Watermarks marks;           // the watermarks with this group's appended batches
  int64_t pending = 0;        // transitions appended to the log and not yet in "env"
  std::size_t committed = 0;  // batches [0, committed) are in "env" (or duplicates)
  std::size_t handled = 0;    // batches [0, handled) are appended or duplicates
  for (; handled < batches.size(); ++handled) {
    const BatchToInsert& b = batches[handled];
    InsertResult& result = results[handled];
    const int64_t transitions = CountTransitions(*b.records);
    {
      common::MutexLock lock(mu_);
      auto mark = marks.find(b.actor);
      if (mark == marks.end()) {
        const auto stored = watermarks_.find(b.actor);
        mark = marks.emplace(b.actor, stored == watermarks_.end() ? 0 : stored->second).first;
      }
      result.watermark = mark->second;
      if (b.sequence <= result.watermark) {
        ++duplicate_batches_;
        result.duplicate = true;
        continue;
      }
      if (transitions > 0) {
        // The rate limiter counts transitions. A batch goes in whole once its first transition
        // may (so it may overshoot max_diff by its size - 1); when the transitions appended
        // before it already use up the allowance, those are committed first, so that the
        // samples they make possible can free the room this batch waits for.
        if (pending > 0 && !env_.limiter().CanInsert(pending + 1)) {
          lock.Unlock();
          CommitAppended(batches, where, committed, handled, &results);
          committed = handled;
          pending = 0;
          lock.Lock();
        }
        result.wait = env_.limiter().AwaitCanInsert(lock.native(), pending + 1, timeout);
        if (result.wait != WaitStatus::kOk) break;
        pending += transitions;
      }
      mark->second = b.sequence;
    }
    where[handled] = log_->AppendUnsynced(EncodeStepBatch(b.actor, b.sequence, *b.records));
  }
  for (std::size_t i = handled + 1; i < batches.size(); ++i) {
    results[i].wait = results[handled].wait;
  }
  CommitAppended(batches, where, committed, handled, &results);
  return results;
}

void ReplayService::CommitAppended(const std::vector<BatchToInsert>& batches,
                                   const std::vector<LogPosition>& where, std::size_t from,
                                   std::size_t to, std::vector<InsertResult>* results) {
  log_->Sync();
  common::MutexLock lock(mu_);
  for (std::size_t i = from; i < to; ++i) {
    InsertResult& result = (*results)[i];
    if (result.duplicate) continue;
    const BatchToInsert& b = batches[i];
    result.transitions = env_.Insert(*b.records, where[i].segment);
    watermarks_[b.actor] = b.sequence;
    result.watermark = b.sequence;
    result.stored = true;
    ++batches_;
  }
  DeleteEvictedSegments();
  log_counters_ = log_->counters();
}

WaitStatus ReplayService::InsertImagined(std::vector<ImaginedItem> items,
                                         std::chrono::nanoseconds timeout) {
  common::MutexLock lock(mu_);
  if (items.empty()) return WaitStatus::kOk;
  const WaitStatus wait = model_.limiter().AwaitCanInsert(lock.native(), 1, timeout);
  if (wait != WaitStatus::kOk) return wait;
  for (const ImaginedItem& item : items) model_.Insert(item);
  return WaitStatus::kOk;
}

SampleResult ReplayService::Sample(const std::string& table, std::size_t n, std::mt19937_64& rng,
                                   std::chrono::nanoseconds timeout, Pacing pacing) {
  const bool env = table == kEnvTable;
  if (!env && table != kModelTable) {
    throw std::invalid_argument("ReplayService::Sample: no table '" + table +
                                "'; the tables are 'env' and 'model'");
  }
  Table& t = env ? static_cast<Table&>(env_) : static_cast<Table&>(model_);
  SampleResult result;
  if (n == 0) return result;
  common::MutexLock lock(mu_);
  const bool paced = pacing == Pacing::kPaced;
  if (paced) {
    result.wait = t.limiter().AwaitCanSample(lock.native(), static_cast<int64_t>(n), timeout);
  } else if (static_cast<int64_t>(t.size()) < t.limiter().options().min_size_to_sample) {
    result.wait = WaitStatus::kTimeout;
  }
  if (result.wait != WaitStatus::kOk) return result;
  result.items.reserve(n);
  for (const uint64_t key : t.SampleKeys(n, rng, paced)) {
    if (env) {
      result.items.emplace_back(env_.Get(key));
    } else {
      result.items.emplace_back(model_.Get(key));
    }
  }
  return result;
}

uint64_t ReplayService::EnvInserts() const {
  common::MutexLock lock(mu_);
  return env_.counters().inserts;
}

uint64_t ReplayService::Watermark(uint32_t actor) const {
  common::MutexLock lock(mu_);
  const auto it = watermarks_.find(actor);
  return it == watermarks_.end() ? 0 : it->second;
}

ServiceCounters ReplayService::Counters() const {
  common::MutexLock lock(mu_);
  ServiceCounters c;
  c.env = env_.counters();
  c.model = model_.counters();
  c.env_limiter = env_.limiter().counters();
  c.model_limiter = model_.limiter().counters();
  c.episodes = env_.store().counters();
  c.log = log_counters_;
  c.recovery = recovery_;
  c.batches = batches_;
  c.duplicate_batches = duplicate_batches_;
  c.watermarks = watermarks_;
  return c;
}

void ReplayService::Cancel() {
  common::MutexLock lock(mu_);
  env_.limiter().Cancel();
  model_.limiter().Cancel();
}

void ReplayService::DeleteEvictedSegments() {
  const std::optional<uint64_t> oldest = env_.store().MinLiveOrigin();
  log_->DeleteSegmentsBefore(oldest ? *oldest : log_->active_segment());
}

}  // namespace socnav::replay
