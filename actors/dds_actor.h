#pragma once
// The actor's DDS adapter around ActorLoop: TransitionBatch with per-actor sequence numbers and a
// ResendBuffer of everything above the replay's Watermark (sent again whenever a transitions
// reader (re)appears or actor.resend_timeout_s passes without an acknowledgement), EpisodeResult
// per episode, Stats about once a second, and PolicyWeights
// taken by a common::weights::WeightsReceiver (verified and restored off this thread), then
// hot-swapped between steps.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "actors/actor_loop.h"
#include "actors/resend_buffer.h"
#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/dds/stats_publisher.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "common/weights/policy_weights.h"
#include "idl/config.pb.h"

namespace socnav::actors {

struct DdsActorOptions {
  ActorOptions actor;
  std::chrono::nanoseconds stats_period = std::chrono::seconds(1);
  std::chrono::nanoseconds final_ack_wait = std::chrono::seconds(2);  // Run's wait at the end
};

struct DdsActorCounters {
  ActorCounters loop;
  double steps_per_s = 0.0;         // env steps per second over the last stats period
  uint64_t sent_batches = 0;        // distinct batches written at least once
  uint64_t resent_batches = 0;      // writes of a batch written before
  uint64_t resend_timeouts = 0;     // resends of everything after actor.resend_timeout_s
  uint64_t refused_watermarks = 0;  // above every batch written (ResendBuffer)
  uint64_t unacked_batches = 0;     // buffered above the watermark
  uint64_t held_steps = 0;          // Step calls that waited (actor.max_unacked_batches reached)
  uint64_t watermark = 0;           // the replay's newest acknowledgement for this actor
  uint64_t weights_accepted = 0;
  uint64_t weights_rejected = 0;  // bad checksum, architecture or bundle; the old policy kept
  uint64_t episode_results = 0;
};

class DdsActor {
 public:
  // Joins `domain` (which must outlive this) with a participant of its own, creates the endpoints
  // and an untrained policy (version 0, seeded from run.seed and the actor id) on
  // cfg.compute().device(), builds the ActorLoop and starts the weights receiver; throws
  // common::dds::DdsError or std::invalid_argument.
  DdsActor(const config::Config& cfg, const DdsActorOptions& options,
           const common::dds::Domain& domain);
  // Stops the weights receiver (joining its thread) before the loop goes.
  ~DdsActor();
  DdsActor(const DdsActor&) = delete;
  DdsActor& operator=(const DdsActor&) = delete;

  // One loop step (or, with actor.max_unacked_batches unacknowledged, a short wait), then:
  // watermarks applied, a resend after a new match or a timeout, unsent batches written in sequence
  // order (packed into datagrams, sent at once by one flush), Stats when a period has passed.
  void Step();

  // Steps until `stop` is set, `max_steps` loop steps (0: no limit; held steps do not count) or
  // `duration` (0: no limit), then flushes and waits up to final_ack_wait for the replay to
  // acknowledge what was sent.
  void Run(const std::atomic<bool>& stop, uint64_t max_steps, std::chrono::nanoseconds duration);

  // Emits the loop's pending records and writes every unsent batch.
  void Flush();

  // A snapshot of the counters (thread-safe).
  DdsActorCounters counters() const;

 private:
  class Sink;
  void Enqueue(std::vector<common::StepRecord> records);
  void PublishEpisode(const EpisodeReport& report);
  void PollWatermarks();
  void DetectNewReaders();
  void SendUnsent();
  void PublishStats();

  config::Config cfg_;
  DdsActorOptions options_;
  std::string process_;

  common::dds::Participant participant_;
  common::dds::Topic<wire::TransitionBatch> transitions_topic_;
  common::dds::Topic<wire::Watermark> watermark_topic_;
  common::dds::Topic<wire::EpisodeResult> episode_topic_;
  common::dds::Writer<wire::TransitionBatch> transitions_;
  common::dds::Reader<wire::Watermark> watermarks_;
  common::dds::Writer<wire::EpisodeResult> episodes_;
  common::dds::StatsPublisher stats_;
  common::dds::BatchEncoder encoder_;
  common::dds::Samples<wire::Watermark> watermark_samples_{16};

  std::unique_ptr<Sink> sink_;
  std::unique_ptr<ActorLoop> loop_;
  std::unique_ptr<common::weights::WeightsReceiver>
      weights_;  // after loop_: its callback swaps into it

  // Stepping thread only.
  ResendBuffer resend_;
  uint32_t seen_matches_ = 0;  // publication-matched total count already handled
  std::chrono::steady_clock::time_point last_stats_;
  uint64_t last_stats_env_steps_ = 0;

  std::atomic<double> steps_per_s_{0.0};
  std::atomic<uint64_t> sent_{0}, resent_{0}, unacked_{0}, watermark_{0}, held_steps_{0};
  std::atomic<uint64_t> resend_timeouts_{0}, refused_watermarks_{0};
  std::atomic<uint64_t> episode_results_{0};
};

}  // namespace socnav::actors
