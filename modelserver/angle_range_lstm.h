#pragma once
// The paper's ablation baseline: an LSTM transition model over the MNDS angle-range
// representation (sim::AngleRangeEncoder: frames x bins, min range / range_max, 1 = empty),
// with its multi-step prediction and a renderer into obstacle maps so that both
// representations can be compared in map space, as the paper's Fig. 6 / Tab. I do.

#include <torch/torch.h>

#include <cstdint>

#include "idl/config.pb.h"
#include "modelserver/ego_motion.h"

namespace socnav::modelserver {

struct AngleRangeLstmOptions {
  int64_t frames = 10;
  int64_t bins = 360;
  int64_t hidden = 256;
  int64_t embed = 32;  // action/velocity/goal embedding width

  // frames from cfg.map, bins from cfg.encoder.angle_bins.
  static AngleRangeLstmOptions FromConfig(const config::Config& cfg);
};

class AngleRangeLstmImpl : public torch::nn::Module {
 public:
  explicit AngleRangeLstmImpl(const AngleRangeLstmOptions& options);

  // scans [B, frames, bins] in [0, 1] (newest last), velocity/goal [B, 2] normalized, action
  // [B, 2] in [-1, 1] → the next scan [B, bins] in the next robot frame (sigmoid).
  torch::Tensor forward(const torch::Tensor& scans, const torch::Tensor& velocity,
                        const torch::Tensor& goal, const torch::Tensor& action);

  const AngleRangeLstmOptions& options() const { return options_; }

 private:
  AngleRangeLstmOptions options_;
  torch::nn::LSTM lstm_{nullptr};
  torch::nn::Linear embed_{nullptr};
  torch::nn::Sequential head_{nullptr};
};
TORCH_MODULE(AngleRangeLstm);

// Moves angle-range scans [B, F, bins] into the next robot frame given by delta [B, 3]
// (EgoBatch::delta): each non-empty bin's point is transformed and re-binned (minimum range),
// with the binning of sim::AngleRangeEncoder for `laser`.
torch::Tensor MoveAngleRange(const torch::Tensor& scans, const torch::Tensor& delta,
                             const config::LaserConfig& laser);

// k real consecutive steps of B agents in the angle-range representation.
struct AngleRangeSequence {
  torch::Tensor scans;     // float [B, frames, bins] at the start
  torch::Tensor velocity;  // float [B, 2] normalized, at the start
  torch::Tensor goal;      // float [B, 2] normalized, at the start
  torch::Tensor actions;   // float [B, k, 2] taken
  torch::Tensor targets;   // float [B, k, bins]: the newest scan after each step
};

// Open-loop k-step prediction under the recorded actions, the history moved by the computed
// ego motion and the prediction appended each step: predicted scans [B, k, bins]. The error
// in this space is StepwiseMse (rollout.h) against seq.targets.
torch::Tensor PredictAngleRangeSequence(AngleRangeLstmImpl& model, const AngleRangeSequence& seq,
                                        const EgoMotion& ego, const config::LaserConfig& laser);

// Draws angle-range scans [N, bins] as obstacle maps uint8 [N, rows, cols] with
// sim::ObstacleMapEncoder (one frame each, cfg.map's size and dilation), one point per
// non-empty bin at the bin's centre angle.
torch::Tensor RenderAngleRangeMaps(const torch::Tensor& scans, const config::Config& cfg);

}  // namespace socnav::modelserver
