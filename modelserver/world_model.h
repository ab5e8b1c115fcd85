#pragma once
// The paper's world transition model: from a stack of ego-motion-disentangled obstacle maps,
// the normalized velocity and goal and an action, it predicts the next obstacle map (in the
// next robot frame) and the reward.
//
// Architecture (L = number of encoder levels, default channels 16, 32, 64):
//   motion  : the frames-1 differences of adjacent maps, batched as one [B·(F-1)] pass through
//             space-to-depth ×2 then L stride-1/2/2… 3×3 convs → ConvLSTM (3×3 recurrent,
//             1×1 input) over the steps
//             at 1/2^L resolution (10 × 20 for 80 × 160);
//   content : the newest map through an encoder of the same shape (its levels are the skips);
//   decoder : [content, ConvLSTM state, FC embedding of action/velocity/goal broadcast over
//             space] → 3×3 convs, nearest ×2 upsampling with the content skips → 4 sub-pixel
//             logits per 2×2 cell (with the space-to-depth newest map) → pixel shuffle, plus
//             copy_gain·(2·newest - 1) (a learned scalar, 4 at first, so the model starts as
//             "the scene does not change" and learns the change) → sigmoid: the next map in
//             the *current* frame;
//   warp    : the computed ego motion (ego_motion.h) moves it into the next frame;
//   reward  : 2×4 max-pooled bottleneck features + kinematic goal/velocity change → FC → scalar.

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "idl/config.pb.h"
#include "modelserver/ego_motion.h"

namespace socnav::modelserver {

struct WorldModelOptions {
  int64_t frames = 10;
  int64_t rows = 80;
  int64_t cols = 160;
  std::vector<int64_t> encoder_channels = {16, 32, 64};
  int64_t convlstm_channels = 64;
  int64_t embed = 32;          // action/velocity/goal embedding width
  int64_t reward_hidden = 64;  // reward head hidden width
  double leaky_slope = 0.2;

  // The sizes configured in cfg.map and cfg.world_model.
  static WorldModelOptions FromConfig(const config::Config& cfg);
};

// One batch of model inputs. stack: [B, frames, rows, cols] uint8 or float 0/1, frame
// frames-1 newest; velocity, goal: [B, 2] normalized (sim/state_normalization.h); action:
// [B, 2] in [-1, 1].
struct WorldModelInput {
  torch::Tensor stack;
  torch::Tensor velocity;
  torch::Tensor goal;
  torch::Tensor action;
};

struct WorldModelOutput {
  torch::Tensor next_map;     // [B, 1, rows, cols] occupancy probability, next robot frame
  torch::Tensor current_map;  // [B, 1, rows, cols] the same before the warp (current frame)
  torch::Tensor reward;       // [B]
};

struct WorldModelLoss {
  torch::Tensor total;   // map_loss_weight·map + reward_loss_weight·reward
  torch::Tensor map;     // SmoothL1 between next_map and the target map
  torch::Tensor reward;  // MSE of the reward
};

// A ConvLSTM cell (Shi et al. 2015) unrolled over a sequence: 3×3 hidden-to-gate convolution,
// 1×1 input-to-gate convolution (its inputs already carry the encoder's 3×3 context), the
// latter for all steps in one batched pass.
class ConvLstmImpl : public torch::nn::Module {
 public:
  ConvLstmImpl(int64_t in_channels, int64_t hidden_channels);
  // sequence: [T, B, C, h, w] → final hidden state [B, hidden, h, w] (zero initial state).
  torch::Tensor forward(const torch::Tensor& sequence);

 private:
  int64_t hidden_;
  torch::nn::Conv2d input_conv_{nullptr};
  torch::nn::Conv2d hidden_conv_{nullptr};
};
TORCH_MODULE(ConvLstm);

// Conv encoder over space-to-depth ×2 inputs; returns every level's features (the skips).
class MapEncoderImpl : public torch::nn::Module {
 public:
  MapEncoderImpl(const std::vector<int64_t>& channels, double leaky_slope);
  // maps: [N, 1, rows, cols] → features per level, finest first.
  std::vector<torch::Tensor> forward(const torch::Tensor& maps);

 private:
  torch::nn::ModuleList convs_;
  double slope_;
};
TORCH_MODULE(MapEncoder);

class WorldModelImpl : public torch::nn::Module {
 public:
  WorldModelImpl(const WorldModelOptions& options, const config::Config& cfg);

  // Predicts with the ego motion computed here from the input.
  WorldModelOutput forward(const WorldModelInput& in);
  // Predicts with `ego` = ego_motion().Compute(in.velocity, in.goal, in.action) given.
  WorldModelOutput Predict(const WorldModelInput& in, const EgoBatch& ego);

  // The weighted training loss against next maps [B, rows, cols] (0/1, next frame) and
  // rewards [B].
  WorldModelLoss Loss(const WorldModelOutput& out, const torch::Tensor& next_map,
                      const torch::Tensor& reward) const;

  // Forward multiply-adds ×2 per sample (analytic count of the conv/FC layers).
  double FlopsPerSample() const;

  const WorldModelOptions& options() const { return options_; }
  const EgoMotion& ego_motion() const { return ego_; }
  double goal_radius_m() const { return goal_radius_m_; }

 private:
  torch::Tensor RewardFeatures(const EgoBatch& ego, const torch::Tensor& action) const;

  WorldModelOptions options_;
  EgoMotion ego_;
  double goal_radius_m_;
  double reward_scale_;  // metres of progress at full speed for one step
  double map_loss_weight_;
  double reward_loss_weight_;
  MapEncoder motion_encoder_{nullptr};
  MapEncoder content_encoder_{nullptr};
  ConvLstm convlstm_{nullptr};
  torch::nn::Linear embed_{nullptr};
  torch::nn::ModuleList decoder_;  // bottleneck conv, then one conv per upsampled level
  torch::nn::Conv2d output_conv_{nullptr};
  torch::Tensor copy_gain_;
  torch::nn::Sequential reward_head_{nullptr};
};
TORCH_MODULE(WorldModel);

}  // namespace socnav::modelserver
