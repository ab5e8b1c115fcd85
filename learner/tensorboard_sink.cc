#include "learner/tensorboard_sink.h"

#include <filesystem>

#include "common/names.h"

namespace socnav::learner {
namespace {

constexpr std::chrono::seconds kTrainingEvery{1};

// The metrics of one curve row or score under "eval/<group>/".
template <typename Row>
void WriteEvalMetrics(common::tensorboard::EventWriter* writer, const std::string& group,
                      const Row& row, int64_t step) {
  const std::string prefix = "eval/" + group + "/";
  writer->WriteScalar(prefix + "success_rate", row.success_rate, step);
  writer->WriteScalar(prefix + "collision_rate", row.collision_rate, step);
  writer->WriteScalar(prefix + "timeout_rate", row.timeout_rate, step);
  writer->WriteScalar(prefix + "mean_return", row.mean_return, step);
}

}  // namespace

std::string LearnerTensorBoardDir(const std::string& run_dir) {
  return (std::filesystem::path(run_dir) / "tb" / "learner").string();
}

TensorBoardSink::TensorBoardSink(const std::string& dir) : writer_(dir) {}

void TensorBoardSink::WriteEvaluation(const std::vector<CurvePoint>& points, const EvalScore& score,
                                      uint64_t env_steps) {
  const auto step = static_cast<int64_t>(env_steps);
  const common::MutexLock lock(mu_);
  for (const CurvePoint& p : points) WriteEvalMetrics(&writer_, p.scenario, p, step);
  WriteEvalMetrics(&writer_, "mean", score, step);
}

void TensorBoardSink::WriteTraining(const Td3UpdateStats& stats, uint64_t updates,
                                    uint64_t env_steps) {
  if (stats.actor_loss) actor_loss_ = stats.actor_loss;
  const auto now = std::chrono::steady_clock::now();
  if (last_write_ && now - *last_write_ < kTrainingEvery) return;
  namespace names = common::learner_stats;
  const std::string prefix = "train/";
  const auto step = static_cast<int64_t>(env_steps);
  const common::MutexLock lock(mu_);
  writer_.WriteScalar(prefix + names::kCriticLoss, stats.critic_loss, step);
  writer_.WriteScalar(prefix + names::kMeanQ, stats.mean_q, step);
  if (actor_loss_) writer_.WriteScalar(prefix + names::kActorLoss, *actor_loss_, step);
  if (last_write_) {
    const double seconds = std::chrono::duration<double>(now - *last_write_).count();
    writer_.WriteScalar(prefix + names::kUpdatesPerS, (updates - last_write_updates_) / seconds,
                        step);
  }
  last_write_ = now;
  last_write_updates_ = updates;
}

}  // namespace socnav::learner
