#pragma once
// The reference implementation's world-model network (the "seed": the paper's published code,
// its transition_model.py Generator; world_model.architecture SEED), layer for layer at G =
// encoder_channels[0] (the seed: G 16, channels 16, 32, 64, ConvLSTM 64): 3.6 GFLOP per sample at
// 80 × 160.
//   motion  : per difference map, a 3-conv sigmoid mask times the map, then one 3×3 conv per
//             level with 2×2 max-pooling between levels and after the last; the frames-1 maps
//             go through in one batched pass;
//   ConvLSTM: input masked by a 2-conv sigmoid mask, 3×3 gates over [input, hidden], forget
//             bias 1, zero initial state;
//   content : the newest map (as 2·m − 1) through 2, 2, …, 3 convs per level, pooled;
//   combine : [ConvLSTM hidden, content] → 3 convs;
//   skips   : per level, 2 convs over [motion level (last difference), content level];
//   decoder : per level, unpool (value at the top-left of each 2×2, zeros elsewhere) + skip,
//             then 3 (coarsest) or 2 convs, tanh at the end → (x + 1)/2, warped by the computed
//             ego motion;
//   reward  : 4 stride-2 4×4 convs over the warped map + FC of the goal's distance change and
//             bearing (sin, cos) before and after → 3 FC.
// Kept equal in function, not in form: the seed's stride-1 ConvTranspose2d layers are Conv2d
// here (the same map with the kernel flipped and transposed); the ConvLSTM's gate conv is split
// into an input part run once for all steps and a hidden part skipped at the first step (zero
// state); the reward head's dropout is left out (rollouts are deterministic). LeakyReLU slope
// 0.01 and the Kaiming-uniform (a = 0.2) init with bias 0.001, as the seed.

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "modelserver/map_net.h"

namespace socnav::modelserver {

class ReferenceMapNet : public MapNet {
 public:
  // Throws std::invalid_argument unless rows and cols divide by 2^levels and by 16.
  ReferenceMapNet(const WorldModelOptions& options, const MapNetTask& task);

  WorldModelOutput Predict(const torch::Tensor& stack, const WorldModelInput& in,
                           const EgoBatch& ego) override;
  double FlopsPerSample() const override;
  // As many samples as keep the largest activation (the motion mask's G channels over
  // frames-1 full-size maps per sample) within 32 MiB: 4 at the seed's sizes. Measured, batch
  // 256, 2 threads: 37.5 imagined transitions/s in chunks of 4, 18.0 in chunks of 8.
  int64_t PredictChunk() const override;

 private:
  // 3×3 convs widths[0] → widths[1] → …, each followed by a LeakyReLU (the last one only when
  // activate_last).
  static torch::nn::Sequential Convs(const std::vector<int64_t>& widths, bool activate_last = true);
  torch::Tensor Reward(const torch::Tensor& next_map, const WorldModelInput& in,
                       const EgoBatch& ego);

  WorldModelOptions options_;
  MapNetTask task_;
  int64_t reward_width_;  // the seed's fc_features: 3·G
  torch::nn::Sequential motion_mask_{nullptr};
  torch::nn::ModuleList motion_levels_;  // one conv each
  torch::nn::Sequential lstm_mask_{nullptr};
  torch::nn::Conv2d lstm_input_{nullptr};
  torch::nn::Conv2d lstm_hidden_{nullptr};
  torch::nn::ModuleList content_levels_;
  torch::nn::Sequential combine_{nullptr};
  torch::nn::ModuleList skips_;           // finest first
  torch::nn::ModuleList decoder_levels_;  // finest first; the finest ends in one output channel
  torch::nn::Sequential reward_convs_{nullptr};
  torch::nn::Linear reward_map_{nullptr};
  torch::nn::Linear reward_distance_{nullptr};
  torch::nn::Linear reward_bearing_{nullptr};
  torch::nn::Sequential reward_out_{nullptr};
};

}  // namespace socnav::modelserver
