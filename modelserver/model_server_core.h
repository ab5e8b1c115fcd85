#pragma once
// The modelserver's work without DDS (MBPO, Algorithm 1 of the paper): when to retrain the
// ensemble on env data, the training itself with its model version, checkpoints, the quality
// report on fresh samples (1-step errors next to the kinematic copy's), Fig. 5 samples, and
// imagined rollouts as replay items.

#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/weights/weights_signature.h"
#include "idl/config.pb.h"
#include "modelserver/checkpoint.h"
#include "modelserver/ensemble.h"
#include "modelserver/model_figure.h"
#include "modelserver/rollout.h"
#include "replay/imagined_codec.h"
#include "replay/model_table.h"

namespace socnav::modelserver {

struct TrainingSummary {
  uint64_t model_version = 0;
  TrainReport report;
  double holdout_loss = 0.0;  // mean held-out loss of the elites
  bool discarded = false;     // stopped before the end: the previous model is in place
};

// How the elites predict real transitions they were not trained on, next to the kinematic copy
// (EgoMotion::KinematicCopy: the newest map moved by the computed ego motion). The model's map
// is worth imagining with where map_mse is below copy_mse, i.e. where it predicts the moving
// cells (moving_mse < 1) without losing the static ones.
struct ModelQuality {
  int64_t samples = 0;
  double map_mse = 0.0;     // the elites' next-map probabilities against the true next maps
  double copy_mse = 0.0;    // the copy's: the fraction of cells where it is wrong (moving cells)
  double moving_mse = 0.0;  // the elites' on the moving cells (the copy's is 1); NaN: none moved
  double map_iou = 0.0;     // occupied cells (>= 0.5) in both over in either; NaN: none anywhere
  double copy_iou = 0.0;
  double reward_mse = 0.0;  // the reward head's against the recorded rewards
};

struct Imagined {
  std::vector<replay::ImaginedItem> items;
  uint32_t rollout_length = 0;
};

class ModelServerCore {
 public:
  // An ensemble of `options` for cfg (world_model, mbpo, modelserver, map) on `device`; `seed`
  // drives the splits, resamples and elite draws. Data in and out stays on the CPU.
  ModelServerCore(const config::Config& cfg, const WorldModelOptions& options, uint64_t seed,
                  torch::Device device = torch::kCPU);

  // Whether a training is due with the replay at `env_inserts` after `rollout_s` seconds in
  // which rollouts could run since the last training ended (infinity: none can run): at least
  // mbpo.warmup_steps and, after a training, mbpo.model_train_every more than at that training
  // and at least the rollout time modelserver.training_time_share leaves after it (FREE_RUNNING
  // only: under mbpo.schedule STRICT env steps alone decide).
  bool Due(uint64_t env_inserts, double rollout_s = std::numeric_limits<double>::infinity()) const;

  // Trains every member on `data` within modelserver.train_max_epochs/steps (the first training
  // of a fresh model within first_train_max_epochs when set), with modelserver.holdout_patience's
  // early stop, then the model
  // version goes up by one and the training is remembered as made at `env_inserts`. When `stop`
  // (Ensemble::Train) ends it early the round is discarded: members, optimizers, elites and the
  // state are restored to those before the call and summary.discarded is set.
  TrainingSummary Train(const TransitionDataset& data, uint64_t env_inserts,
                        const StopFn& stop = {});

  // The 1-step quality of the elites on `fresh` under its recorded actions, a random elite per
  // sample as the rollouts draw them. Throws std::invalid_argument when `fresh` is empty.
  ModelQuality Quality(const TransitionDataset& fresh);

  // Fig. 5 rows for the first `count` rows of `fresh` (fewer when it has fewer).
  std::vector<FigureSample> FigureSamples(const TransitionDataset& fresh, int64_t count);

  // Rolls the elites from `start` for RolloutLength(mbpo, env_inserts) steps with `policy`
  // (version `policy_version`) and encodes the transitions; `stop` (Rollout::Run) may end the
  // rollouts early. Throws std::logic_error before any training or restored checkpoint.
  Imagined Imagine(const StartStates& start, const PolicyFn& policy, uint64_t policy_version,
                   uint64_t env_inserts, const StopFn& stop = {});

  // Writes the checkpoint (checkpoint.h) to `path`, signed with the model server's checkpoint
  // key under dds.security.
  void Save(const std::string& path);
  // Restores a checkpoint written by Save (under dds.security: only one signed by that key);
  // throws common::weights::BundleError (then nothing changed).
  void Resume(const std::string& path);

  // Whether the model has weights worth rolling out (trained here or restored).
  bool ready() const { return state_.model_version > 0; }
  const EnsembleState& state() const { return state_; }
  uint64_t model_version() const { return state_.model_version; }
  const replay::StackShape& shape() const { return shape_; }
  Ensemble& ensemble() { return ensemble_; }

 private:
  config::MbpoConfig mbpo_;
  TrainLimits limits_;        // every training of a trained or restored model
  TrainLimits first_limits_;  // the first training of a fresh one
  replay::StackShape shape_;
  Ensemble ensemble_;
  Rollout rollout_;
  std::mt19937_64 rng_;
  EnsembleState state_;
  double training_time_share_;
  // Loaded once (null without dds.security): the checkpoint key pair.
  std::unique_ptr<common::weights::WeightsSigner> signer_;
  std::unique_ptr<common::weights::WeightsVerifier> verifier_;
};

}  // namespace socnav::modelserver
