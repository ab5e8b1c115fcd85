#pragma once
// A bootstrapped ensemble of world models (the paper's uncertainty handling; MBPO's elites):
// every member trains on its own resample (with replacement) of the training split, a held-out
// split ranks the members, and predictions use a random elite for each sample. The members and
// their optimizer state live on one device (compute.device); data goes in and out on the CPU.

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "idl/config.pb.h"
#include "modelserver/world_model.h"

namespace socnav::modelserver {

// Real transitions in memory, all on the CPU with N rows.
struct TransitionDataset {
  torch::Tensor stack;     // uint8 [N, frames, rows, cols] 0/1, frame frames-1 newest
  torch::Tensor velocity;  // float [N, 2] normalized
  torch::Tensor goal;      // float [N, 2] normalized
  torch::Tensor action;    // float [N, 2] in [-1, 1]
  torch::Tensor reward;    // float [N]
  torch::Tensor next_map;  // uint8 [N, rows, cols] 0/1, the newest map after the step

  int64_t size() const { return stack.defined() ? stack.size(0) : 0; }
  // The rows at `indices` (int64 [M]).
  TransitionDataset Select(const torch::Tensor& indices) const;
};

// Bounds on one Train call, per member; max_epochs and max_steps must be positive.
struct TrainLimits {
  int64_t max_epochs = 1;  // passes over the member's bootstrap resample
  int64_t max_steps = 1;   // optimizer steps
  // Held-out early stop (MBPO's): a member stops after `patience` epochs in a row without
  // lowering its best held-out loss by 1 % (its loss before the call counts as the first best)
  // and ends with the weights of its best epoch. 0: off, members end with their last weights.
  int64_t patience = 0;
};

// Asked before every optimizer step and every member's held-out scoring of a Train call; true
// ends the call there (an empty function never stops it).
using StopFn = std::function<bool()>;

struct TrainReport {
  std::vector<double> holdout_loss;  // per member, after training (weighted total loss)
  std::vector<int64_t> elites;       // member indices, best held-out loss first
  int64_t steps = 0;                 // optimizer steps over all members
  std::vector<int64_t> epochs;       // per member trained to the end: epochs run
  // Per member trained to the end: the epoch whose weights it kept (0: those before the call);
  // the last epoch run unless limits.patience brought back an earlier one.
  std::vector<int64_t> best_epoch;
  std::size_t early_stopped = 0;  // members that limits.patience stopped before the other limits
  // The StopFn ended the call: holdout_loss covers only the members scored before, the elites
  // are the previous ones, and the members trained so far keep their partial updates.
  bool stopped = false;
};

class Ensemble {
 public:
  // ensemble_size members of WorldModelOptions::FromConfig(cfg) on `device`; `seed` drives the
  // splits and resamples (weights come from LibTorch's global generator, drawn on the CPU: seed
  // it for reproducible runs).
  Ensemble(const config::Config& cfg, uint64_t seed, torch::Device device = torch::kCPU);
  // The same with explicit model sizes (tests and benchmarks use small ones).
  Ensemble(const config::Config& cfg, const WorldModelOptions& options, uint64_t seed,
           torch::Device device = torch::kCPU);

  // Splits `data` into train and held-out (holdout_fraction, at least one held-out sample when
  // N >= 2 and the fraction is positive), draws each member a fresh bootstrap resample of the
  // training split, trains every member within `limits`, then ranks the members by held-out
  // loss (training loss when nothing is held out; the same split scores limits.patience) and
  // keeps the best `elites` of them; returns early with report.stopped once `stop` returns true.
  // Mini-batches are drawn from `data` (CPU) and moved to the device one at a time.
  TrainReport Train(const TransitionDataset& data, const TrainLimits& limits,
                    const StopFn& stop = {});

  // Mean weighted loss of member m over `data` (CPU; no gradients).
  double Evaluate(std::size_t m, const TransitionDataset& data) const;

  // Predicts a batch (`in` and `ego` on the CPU) with an elite drawn uniformly from `rng` for
  // every sample; computes on the device and returns CPU tensors.
  WorldModelOutput Predict(const WorldModelInput& in, const EgoBatch& ego,
                           std::mt19937_64& rng) const;

  std::size_t size() const { return members_.size(); }
  // Where the members, their optimizer state and their computations are.
  torch::Device device() const { return device_; }
  WorldModel& member(std::size_t m) { return members_[m]; }
  const WorldModel& member(std::size_t m) const { return members_[m]; }
  // Member m's optimizer (checkpoints save and restore its state).
  torch::optim::Adam& optimizer(std::size_t m) { return *optimizers_[m]; }
  // Every member as a plain module, in member order (for tensor bundles and checkpoints).
  std::vector<std::shared_ptr<torch::nn::Module>> modules() const;
  const std::vector<int64_t>& elites() const { return elites_; }
  // Restores elites from a checkpoint; throws on an index out of range or an empty list.
  void set_elites(const std::vector<int64_t>& elites);
  const EgoMotion& ego_motion() const { return members_.front()->ego_motion(); }

  // The last Train call's splits and member resamples (indices into its dataset).
  const std::vector<int64_t>& train_indices() const { return train_indices_; }
  const std::vector<int64_t>& holdout_indices() const { return holdout_indices_; }
  const std::vector<int64_t>& bootstrap(std::size_t m) const { return bootstrap_[m]; }

 private:
  // Trains member m on its resample of `data` within `limits`, scoring the early stop on
  // `scored`; adds to `report` (steps, and epochs, best_epoch, early_stopped unless `stop`
  // ended it, which sets report->stopped).
  void TrainMember(std::size_t m, const TransitionDataset& data, const TransitionDataset& scored,
                   const TrainLimits& limits, const StopFn& stop, TrainReport* report);
  // One pass over `order` (member m's shuffled resample) within the steps left; false when
  // `stop` ended it.
  bool TrainEpoch(std::size_t m, const TransitionDataset& data, const std::vector<int64_t>& order,
                  const TrainLimits& limits, const StopFn& stop, int64_t* steps);

  torch::Device device_;
  int64_t batch_size_;
  double holdout_fraction_;
  std::size_t num_elites_;
  std::mt19937_64 split_rng_;
  std::vector<std::mt19937_64> member_rngs_;
  std::vector<WorldModel> members_;
  std::vector<std::unique_ptr<torch::optim::Adam>> optimizers_;
  std::vector<int64_t> elites_;
  std::vector<int64_t> train_indices_;
  std::vector<int64_t> holdout_indices_;
  std::vector<std::vector<int64_t>> bootstrap_;
};

}  // namespace socnav::modelserver
