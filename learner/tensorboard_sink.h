#pragma once
// The learner's TensorBoard scalars (<run-dir>/tb/learner/events.out.tfevents.*), against stored
// env steps: each evaluation's success, collision and time-out rates and mean return per scenario
// and their means over scenarios ("eval/<scenario>/<metric>", "eval/mean/<metric>"), and about
// once a second the critic loss, the newest actor loss, mean Q and updates/s
// ("train/<stat>", the names of the learner's Stats). Safe to call from the training thread and
// the evaluation thread at once.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/tensorboard/event_writer.h"
#include "common/thread_annotations.h"
#include "learner/eval_report.h"
#include "learner/td3.h"

namespace socnav::learner {

class TensorBoardSink {
 public:
  // Starts an event file in `dir` (created if missing); throws what EventWriter's constructor
  // throws.
  explicit TensorBoardSink(const std::string& dir);

  // Writes one evaluation, its curve rows `points` and their means `score`, at `env_steps`.
  void WriteEvaluation(const std::vector<CurvePoint>& points, const EvalScore& score,
                       uint64_t env_steps);

  // Takes the stats of update number `updates` (call after every update); writes them at
  // `env_steps` on the first call and then once a second has passed since the last write, with
  // the updates per second since that write.
  void WriteTraining(const Td3UpdateStats& stats, uint64_t updates, uint64_t env_steps);

 private:
  common::Mutex mu_;
  common::tensorboard::EventWriter writer_ SOCNAV_GUARDED_BY(mu_);
  // The training thread's bookkeeping.
  std::optional<std::chrono::steady_clock::time_point> last_write_;
  uint64_t last_write_updates_ = 0;
  std::optional<double> actor_loss_;  // the newest one (the actor trains every policy_delay)
};

// Where a run's learner writes its event file: <run_dir>/tb/learner.
std::string LearnerTensorBoardDir(const std::string& run_dir);

}  // namespace socnav::learner
