#pragma once
// The DDS side of socnav-replay around a ReplayService (DESIGN.md §3): TransitionBatch in
// (validated, put back in sequence order per actor, then logged and stored: the batches of one
// take share one fsync), per-actor Watermark out once they are durable, ImaginedBatch in (each item
// validated, then into "model"), SampleRequest in and SampleReply out in the requester's partition,
// Stats out about once a second. Four threads: ingest, imagined, requests, stats; Stop() (or the
// destructor) ends them.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/participant.h"
#include "common/dds/wire_types.h"
#include "idl/config.pb.h"
#include "replay/imagined_codec.h"
#include "replay/reorder_buffer.h"
#include "replay/replay_service.h"
#include "replay/sample.h"

namespace socnav::replay {

struct DdsReplayServerOptions {
  std::string process = "replay";  // Stats key; unique per process
  // Whether a step's or an imagined item's policy version may be stored; empty: any.
  std::function<bool(uint64_t)> known_policy_version;
  std::chrono::nanoseconds stats_period = std::chrono::seconds(1);
  // How long one SampleRequest may wait for the rate limiter before its reply says so.
  std::chrono::nanoseconds sample_timeout = std::chrono::seconds(1);
  // How long a new client's requests wait (parked) for its reply writer to match the client's
  // reader before they are served anyway.
  std::chrono::nanoseconds reply_match_timeout = std::chrono::seconds(2);
  uint64_t seed = 1;  // of the sampling generator
  // Batches held per actor while an older sequence is missing (see ReorderBuffer).
  std::size_t reorder_max_per_actor = 1024;
};

// What the DDS layer counted (the service counts the rest).
struct DdsReplayServerCounters {
  std::map<std::string, uint64_t> dropped;  // malformed batches per ValidateBatch reason kind
  uint64_t batches_received = 0;
  uint64_t watermarks_published = 0;
  uint64_t requests = 0;
  uint64_t request_errors = 0;  // replies that carried an error
  uint64_t items_sent = 0;      // transitions sent in replies
  uint64_t imagined_batches_received = 0;
  uint64_t imagined_stored = 0;                      // items put into "model"
  std::map<std::string, uint64_t> dropped_imagined;  // malformed items per reason kind
  uint64_t imagined_sent = 0;                        // imagined items sent in replies
  ReorderCounters reorder;                           // batches held back for a gap
};

// The stat names published under role "replay" (values from Stats::values).
namespace replay_stats {
inline constexpr char kInsertsPerS[] = "inserts_per_s";
inline constexpr char kModelInsertsPerS[] = "model_inserts_per_s";
inline constexpr char kSamplesPerS[] = "samples_per_s";
inline constexpr char kEnvItems[] = "env_items";
inline constexpr char kEnvBytes[] = "env_bytes";
inline constexpr char kModelItems[] = "model_items";
inline constexpr char kModelBytes[] = "model_bytes";
inline constexpr char kBatches[] = "batches";
inline constexpr char kDuplicates[] = "duplicate_batches";
inline constexpr char kDroppedPrefix[] = "dropped_";  // + reason kind; also "dropped_total"
inline constexpr char kImaginedBatches[] = "imagined_batches";
// Malformed imagined items, all kinds; "dropped_imagined_" + kind per reason kind.
inline constexpr char kDroppedImagined[] = "dropped_imagined";
inline constexpr char kReorderHeld[] = "reorder_held";          // batches waiting for a gap now
inline constexpr char kReorderOverflow[] = "reorder_overflow";  // held batches dropped (resent)
inline constexpr char kWatermarks[] = "watermarks";
inline constexpr char kRequests[] = "requests";
inline constexpr char kRequestErrors[] = "request_errors";
inline constexpr char kRecoveredRecords[] = "recovery_records";
inline constexpr char kRecoveredSegments[] = "recovery_segments";
inline constexpr char kTornTailBytes[] = "recovery_torn_tail_bytes";
inline constexpr char kCorruptRecords[] = "recovery_corrupt_records";
}  // namespace replay_stats

// A sampled transition as the reply's wire type; its scans borrow `sample`'s storage through
// `frames` (sized here), so both must stay unchanged while `out` is written.
void BorrowToWire(const TransitionSample& sample, std::vector<wire::ScanFrame>* frames,
                  wire::SampledTransition* out);

// Copies a received transition back into a TransitionSample (ready for RebuildStacks); the
// ids, which the wire does not carry, stay 0; the key comes along.
TransitionSample FromWire(const wire::SampledTransition& in);

class DdsReplayServer {
 public:
  // Serves `service` (already recovered) on `participant` for a config `cfg` (laser beams for
  // validation); both must outlive this. Creates every reader and writer, publishes the
  // recovered watermarks, and starts the threads; throws common::dds::DdsError.
  DdsReplayServer(const config::Config& cfg, ReplayService* service,
                  const common::dds::Participant& participant, DdsReplayServerOptions options = {});
  // Stops the threads (as Stop does).
  ~DdsReplayServer();
  DdsReplayServer(const DdsReplayServer&) = delete;
  DdsReplayServer& operator=(const DdsReplayServer&) = delete;

  // Cancels the service's rate-limited waits and joins the threads; idempotent.
  void Stop();

  // A snapshot of what the DDS layer counted.
  DdsReplayServerCounters counters() const;

  // The Stats sample values as published now (name, value), for logs.
  std::vector<std::pair<std::string, double>> StatValues();

 private:
  struct Endpoints;
  struct ReplyWriter;
  // A valid batch waiting for this pass's commit.
  struct QueuedBatch {
    uint32_t actor = 0;
    uint64_t sequence = 0;
    std::vector<StepRecord> records;
  };

  void IngestLoop();
  void ImaginedLoop();
  void RequestLoop();
  void StatsLoop();
  // Validates `batch`, then queues it for this pass's commit or holds it back for a gap.
  void HandleBatch(const wire::TransitionBatch& batch);
  // Queues the held batches of `actor` that are contiguous with its queued watermark now.
  void ReleaseHeld(uint32_t actor);
  // The watermark of `actor` once the batches queued in this pass are stored.
  uint64_t QueuedWatermark(uint32_t actor) const;
  // A queue slot for one more batch (its records' storage reused from earlier passes).
  QueuedBatch& QueueSlot(uint32_t actor, uint64_t sequence);
  // Stores the queued batches with one log fsync (group commit), then acknowledges each actor's
  // new watermark once.
  void CommitQueued();
  void HandleImagined(const wire::ImaginedBatch& batch);
  void PublishWatermark(uint32_t actor, uint64_t sequence);
  // A sample request copied out of its DDS sample, kept while the rate limiter holds it back.
  struct ParkedRequest {
    std::string client;
    std::string table;
    uint32_t batch_size = 0;
    uint64_t correlation_id = 0;
    Pacing pacing = Pacing::kPaced;
    std::chrono::steady_clock::time_point deadline;  // arrival + sample_timeout
  };
  // Serves `request` if its table can give the items now, or with the error reply of a refused
  // or timed-out request once its deadline has passed; false while it should wait (parked).
  bool TryServe(const ParkedRequest& request);
  // Retries the parked requests, oldest first, and drops those that were answered.
  void RetryParked();
  // The reply writer of `client`, made on first use (the least recently used one goes when
  // kMaxReplyWriters are kept); request thread only.
  ReplyWriter& ReplyWriterFor(const std::string& client);
  // Writes the reply to `request` with `result`'s items, or `error`.
  void Reply(const ParkedRequest& request, const SampleResult& result, const std::string& error);
  void PublishStats();

  ReplayService* service_;
  const common::dds::Participant& participant_;
  DdsReplayServerOptions options_;
  uint32_t beams_;
  StackShape shape_;  // of every imagined item
  std::unique_ptr<Endpoints> endpoints_;
  ReorderBuffer reorder_;  // the ingest thread's
  // The ingest thread's batches of this pass, [0, queued_) in use, and the highest contiguous
  // sequence queued per actor.
  std::vector<QueuedBatch> queue_;
  std::size_t queued_ = 0;
  std::map<uint32_t, uint64_t> queued_marks_;
  std::mt19937_64 rng_;  // the request thread's
  // Requests the rate limiter holds back, oldest first (the request thread's): a request waits
  // here instead of blocking the requests of other clients behind it.
  std::deque<ParkedRequest> parked_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mu_;
  DdsReplayServerCounters counters_;  // mu_
  std::mutex rate_mu_;                // the previous stats snapshot, for per-second rates
  std::chrono::steady_clock::time_point last_time_;
  uint64_t last_inserts_ = 0;
  uint64_t last_model_inserts_ = 0;
  uint64_t last_samples_ = 0;
  std::thread ingest_;
  std::thread imagined_;
  std::thread requests_;
  std::thread stats_;
};

}  // namespace socnav::replay
