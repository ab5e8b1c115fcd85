#include "modelserver/model_server_core.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/schedule.h"
#include "modelserver/imagined_items.h"
#include "modelserver/map_metrics.h"

namespace socnav::modelserver {
namespace {

constexpr int64_t kEvalChunk = 64;

// modelserver.first_train_max_epochs epochs with no step bound, or `later` when it is 0.
TrainLimits FirstTrainingLimits(const config::ModelServerConfig& cfg, const TrainLimits& later) {
  if (cfg.first_train_max_epochs() == 0) return later;
  return {cfg.first_train_max_epochs(), std::numeric_limits<int64_t>::max(), later.patience};
}

}  // namespace

ModelServerCore::ModelServerCore(const config::Config& cfg, const WorldModelOptions& options,
                                 uint64_t seed, torch::Device device)
    : mbpo_(cfg.mbpo()),
      limits_{cfg.modelserver().train_max_epochs(), cfg.modelserver().train_max_steps(),
              cfg.modelserver().holdout_patience()},
      first_limits_(FirstTrainingLimits(cfg.modelserver(), limits_)),
      shape_(StackShapeOf(cfg)),
      ensemble_(cfg, options, seed, device),
      rollout_(ensemble_, cfg),
      rng_(seed ^ 0x6d6f64656c736576ULL),
      // Under STRICT trainings follow env steps alone: the time share is a FREE_RUNNING knob.
      training_time_share_(common::StrictSchedule(cfg) ? 1.0
                                                       : cfg.modelserver().training_time_share()),
      signer_(common::weights::CheckpointSignerFromConfig(cfg)),
      verifier_(common::weights::CheckpointVerifierFromConfig(cfg)) {
  state_.holdout_loss.assign(ensemble_.size(), 0.0);
}

bool ModelServerCore::Due(uint64_t env_inserts, double rollout_s) const {
  if (env_inserts < mbpo_.warmup_steps()) return false;
  if (state_.model_version == 0) return true;
  if (env_inserts < state_.trained_at_env_inserts + mbpo_.model_train_every()) return false;
  return rollout_s >= state_.last_training_s * (1.0 - training_time_share_) / training_time_share_;
}

TrainingSummary ModelServerCore::Train(const TransitionDataset& data, uint64_t env_inserts,
                                       const StopFn& stop) {
  TrainingSummary summary;
  // Without a stop function nothing can interrupt the round, and no snapshot is needed.
  const std::optional<bundle::TensorBundle> before =
      stop ? std::optional<bundle::TensorBundle>(CheckpointBundle(ensemble_, state_))
           : std::nullopt;
  const auto start = std::chrono::steady_clock::now();
  summary.report = ensemble_.Train(data, state_.model_version == 0 ? first_limits_ : limits_, stop);
  if (summary.report.stopped) {
    state_ = RestoreCheckpoint(&ensemble_, *before, "the model before the stopped training");
    summary.discarded = true;
    summary.model_version = state_.model_version;
    return summary;
  }
  state_.last_training_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  state_.holdout_loss = summary.report.holdout_loss;
  state_.trained_at_env_inserts = env_inserts;
  ++state_.model_version;
  double sum = 0.0;
  for (const int64_t e : summary.report.elites) sum += summary.report.holdout_loss[e];
  summary.holdout_loss = sum / static_cast<double>(summary.report.elites.size());
  summary.model_version = state_.model_version;
  return summary;
}

ModelQuality ModelServerCore::Quality(const TransitionDataset& fresh) {
  const int64_t n = fresh.size();
  if (n == 0) throw std::invalid_argument("Quality: no fresh samples");
  torch::NoGradGuard no_grad;
  const EgoMotion& ego_motion = ensemble_.ego_motion();
  std::vector<torch::Tensor> predicted, copies, rewards;
  for (int64_t start = 0; start < n; start += kEvalChunk) {
    const TransitionDataset b =
        fresh.Select(torch::arange(start, std::min(n, start + kEvalChunk), torch::kLong));
    const WorldModelInput in{b.stack, b.velocity, b.goal, b.action};
    const EgoBatch ego = ego_motion.Compute(b.velocity, b.goal, b.action);
    const WorldModelOutput out = ensemble_.Predict(in, ego, rng_);
    predicted.push_back(out.next_map);
    rewards.push_back(out.reward);
    copies.push_back(
        ego_motion.KinematicCopy(b.stack.select(1, static_cast<int64_t>(shape_.frames) - 1),
                                 b.velocity, b.goal, b.action.unsqueeze(1)));
  }
  const torch::Tensor truth = fresh.next_map.unsqueeze(1);
  const torch::Tensor copy = torch::cat(copies);
  const MapMetrics model = StepwiseMapMetrics(torch::cat(predicted), truth, copy).front();
  const MapMetrics kinematic = StepwiseMapMetrics(copy, truth, copy).front();
  ModelQuality q;
  q.samples = n;
  q.map_mse = model.mse;
  q.copy_mse = kinematic.mse;
  q.moving_mse = model.moving_mse;
  q.map_iou = model.iou;
  q.copy_iou = kinematic.iou;
  q.reward_mse = (torch::cat(rewards) - fresh.reward).pow(2).mean().item<double>();
  return q;
}

std::vector<FigureSample> ModelServerCore::FigureSamples(const TransitionDataset& fresh,
                                                         int64_t count) {
  const int64_t n = std::min(count, fresh.size());
  std::vector<FigureSample> out;
  if (n <= 0) return out;
  torch::NoGradGuard no_grad;
  const TransitionDataset b = fresh.Select(torch::arange(n, torch::kLong));
  const WorldModelInput in{b.stack, b.velocity, b.goal, b.action};
  const EgoBatch ego = ensemble_.ego_motion().Compute(b.velocity, b.goal, b.action);
  const torch::Tensor predicted =
      ensemble_.Predict(in, ego, rng_).next_map.to(torch::kFloat).contiguous();
  const torch::Tensor stack = b.stack.contiguous();
  const torch::Tensor truth = b.next_map.contiguous();
  const std::size_t frame = std::size_t{shape_.rows} * shape_.cols;
  for (int64_t i = 0; i < n; ++i) {
    FigureSample s;
    const uint8_t* h = stack.data_ptr<uint8_t>() + i * shape_.voxels();
    const uint8_t* t = truth.data_ptr<uint8_t>() + i * frame;
    const float* p = predicted.data_ptr<float>() + i * frame;
    s.history.assign(h, h + shape_.voxels());
    s.truth.assign(t, t + frame);
    s.predicted.assign(p, p + frame);
    out.push_back(std::move(s));
  }
  return out;
}

Imagined ModelServerCore::Imagine(const StartStates& start, const PolicyFn& policy,
                                  uint64_t policy_version, uint64_t env_inserts,
                                  const StopFn& stop) {
  if (!ready()) throw std::logic_error("Imagine: the model has not been trained or restored");
  Imagined out;
  out.rollout_length = RolloutLength(mbpo_, env_inserts);
  torch::NoGradGuard no_grad;
  const ImaginedTransitions t = rollout_.Run(start, out.rollout_length, policy, rng_, stop);
  out.items = ToImaginedItems(t, shape_, state_.model_version, policy_version);
  return out;
}

void ModelServerCore::Save(const std::string& path) {
  SaveCheckpoint(ensemble_, state_, path, signer_.get());
}

void ModelServerCore::Resume(const std::string& path) {
  state_ = LoadCheckpoint(&ensemble_, path, verifier_.get());
}

}  // namespace socnav::modelserver
