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
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/participant.h"
#include "common/dds/wire_types.h"
#include "common/names.h"
#include "common/thread_annotations.h"
#include "idl/config.pb.h"
#include "replay/imagined_codec.h"
#include "replay/ingest_queue.h"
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

namespace replay_stats = common::replay_stats;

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
  void IngestLoop();
  void ImaginedLoop();
  void RequestLoop();
  void StatsLoop();
  // Validates `batch`, then queues it for this pass's commit (or holds it back for a gap).
  void HandleBatch(const wire::TransitionBatch& batch) SOCNAV_EXCLUDES(mu_);
  // Stores the queued batches with one log fsync (group commit), then acknowledges each actor's
  // new watermark once.
  void CommitQueued();
  void HandleImagined(const wire::ImaginedBatch& batch) SOCNAV_EXCLUDES(mu_);
  void PublishWatermark(uint32_t actor, uint64_t sequence) SOCNAV_EXCLUDES(mu_);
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
  void Reply(const ParkedRequest& request, const SampleResult& result, const std::string& error)
      SOCNAV_EXCLUDES(mu_);
  void PublishStats();

  ReplayService* service_;
  const common::dds::Participant& participant_;
  DdsReplayServerOptions options_;
  uint32_t beams_;
  StackShape shape_;  // of every imagined item
  std::unique_ptr<Endpoints> endpoints_;
  IngestQueue ingest_queue_;  // the ingest thread's
  std::mt19937_64 rng_;       // the request thread's
  // Requests the rate limiter holds back, oldest first (the request thread's): a request waits
  // here instead of blocking the requests of other clients behind it.
  std::deque<ParkedRequest> parked_;
  std::atomic<bool> stop_{false};
  mutable common::Mutex mu_;
  DdsReplayServerCounters counters_ SOCNAV_GUARDED_BY(mu_);
  common::Mutex rate_mu_;  // the previous stats snapshot, for per-second rates
  std::chrono::steady_clock::time_point last_time_ SOCNAV_GUARDED_BY(rate_mu_);
  uint64_t last_inserts_ SOCNAV_GUARDED_BY(rate_mu_) = 0;
  uint64_t last_model_inserts_ SOCNAV_GUARDED_BY(rate_mu_) = 0;
  uint64_t last_samples_ SOCNAV_GUARDED_BY(rate_mu_) = 0;
  std::thread ingest_;
  std::thread imagined_;
  std::thread requests_;
  std::thread stats_;
};

}  // namespace socnav::replay
