#include "modelserver/dds_model_server.h"

#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "common/dds/dds_error.h"
#include "common/dds/qos.h"
#include "common/dds/stats_publisher.h"
#include "common/dds/topic.h"
#include "common/dds/wire_types.h"
#include "common/dds/writer.h"
#include "common/names.h"
#include "common/nn/compute.h"
#include "modelserver/actor_policy.h"
#include "modelserver/checkpoint.h"
#include "modelserver/model_figure.h"

namespace socnav::modelserver {
namespace {

namespace dds = common::dds;
using std::chrono::milliseconds;

using common::kEnvTable;
// Env samples per gathering request (a reply of 256 is about 2 MB at the default laser).
constexpr uint32_t kGatherChunk = 256;
// Extra env samples per training, never trained on, for the quality report and the figure: a
// tenth of dataset_size, at least this many.
constexpr uint32_t kMinFreshSamples = 32;
// Held-out samples in each figure.
constexpr int64_t kFigureSamples = 4;
// The quality report's Stats beyond prediction_mse (read by deploy/summarize_run.sh; see
// docs/monitor.md), published once a training has reported.
constexpr char kCopyMse[] = "copy_mse";
constexpr char kMovingMse[] = "moving_mse";
constexpr char kPredictionIou[] = "prediction_iou";
constexpr char kCopyIou[] = "copy_iou";
constexpr char kRewardMse[] = "reward_mse";
constexpr char kQualitySamples[] = "quality_samples";
// Start-state requests kept in flight.
constexpr uint32_t kStartDepth = 2;
constexpr milliseconds kPoll{100};
// Pause after a reply that cannot be used (replay below min size, no model or policy yet).
constexpr milliseconds kBackoff{200};

// The model server's env samples are not policy updates: they stay out of the update-to-data
// ratio that the replay's rate limiter holds under mbpo.schedule STRICT.
replay::ReplayClientOptions UnpacedClient(bool inserts_imagined) {
  replay::ReplayClientOptions options;
  options.unpaced = true;
  options.inserts_imagined = inserts_imagined;
  return options;
}

}  // namespace

DdsModelServer::DdsModelServer(const config::Config& cfg, const dds::Participant& participant,
                               DdsModelServerOptions options)
    : cfg_(cfg),
      options_(std::move(options)),
      device_(common::nn::ApplyComputeConfig(cfg.compute())),
      builder_(cfg),
      core_(cfg, WorldModelOptions::FromConfig(cfg), options_.seed, device_),
      train_client_(cfg, participant, options_.process + "-train", UnpacedClient(false)),
      rollout_client_(cfg, participant, options_.process + "-rollout", UnpacedClient(true)),
      last_time_(std::chrono::steady_clock::now()),
      stats_(participant, options_.process, "modelserver") {
  const std::string path = CheckpointPath(options_.run_dir, cfg_.modelserver().checkpoint_dir());
  if (options_.resume) {
    if (std::filesystem::exists(path)) {
      core_.Resume(path);
      spdlog::info("resumed model version {} from {}", core_.model_version(), path);
    } else {
      spdlog::info("no checkpoint at {}; starting untrained", path);
    }
  }
  counters_.model_version = core_.model_version();
  weights_ = std::make_unique<common::weights::WeightsReceiver>(
      cfg_, participant, options_.process, [this](common::weights::ReceivedPolicy p) {
        common::MutexLock lock(mu_);
        policy_ = std::move(p.actor);
        counters_.policy_version = p.version;
      });
  stats_thread_ = std::thread([this] { StatsLoop(); });
}

DdsModelServer::~DdsModelServer() {
  stop_stats_ = true;
  if (stats_thread_.joinable()) stats_thread_.join();
  weights_.reset();
}

ModelServerCounters DdsModelServer::counters() const {
  common::MutexLock lock(mu_);
  return counters_;
}

void DdsModelServer::Run(const std::function<bool()>& should_stop) {
  replay::SampleStream starts(&rollout_client_, kEnvTable, cfg_.mbpo().rollout_batch(),
                              kStartDepth);
  while (!should_stop()) {
    const std::optional<replay::SampleBatch> batch = starts.Next(kPoll);
    if (!batch) continue;
    {
      common::MutexLock lock(mu_);
      counters_.env_inserts = std::max(counters_.env_inserts, batch->env_inserts);
    }
    if (core_.Due(batch->env_inserts, RolloutSeconds())) {
      Train(batch->env_inserts, should_stop);
      continue;
    }
    if (!batch->error.empty() || batch->transitions.empty() || !core_.ready()) {
      std::this_thread::sleep_for(kBackoff);
      continue;
    }
    Imagine(*batch, should_stop);
  }
}

double DdsModelServer::RolloutSeconds() const {
  if (!core_.ready()) return std::numeric_limits<double>::infinity();
  {
    common::MutexLock lock(mu_);
    if (!policy_) return std::numeric_limits<double>::infinity();
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - training_ended_).count();
}

void DdsModelServer::Train(uint64_t env_inserts, const std::function<bool()>& should_stop) {
  const uint32_t dataset_size = cfg_.modelserver().dataset_size();
  const uint32_t wanted = dataset_size + std::max(kMinFreshSamples, dataset_size / 10);
  for (uint32_t sent = 0; sent < wanted; sent += kGatherChunk) {
    train_client_.Request(kEnvTable, std::min(kGatherChunk, wanted - sent));
  }
  std::vector<replay::TransitionSample> samples;
  auto deadline = std::chrono::steady_clock::now() + options_.reply_timeout;
  while (train_client_.in_flight(kEnvTable) > 0 && !should_stop()) {
    if (std::chrono::steady_clock::now() > deadline) {
      spdlog::warn("training at {} env inserts: no reply for {} s; trying again later", env_inserts,
                   std::chrono::duration<double>(options_.reply_timeout).count());
      return;
    }
    std::optional<replay::SampleBatch> reply = train_client_.NextReply(kEnvTable, kPoll);
    if (!reply) continue;
    deadline = std::chrono::steady_clock::now() + options_.reply_timeout;
    if (!reply->error.empty()) {
      spdlog::debug("env sample refused ({}); asking again", reply->error);
      std::this_thread::sleep_for(kBackoff);
      train_client_.Request(kEnvTable, kGatherChunk);
      continue;
    }
    for (replay::TransitionSample& s : reply->transitions) samples.push_back(std::move(s));
  }
  if (should_stop()) return;
  if (samples.size() < 2) {
    spdlog::warn("training at {} env inserts: only {} samples came back; trying again later",
                 env_inserts, samples.size());
    return;
  }
  GatheredSamples gathered = SplitGathered(std::move(samples), dataset_size);
  const std::vector<replay::TransitionSample>& train = gathered.train;
  const std::vector<replay::TransitionSample>& fresh = gathered.fresh;

  const auto start = std::chrono::steady_clock::now();
  spdlog::info("training model version {} at {} env inserts on {} samples",
               core_.model_version() + 1, env_inserts, train.size());
  const TrainingSummary summary = core_.Train(builder_.Build(train), env_inserts, should_stop);
  if (summary.discarded) {
    spdlog::info(
        "training of model version {} stopped after {} steps in {:.1f} s and discarded; model "
        "version {} and its checkpoint are kept",
        summary.model_version + 1, summary.report.steps,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
        summary.model_version);
    return;
  }
  training_ended_ = std::chrono::steady_clock::now();
  const std::string path = CheckpointPath(options_.run_dir, cfg_.modelserver().checkpoint_dir());
  core_.Save(path);
  ModelQuality quality;
  if (!fresh.empty()) {
    const TransitionDataset fresh_rows = builder_.Build(fresh);
    quality = core_.Quality(fresh_rows);
    const uint32_t every = cfg_.modelserver().figure_every();
    if (every > 0 && summary.model_version % every == 0) {
      const std::string figure = (std::filesystem::path(options_.run_dir) / "figures" /
                                  ("model-" + std::to_string(summary.model_version) + ".png"))
                                     .string();
      try {
        WriteModelFigure(core_.FigureSamples(fresh_rows, kFigureSamples), core_.shape(), figure);
      } catch (const std::runtime_error& e) {
        spdlog::warn("figure not written: {}", e.what());
      }
    }
  }
  common::MutexLock lock(mu_);
  counters_.model_version = summary.model_version;
  ++counters_.trainings;
  counters_.holdout_loss = summary.holdout_loss;
  if (!fresh.empty()) {
    counters_.prediction_mse = quality.map_mse;
    counters_.copy_mse = quality.copy_mse;
    counters_.moving_mse = quality.moving_mse;
    counters_.prediction_iou = quality.map_iou;
    counters_.copy_iou = quality.copy_iou;
    counters_.reward_mse = quality.reward_mse;
    counters_.quality_samples = static_cast<uint64_t>(quality.samples);
  }
  spdlog::info(
      "model version {} at {} env inserts: {} samples, {} steps in {:.1f} s (epochs per member "
      "{}, kept epochs {}, {} stopped early on the held-out loss), elite held-out loss {:.4g}; "
      "on {} fresh samples 1-step map mse {:.4g} (kinematic copy {:.4g}), on moving cells "
      "{:.4g} (copy 1), IoU {:.3g} (copy {:.3g}), reward mse {:.4g}; checkpoint {}",
      summary.model_version, env_inserts, train.size(), summary.report.steps,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
      fmt::join(summary.report.epochs, ","), fmt::join(summary.report.best_epoch, ","),
      summary.report.early_stopped, summary.holdout_loss, fresh.size(), quality.map_mse,
      quality.copy_mse, quality.moving_mse, quality.map_iou, quality.copy_iou, quality.reward_mse,
      path);
}

void DdsModelServer::Imagine(const replay::SampleBatch& batch,
                             const std::function<bool()>& should_stop) {
  std::shared_ptr<common::nn::PolicyActor> policy;
  uint64_t policy_version = 0;
  {
    common::MutexLock lock(mu_);
    policy = policy_;
    policy_version = counters_.policy_version;
    if (!policy && !waiting_logged_) {
      spdlog::info("model version {} ready; imagined rollouts wait for the first policy weights",
                   core_.model_version());
      waiting_logged_ = true;
    }
  }
  if (!policy) {
    std::this_thread::sleep_for(kBackoff);
    return;
  }
  const Imagined imagined =
      core_.Imagine(builder_.Starts(batch.transitions), ActorPolicyFn(policy, device_),
                    policy_version, batch.env_inserts, should_stop);
  // Stopping: a rollout cut short is dropped rather than waiting on the replay's back-pressure.
  if (should_stop()) return;
  try {
    rollout_client_.InsertImagined(imagined.items, cfg_.modelserver().items_per_sample());
  } catch (const dds::DdsError& e) {
    spdlog::warn("imagined items not sent: {}", e.what());
    return;
  }
  common::MutexLock lock(mu_);
  counters_.imagined_total += imagined.items.size();
  counters_.rollout_length = imagined.rollout_length;
}

std::vector<std::pair<std::string, double>> DdsModelServer::StatValues() {
  common::MutexLock lock(mu_);
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - last_time_).count();
  const double per_s =
      dt > 0.0 ? static_cast<double>(counters_.imagined_total - last_imagined_) / dt : 0.0;
  last_time_ = now;
  last_imagined_ = counters_.imagined_total;
  const ModelServerCounters& c = counters_;
  namespace names = common::modelserver_stats;
  std::vector<std::pair<std::string, double>> values = {
      {names::kModelVersion, static_cast<double>(c.model_version)},
      {names::kTrainings, static_cast<double>(c.trainings)},
      {names::kHoldoutLoss, c.holdout_loss},
      {names::kPredictionMse, c.prediction_mse},
      {names::kImaginedTotal, static_cast<double>(c.imagined_total)},
      {names::kImaginedPerS, per_s},
      {names::kPolicyVersion, static_cast<double>(c.policy_version)},
      {names::kRolloutLength, static_cast<double>(c.rollout_length)},
      {names::kEnvInserts, static_cast<double>(c.env_inserts)},
      {names::kWeightsRejected, static_cast<double>(weights_->counters().rejected)}};
  if (c.quality_samples == 0) return values;
  const std::pair<const char*, double> quality[] = {
      {kCopyMse, c.copy_mse},
      {kMovingMse, c.moving_mse},
      {kPredictionIou, c.prediction_iou},
      {kCopyIou, c.copy_iou},
      {kRewardMse, c.reward_mse},
      {kQualitySamples, static_cast<double>(c.quality_samples)}};
  for (const auto& [name, value] : quality) {
    if (std::isfinite(value)) values.emplace_back(name, value);
  }
  return values;
}

void DdsModelServer::StatsLoop() {
  auto next = std::chrono::steady_clock::now() + options_.stats_period;
  while (!stop_stats_) {
    const auto now = std::chrono::steady_clock::now();
    if (now < next) {
      std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(kPoll, next - now));
      continue;
    }
    next += options_.stats_period;
    stats_.Publish(StatValues());
  }
}

}  // namespace socnav::modelserver
