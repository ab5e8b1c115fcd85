#pragma once
// The learner's training core, DDS-free: TD3 on assembled real + imagined batches, the policy
// published as versions 1, 2, ... through a callback every learner.publish_every updates (and
// once at Start), checkpoints every learner.checkpoint_every updates, and evaluations every
// learner.eval_every updates and learner.eval_every_env_steps stored env steps on a background
// thread so updates go on meanwhile. The checkpoint of the best evaluation so far (Beats) is kept
// as <checkpoint_dir>/best.bundle, its score in best.csv, and taken up again on resume. With a
// run directory, evaluations and training stats also go to TensorBoard (TensorBoardSink).

#include <torch/torch.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/nn/policy_net.h"
#include "idl/config.pb.h"
#include "learner/batch_assembly.h"
#include "learner/checkpoint.h"
#include "learner/eval_report.h"
#include "learner/td3.h"

namespace socnav::learner {

class TensorBoardSink;

// Evaluates a copy of the actor trained for `updates` updates; the learner sets the result's
// updates, env steps and policy version.
using EvaluateFn = std::function<EvalResult(common::nn::PolicyActor& actor, uint64_t updates)>;

struct LearnerOptions {
  // Checkpoints in <run_dir>/<learner.checkpoint_dir>, evaluations in eval/, TensorBoard events
  // in tb/learner/ (none when run_dir is empty).
  std::string run_dir;
  bool resume = false;          // load the newest checkpoint that loads at Start
  bool background_eval = true;  // false: evaluate on the training thread (tests)
};

struct LearnerCounters {
  uint64_t updates = 0;           // Train calls, resumed ones included
  uint64_t policy_version = 0;    // newest version published
  uint64_t env_inserts = 0;       // newest replay env insert count seen
  uint64_t skipped = 0;           // TD3 steps not applied (non-finite)
  uint64_t checkpoints = 0;       // written by this process
  uint64_t evaluations = 0;       // finished by this process
  uint64_t evals_skipped = 0;     // due while the previous one still ran
  std::optional<EvalScore> best;  // of best.bundle, this run's or the resumed one's
};

class Learner {
 public:
  // Called with the actor to publish and its version (increasing).
  using PublishFn = std::function<void(const common::nn::PolicyActor& actor, uint64_t version)>;

  // TD3 with cfg's networks on `device`, evaluated by `evaluate` (empty: EvaluatePolicy with
  // learner.eval_rounds and DefaultEvalSeed); throws std::invalid_argument when
  // CheckLearnerConfig rejects cfg, std::runtime_error when the event folder cannot be made.
  Learner(const config::Config& cfg, LearnerOptions options, torch::Device device,
          PublishFn publish, EvaluateFn evaluate = {});
  // Waits for a running evaluation.
  ~Learner();
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // With options.resume, loads the newest checkpoint that loads (logging a warning for each one
  // that does not; common::weights::BundleError when none does) and the best checkpoint's score
  // (CheckpointStore::LoadBest, a warning when it is unusable), and continues its counters,
  // skipping versions far enough ahead that none collides with one a crashed run published after
  // that checkpoint. Then publishes the actor as the next version, and checkpoints it when it
  // did not resume (so a crash before the first periodic checkpoint resumes with versions still
  // increasing). Returns whether it resumed.
  bool Start();

  // One TD3 update on `real` + `imagined`, then what is due: publish, checkpoint, evaluation.
  Td3UpdateStats Train(const std::vector<replay::TransitionSample>& real,
                       const std::vector<replay::ImaginedTransitionData>& imagined,
                       uint64_t env_inserts);

  // Writes a checkpoint now; returns its path.
  std::string Checkpoint();

  // Waits for a running evaluation, writes a checkpoint, then evaluates the final policy on this
  // thread (when learner.eval_every or eval_every_env_steps is set and it was not evaluated at
  // this update count).
  void Finish();

  // Whether learner.max_updates or learner.max_env_steps (where set) has been reached.
  bool done() const;

  // A snapshot of the counters (call from the training thread).
  LearnerCounters counters() const;

  // The TD3 state (for tests and the process's stats).
  const Td3& td3() const { return td3_; }

 private:
  // Publishes the actor as the next version.
  void Publish();
  // The counters a checkpoint made now records.
  CheckpointCounters CheckpointCountersNow() const;
  // Evaluates a copy of the actor now, in the background when configured and nothing runs.
  void Evaluate();
  // Runs one evaluation of `actor` (whose checkpoint is `checkpoint`, at `counters`), keeps that
  // checkpoint as the best when it beats the best so far, and writes the evaluation's report.
  void RunEvaluation(std::shared_ptr<common::nn::PolicyActor> actor,
                     std::shared_ptr<const bundle::TensorBundle> checkpoint,
                     const CheckpointCounters& counters);
  // Joins a finished or running evaluation thread.
  void JoinEvaluation();

  config::Config cfg_;
  LearnerOptions options_;
  torch::Device device_;
  PublishFn publish_;
  EvaluateFn evaluate_;
  Td3 td3_;
  BatchAssembler assembler_;
  CheckpointStore store_;
  std::string eval_dir_;
  std::unique_ptr<TensorBoardSink> tensorboard_;  // null without a run directory
  std::atomic<uint64_t> updates_{0}, version_{0}, env_inserts_{0}, checkpoints_{0};
  std::atomic<uint64_t> evaluations_{0}, evals_skipped_{0}, last_eval_updates_{UINT64_MAX};
  uint64_t last_eval_env_steps_ = 0;  // the env steps of the last evaluation (or the resumed ones)
  std::atomic<bool> eval_running_{false};
  std::thread eval_thread_;
  mutable std::mutex best_mutex_;
  std::optional<EvalScore> best_;  // guarded by best_mutex_
};

// Returns cfg when the learner can train it; throws std::invalid_argument naming the cause when
// it asks for imagined items (mbpo.real_ratio < 1) with a non-map encoder: the world model
// imagines obstacle-map stacks only, so the model-free baselines train with real_ratio 1), or
// when BatchAssembler cannot rebuild its encoder's observations from replay samples.
const config::Config& CheckLearnerConfig(const config::Config& cfg);

// Where checkpoints go: learner.checkpoint_dir, under `run_dir` unless it is absolute.
std::string CheckpointDir(const config::Config& cfg, const std::string& run_dir);

// The checkpoint file a --checkpoint argument names: "best" is <CheckpointDir>/best.bundle of
// `run_dir`, anything else the path as given.
std::string ResolveCheckpoint(const config::Config& cfg, const std::string& run_dir,
                              const std::string& checkpoint);

}  // namespace socnav::learner
