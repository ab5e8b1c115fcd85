#pragma once
// socnav-modelserver's loop over DDS (DESIGN.md §1): env samples from socnav-replay, policy
// weights from the learner, imagined transitions back to the replay's "model" table, Stats
// about once a second.
//
// One thread trains and rolls out (the ensemble is not shared between threads): it keeps
// mbpo.rollout_batch-sized start-state requests in flight; each reply carries the replay's env
// insert count, and when ModelServerCore::Due says so it first gathers dataset_size env samples
// (plus a tenth as many more, at least 32, not trained on, for the quality report and the
// figure), trains, checkpoints, reports the new model's quality and draws Fig. 5 every
// figure_every trainings. Otherwise it rolls the reply's states out. A stop
// request is seen between optimizer steps: a training it interrupts is discarded (the previous
// model version stays in memory and its checkpoint on disk) and Run returns; so is a batch of
// rollouts it interrupts (checked before every imagined step).
// Rollouts wait for the learner's first PolicyWeights: an untrained random actor's imagined
// data would only teach the critics about a policy that never acts (weights are transient-local,
// so a learner that published once is heard at once).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/participant.h"
#include "common/dds/stats_publisher.h"
#include "common/thread_annotations.h"
#include "common/weights/policy_weights.h"
#include "idl/config.pb.h"
#include "modelserver/dataset.h"
#include "modelserver/model_server_core.h"
#include "replay/replay_client.h"

namespace socnav::modelserver {

struct DdsModelServerOptions {
  std::string run_dir;  // checkpoints under <run_dir>/<checkpoint_dir>, figures in figures/
  std::string process = "modelserver";  // Stats key; replay client ids derive from it
  bool resume = false;                  // restore the checkpoint when there is one
  uint64_t seed = 0;
  std::chrono::nanoseconds stats_period = std::chrono::seconds(1);
  std::chrono::nanoseconds reply_timeout = std::chrono::seconds(30);  // per gathered reply
};

// What Stats reports (stat names are the field names; docs/monitor.md explains them).
struct ModelServerCounters {
  uint64_t model_version = 0;
  uint64_t trainings = 0;  // by this process
  double holdout_loss = 0.0;
  double prediction_mse = 0.0;  // the last training's ModelQuality: map_mse
  double copy_mse = 0.0;        // and the rest of it, NaN values left out of Stats
  double moving_mse = 0.0;
  double prediction_iou = 0.0;
  double copy_iou = 0.0;
  double reward_mse = 0.0;
  uint64_t quality_samples = 0;
  uint64_t imagined_total = 0;
  uint64_t policy_version = 0;
  uint32_t rollout_length = 0;
  uint64_t env_inserts = 0;
};

class DdsModelServer {
 public:
  // Endpoints on `participant` (which must outlive this); with options.resume restores the
  // checkpoint if present (common::weights::BundleError when it does not fit). Starts the stats
  // thread.
  DdsModelServer(const config::Config& cfg, const common::dds::Participant& participant,
                 DdsModelServerOptions options);
  // Stops and joins the stats thread.
  ~DdsModelServer();
  DdsModelServer(const DdsModelServer&) = delete;
  DdsModelServer& operator=(const DdsModelServer&) = delete;

  // Trains and rolls out until `should_stop` returns true (checked at least every 100 ms while
  // idle, before every optimizer step while training and every imagined step while rolling out).
  void Run(const std::function<bool()>& should_stop);

  // A snapshot of the counters (thread-safe).
  ModelServerCounters counters() const;

 private:
  // Seconds since the last kept training in which rollouts could run; infinity while none can
  // (no model or no policy yet), so a training is never held back for them.
  double RolloutSeconds() const SOCNAV_EXCLUDES(mu_);
  void Train(uint64_t env_inserts, const std::function<bool()>& should_stop) SOCNAV_EXCLUDES(mu_);
  void Imagine(const replay::SampleBatch& batch, const std::function<bool()>& should_stop)
      SOCNAV_EXCLUDES(mu_);
  std::vector<std::pair<std::string, double>> StatValues() SOCNAV_EXCLUDES(mu_);
  void StatsLoop();

  config::Config cfg_;
  DdsModelServerOptions options_;
  torch::Device device_;
  DatasetBuilder builder_;
  ModelServerCore core_;
  replay::ReplayClient train_client_;
  replay::ReplayClient rollout_client_;

  mutable common::Mutex mu_;
  ModelServerCounters counters_ SOCNAV_GUARDED_BY(mu_);
  std::shared_ptr<common::nn::PolicyActor> policy_ SOCNAV_GUARDED_BY(mu_);
  uint64_t last_imagined_ SOCNAV_GUARDED_BY(mu_) = 0;
  std::chrono::steady_clock::time_point last_time_ SOCNAV_GUARDED_BY(mu_);
  bool waiting_logged_ SOCNAV_GUARDED_BY(mu_) = false;

  std::chrono::steady_clock::time_point training_ended_;  // the loop thread's own

  common::dds::StatsPublisher stats_;
  std::unique_ptr<common::weights::WeightsReceiver> weights_;
  std::atomic<bool> stop_stats_{false};
  std::thread stats_thread_;
};

}  // namespace socnav::modelserver
