#pragma once
// The first block of the 3D-CNN trunk, Conv3d(1 -> C, k3, pad 1) -> LeakyReLU -> MaxPool3d, as one
// fused CPU operator that exploits sparse obstacle maps: the conv is a scatter of each set
// voxel's 27 weights into a cached tile, bias, activation and pooling are applied in that tile,
// and only the pooled output (plus a one-byte argmax code per output) reaches memory.

#include <torch/nn/cloneable.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include <array>
#include <cstdint>
#include <ostream>

namespace socnav::common::nn {

// max_pool3d(leaky_relu(conv3d(input, weight, bias, stride 1, padding 1), negative_slope), pool,
// pool) for input [B, 1, D, H, W], weight [C, 1, 3, 3, 3], bias [C], all float32 on one device;
// output [B, C, D / pool[0], H / pool[1], W / pool[2]] with floor division as in max_pool3d
// (trailing planes, rows and columns that fill no whole window are dropped), the first of equal
// maxima winning as in max_pool3d. On CPU it is a custom autograd op whose cost grows with the
// number of nonzero input voxels: it is exact for any finite input values but fast only for
// sparse (e.g. binary obstacle-map) inputs; NaNs are not propagated as max_pool3d would. Gradients
// flow to weight and bias only; an input that requires grad is an error. Requires
// 0 <= negative_slope <= 1 and pool[0] * pool[1] * pool[2] <= 128. On other devices it runs the
// dense composition. Throws c10::Error on bad shapes, dtypes, devices, slopes or pools.
torch::Tensor SparseBinaryConv3dLeakyPool(const torch::Tensor& input, const torch::Tensor& weight,
                                          const torch::Tensor& bias, double negative_slope,
                                          std::array<int64_t, 3> pool);

struct SparseConvLeakyPool3dOptions {
  explicit SparseConvLeakyPool3dOptions(int64_t out_channels) : out_channels_(out_channels) {}
  TORCH_ARG(int64_t, out_channels);
  TORCH_ARG(double, negative_slope) = 0.01;
  TORCH_ARG(torch::ExpandingArray<3>, pool) = 2;
};

// Drop-in for Conv3d(1, C, 3, padding 1) -> LeakyReLU -> MaxPool3d(pool, pool) with its
// parameters in a Conv3d submodule `conv` (`conv.weight` [C, 1, 3, 3, 3], `conv.bias` [C], Conv3d's
// initialization), so dense and sparse blocks share state dicts.
class SparseConvLeakyPool3dImpl : public torch::nn::Cloneable<SparseConvLeakyPool3dImpl> {
 public:
  explicit SparseConvLeakyPool3dImpl(SparseConvLeakyPool3dOptions options);

  // (Re)creates `conv` with Conv3d's initialization.
  void reset() override;

  // [B, 1, D, H, W] -> [B, C, D / pool[0], H / pool[1], W / pool[2]] by
  // SparseBinaryConv3dLeakyPool.
  torch::Tensor forward(const torch::Tensor& input);

  // Prints the module with its options.
  void pretty_print(std::ostream& stream) const override;

  SparseConvLeakyPool3dOptions options;
  torch::nn::Conv3d conv{nullptr};
};
TORCH_MODULE(SparseConvLeakyPool3d);

}  // namespace socnav::common::nn
