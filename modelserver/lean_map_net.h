#pragma once
// Our world-model network (world_model.architecture LEAN; L = number of encoder levels,
// default channels 16, 32, 64):
//   motion  : the frames-1 differences of adjacent maps, batched as one [B·(F-1)] pass through
//             space-to-depth ×2 then L stride-1/2/2… 3×3 convs → ConvLSTM (3×3 recurrent,
//             1×1 input) over the steps at 1/2^L resolution (10 × 20 for 80 × 160);
//   content : the newest map through an encoder of the same shape (its levels are the skips);
//   decoder : [content, ConvLSTM state, FC embedding of action/velocity/goal broadcast over
//             space] → 3×3 convs, nearest ×2 upsampling with the content skips → 4 sub-pixel
//             logits per 2×2 cell (with the space-to-depth newest map) → pixel shuffle, plus
//             copy_gain·(2·newest - 1) (a learned scalar, 4 at first, so the model starts as
//             "the scene does not change" and learns the change) → sigmoid: the next map in
//             the *current* frame, which the computed ego motion warps into the next frame;
//   reward  : 2×4 max-pooled bottleneck features + kinematic goal/velocity change → FC → scalar.

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "modelserver/map_net.h"

namespace socnav::modelserver {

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

class LeanMapNet : public MapNet {
 public:
  // Throws std::invalid_argument unless rows and cols divide by 2^levels.
  LeanMapNet(const WorldModelOptions& options, const MapNetTask& task);

  WorldModelOutput Predict(const torch::Tensor& stack, const WorldModelInput& in,
                           const EgoBatch& ego) override;
  double FlopsPerSample() const override;
  // 32: the motion branch holds frames-1 maps per sample at half resolution, and whole rollout
  // batches (256) would spill the caches.
  int64_t PredictChunk() const override { return 32; }

 private:
  torch::Tensor RewardFeatures(const EgoBatch& ego, const torch::Tensor& action) const;

  WorldModelOptions options_;
  MapNetTask task_;
  MapEncoder motion_encoder_{nullptr};
  MapEncoder content_encoder_{nullptr};
  ConvLstm convlstm_{nullptr};
  torch::nn::Linear embed_{nullptr};
  torch::nn::ModuleList decoder_;  // bottleneck conv, then one conv per upsampled level
  torch::nn::Conv2d output_conv_{nullptr};
  torch::Tensor copy_gain_;
  torch::nn::Sequential reward_head_{nullptr};
};

}  // namespace socnav::modelserver
