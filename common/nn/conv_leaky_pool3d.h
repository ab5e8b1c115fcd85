#pragma once
// Blocks 2.. of the 3D-CNN trunk, Conv3d(k3, pad 1, groups) -> LeakyReLU -> MaxPool3d((1, 2, 2)),
// as one CPU autograd op. The forward runs LibTorch's conv3d and one pooling pass that keeps a
// one-byte argmax code per output; the backward uses that only one conv output in four gets a
// gradient: weight, bias and input gradients are gathered and scattered from those voxels alone,
// a quarter of the multiply-adds of the dense conv backward.

#include <torch/types.h>

#include <cstdint>

namespace socnav::common::nn {

// leaky_relu(max_pool3d(conv3d(input, weight, bias, 1, 1, 1, groups), {1, 2, 2}, {1, 2, 2}),
// negative_slope) (equal to pooling after the activation, which is monotone) for input
// [B, C_in, D, H, W], weight [C_out, C_in / groups, 3, 3, 3], bias [C_out], float32; output
// [B, C_out, D, H / 2, W / 2] (floor, as max_pool3d). The first of equal maxima wins and NaNs
// propagate, as in max_pool3d; gradients equal those of the composition. On devices other than
// the CPU it runs the composition. Throws c10::Error on bad shapes or dtypes or a slope outside
// [0, 1].
torch::Tensor ConvLeakyPool122(const torch::Tensor& input, const torch::Tensor& weight,
                               const torch::Tensor& bias, double negative_slope, int64_t groups);

}  // namespace socnav::common::nn
