#include "actors/dds_actor.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <thread>
#include <utility>

#include "actors/torch_policy.h"
#include "common/dds/dds_error.h"
#include "common/dds/qos.h"
#include "common/names.h"
#include "common/nn/policy_net.h"

namespace socnav::actors {
namespace {

namespace dds = common::dds;

// The stream id of the untrained policy's initialization seed.
constexpr uint32_t kPolicyInitStream = 0xfffffffeu;
// How long a Step held back by actor.max_unacked_batches waits before it looks again.
constexpr std::chrono::milliseconds kHoldPause{2};

}  // namespace

class DdsActor::Sink : public ActorSink {
 public:
  explicit Sink(DdsActor* owner) : owner_(owner) {}
  void OnBatch(std::vector<common::StepRecord> records) override {
    owner_->Enqueue(std::move(records));
  }
  void OnEpisode(const EpisodeReport& report) override { owner_->PublishEpisode(report); }

 private:
  DdsActor* owner_;
};

DdsActor::DdsActor(const config::Config& cfg, const DdsActorOptions& options,
                   const dds::Domain& domain)
    : cfg_(cfg),
      options_(options),
      process_("actor-" + std::to_string(options.actor.actor_id)),
      participant_(domain),
      transitions_topic_(participant_),
      watermark_topic_(participant_),
      episode_topic_(participant_),
      transitions_(participant_, transitions_topic_, dds::qos::Transitions(),
                   dds::Sending::kBatched),
      watermarks_(participant_, watermark_topic_, dds::qos::Watermarks()),
      episodes_(participant_, episode_topic_, dds::qos::EpisodeResults()),
      stats_(participant_, process_, "actor"),
      sink_(std::make_unique<Sink>(this)),
      resend_(std::chrono::duration_cast<std::chrono::nanoseconds>(
          std::chrono::duration<double>(cfg.actor().resend_timeout_s()))),
      last_stats_(std::chrono::steady_clock::now()) {
  const torch::Device device(cfg.compute().device());
  torch::manual_seed(DeriveSeed(cfg.run().seed(), options.actor.actor_id, kPolicyInitStream));
  auto net = std::make_shared<common::nn::PolicyActor>(cfg);
  net->to(device);
  loop_ = std::make_unique<ActorLoop>(cfg, options.actor,
                                      std::make_shared<TorchPolicy>(net, 0, device), sink_.get());
  weights_ = std::make_unique<common::weights::WeightsReceiver>(
      cfg, participant_, process_, [this, device](common::weights::ReceivedPolicy policy) {
        loop_->SwapPolicy(std::make_shared<TorchPolicy>(policy.actor, policy.version, device));
        spdlog::info("{}: running policy version {}", process_, policy.version);
      });
}

DdsActor::~DdsActor() = default;

void DdsActor::Step() {
  // Back-pressure: with actor.max_unacked_batches unacknowledged the actor waits for the replay
  // (a full log, a rate limiter holding inserts for the learner under STRICT) instead of stepping.
  if (resend_.size() < cfg_.actor().max_unacked_batches()) {
    loop_->Step();
  } else {
    ++held_steps_;
    std::this_thread::sleep_for(kHoldPause);
  }
  PollWatermarks();
  DetectNewReaders();
  if (resend_.ResendIfOverdue(std::chrono::steady_clock::now())) {
    spdlog::warn("{}: no acknowledgement for {} batches from sequence {}; sending them again",
                 process_, resend_.size(), resend_.front().sequence);
  }
  SendUnsent();
  if (std::chrono::steady_clock::now() - last_stats_ >= options_.stats_period) PublishStats();
}

void DdsActor::Flush() {
  loop_->Flush();
  PollWatermarks();
  DetectNewReaders();
  SendUnsent();
}

void DdsActor::Run(const std::atomic<bool>& stop, uint64_t max_steps,
                   std::chrono::nanoseconds duration) {
  const auto start = std::chrono::steady_clock::now();
  while (!stop.load()) {
    // Loop steps, not Step calls: a call held back by max_unacked_batches does not count.
    if (max_steps > 0 && loop_->counters().loop_steps >= max_steps) break;
    if (duration.count() > 0 && std::chrono::steady_clock::now() - start >= duration) break;
    Step();
  }
  Flush();
  const auto deadline = std::chrono::steady_clock::now() + options_.final_ack_wait;
  while (!resend_.empty() && transitions_.MatchedReaders() > 0 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    PollWatermarks();
    DetectNewReaders();
    SendUnsent();
  }
  PublishStats();
  if (!resend_.empty()) {
    spdlog::warn("{}: stopping with {} batches not acknowledged by a replay", process_,
                 resend_.size());
  }
}

void DdsActor::Enqueue(std::vector<common::StepRecord> records) {
  resend_.Add(std::move(records));
  unacked_ = resend_.size();
}

void DdsActor::PublishEpisode(const EpisodeReport& report) {
  const sim::EpisodeMetrics& m = report.metrics;
  wire::EpisodeResult sample{};
  sample.actor = report.actor;
  sample.world = report.world;
  sample.agent = report.agent;
  sample.episode = report.episode;
  sample.scenario = const_cast<char*>(m.scenario.c_str());
  sample.success = m.success;
  sample.collision = m.collision;
  sample.timeout = m.timeout;
  sample.time_s = m.time_s;
  sample.ego_score = m.ego_score;
  sample.social_score = m.social_score;
  sample.path_length_m = m.path_length_m;
  sample.min_separation_m = m.min_separation_m;
  sample.jerk = m.jerk;
  sample.episode_return = report.episode_return;
  sample.policy_version = report.policy_version;
  episodes_.Write(sample);
  ++episode_results_;
}

void DdsActor::PollWatermarks() {
  const uint32_t actor = options_.actor.actor_id;
  while (watermarks_.Take(watermark_samples_) > 0) {
    for (std::size_t i = 0; i < watermark_samples_.size(); ++i) {
      if (!watermark_samples_.valid(i) || watermark_samples_[i].actor != actor) continue;
      const uint64_t mark = watermark_samples_[i].sequence_number;
      const std::size_t buffered = resend_.size();
      switch (resend_.Acknowledge(mark, std::chrono::steady_clock::now())) {
        case WatermarkOutcome::kApplied:
          break;
        case WatermarkOutcome::kRenumbered:
          spdlog::info("{}: replay watermark {} is ahead of this run; renumbering {} batches",
                       process_, mark, buffered);
          break;
        case WatermarkOutcome::kRefused:
          spdlog::warn("{}: refused watermark {}: above every batch this actor wrote", process_,
                       mark);
          break;
      }
    }
  }
  watermark_ = resend_.watermark();
  unacked_ = resend_.size();
  refused_watermarks_ = resend_.counters().refused_watermarks;
}

void DdsActor::DetectNewReaders() {
  dds_publication_matched_status_t status;
  dds::Check(dds_get_publication_matched_status(transitions_.handle(), &status),
             "dds_get_publication_matched_status");
  if (status.total_count == seen_matches_) return;
  seen_matches_ = status.total_count;
  // A (re)appearing replay never saw what was written before it matched: everything above the
  // watermark goes again, oldest first.
  if (!resend_.empty()) {
    spdlog::info("{}: transitions reader matched; resending {} batches from sequence {}", process_,
                 resend_.size(), resend_.front().sequence);
  }
  resend_.OnReaderMatched();
}

void DdsActor::SendUnsent() {
  const uint32_t actor = options_.actor.actor_id;
  resend_.WriteUnsent(std::chrono::steady_clock::now(), [&](const PendingBatch& p) {
    try {
      transitions_.Write(encoder_.Encode(actor, p.sequence, p.records));
    } catch (const dds::DdsError& e) {
      if (e.code() != DDS_RETCODE_TIMEOUT) throw;
      spdlog::warn("{}: transitions write blocked (replay behind); batch {} retried next step",
                   process_, p.sequence);
      return false;
    }
    return true;
  });
  const ResendCounters& c = resend_.counters();
  sent_ = c.sent;
  resent_ = c.resent;
  resend_timeouts_ = c.timeouts;
  transitions_.Flush();
}

void DdsActor::PublishStats() {
  const auto now = std::chrono::steady_clock::now();
  const DdsActorCounters c = counters();
  const double elapsed = std::chrono::duration<double>(now - last_stats_).count();
  if (elapsed > 0) steps_per_s_ = (c.loop.env_steps - last_stats_env_steps_) / elapsed;
  last_stats_ = now;
  last_stats_env_steps_ = c.loop.env_steps;

  namespace names = common::actor_stats;
  stats_.Publish({
      {names::kEnvSteps, static_cast<double>(c.loop.env_steps)},
      {names::kStepsPerS, steps_per_s_.load()},
      {names::kEpisodes, static_cast<double>(c.loop.episodes)},
      {names::kPolicyVersion, static_cast<double>(c.loop.policy_version)},
      {names::kUnackedBatches, static_cast<double>(c.unacked_batches)},
      {names::kHeldSteps, static_cast<double>(c.held_steps)},
      {names::kResentBatches, static_cast<double>(c.resent_batches)},
      {names::kResendTimeouts, static_cast<double>(c.resend_timeouts)},
      {names::kRefusedWatermarks, static_cast<double>(c.refused_watermarks)},
      {names::kAgentSteps, static_cast<double>(c.loop.agent_steps)},
      {names::kSentBatches, static_cast<double>(c.sent_batches)},
      {names::kAcknowledgedSequence, static_cast<double>(c.watermark)},
      {names::kWeightsRejected, static_cast<double>(c.weights_rejected)},
  });
}

DdsActorCounters DdsActor::counters() const {
  DdsActorCounters c;
  c.loop = loop_->counters();
  c.steps_per_s = steps_per_s_.load();
  c.sent_batches = sent_.load();
  c.resent_batches = resent_.load();
  c.resend_timeouts = resend_timeouts_.load();
  c.refused_watermarks = refused_watermarks_.load();
  c.unacked_batches = unacked_.load();
  c.held_steps = held_steps_.load();
  c.watermark = watermark_.load();
  const common::weights::WeightsReceiverCounters w = weights_->counters();
  c.weights_accepted = w.accepted;
  c.weights_rejected = w.rejected;
  c.episode_results = episode_results_.load();
  return c;
}

}  // namespace socnav::actors
