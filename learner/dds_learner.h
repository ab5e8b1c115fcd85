#pragma once
// socnav-learner's loop over DDS (docs/ARCHITECTURE.md §1): the DDS-free Learner fed by a
// MixedSampler over two SampleStreams of socnav-replay ("env" and, with imagined items, "model"),
// its actor published as PolicyWeights (the initial policy first, then every
// learner.publish_every updates), Stats about once a second, also while the schedule holds the
// learner waiting for samples.

#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "common/dds/participant.h"
#include "common/dds/stats_publisher.h"
#include "common/weights/policy_weights.h"
#include "idl/config.pb.h"
#include "learner/learner.h"
#include "learner/mixed_sampler.h"
#include "replay/replay_client.h"

namespace socnav::learner {

struct DdsLearnerOptions {
  LearnerOptions learner;             // run directory, resume
  std::string client_id = "learner";  // replay client id (sample partition) and Stats key
};

// What a finished run reports.
struct DdsLearnerSummary {
  LearnerCounters learner;
  MixedSamplerCounters sampler;
};

class DdsLearner {
 public:
  // Trains `cfg`'s TD3 on `device`, talking on `participant` (must outlive this). Restores the
  // newest checkpoint with options.learner.resume; throws what Learner's constructor throws.
  DdsLearner(const config::Config& cfg, const common::dds::Participant& participant,
             torch::Device device, DdsLearnerOptions options);
  DdsLearner(const DdsLearner&) = delete;
  DdsLearner& operator=(const DdsLearner&) = delete;

  // Publishes the first weights, then trains until `stop` returns true or the Learner is done
  // (max_updates, max_env_steps); then a last checkpoint and evaluation (Learner::Finish).
  DdsLearnerSummary Run(const std::function<bool()>& stop);

  // Imagined items per batch (0: all real), for the start-up log line.
  uint32_t imagined_per_batch() const { return sampler_.model_request_size(); }

 private:
  // Publishes Stats when a second has passed since the last.
  void PublishStatsIfDue();

  const config::Config& cfg_;
  DdsLearnerOptions options_;
  common::weights::WeightsPublisher publisher_;
  Learner core_;
  replay::ReplayClient client_;
  MixedSampler sampler_;  // reads the streams below, which need its request sizes
  std::unique_ptr<replay::SampleStream> env_stream_, model_stream_;
  common::dds::StatsPublisher stats_;

  // Stats bookkeeping (the Run thread only).
  std::chrono::steady_clock::time_point last_stats_;
  uint64_t last_updates_ = 0, period_updates_ = 0;
  double period_wait_ms_ = 0.0, actor_loss_ = 0.0, actor_saturation_ = 0.0;
  Td3UpdateStats last_{};
};

}  // namespace socnav::learner
