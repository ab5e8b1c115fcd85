#include "common/nn/sparse_conv3d.h"

#include <ATen/Parallel.h>
#include <torch/autograd.h>

#include <algorithm>
#include <cstring>
#include <utility>
#include <vector>

namespace socnav::common::nn {
namespace {

// Four channels of one conv output; GCC/Clang vector extensions lower to SSE2 or NEON.
using Vec4 = float __attribute__((vector_size(16)));
using Mask4 = int32_t __attribute__((vector_size(16)));
constexpr int64_t kLanes = 4;
// An argmax code is (window element << 1) | (pre-activation > 0) in one byte.
constexpr int64_t kMaxPoolVolume = 128;
constexpr const char* kOpName = "SparseBinaryConv3dLeakyPool: ";

Vec4 Load(const float* p) {
  Vec4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

void Store(float* p, Vec4 v) { std::memcpy(p, &v, sizeof v); }

// The sizes of one call. The conv outputs of one pooled depth plane (a slab of pool[0] conv
// planes) live in a tile [pool[0]][H + 2][W + 2][lanes], channels last and padded to a multiple of
// kLanes; its one-voxel border absorbs the writes that fall outside the volume.
struct Geometry {
  int64_t batch, channels, lanes;
  int64_t depth, height, width;
  std::array<int64_t, 3> pool;
  int64_t out_depth, out_height, out_width;
  std::vector<int64_t> window;  // tile offsets of the pool window's elements, max_pool3d order

  int64_t InVolume() const { return depth * height * width; }
  int64_t OutPlane() const { return out_depth * out_height * out_width; }
  int64_t TileFloats() const { return pool[0] * (height + 2) * (width + 2) * lanes; }
  // Offset of conv output (slab plane td, row h, column w); h and w may be -1 or the size.
  int64_t TileOffset(int64_t td, int64_t h, int64_t w) const {
    return ((td * (height + 2) + h + 1) * (width + 2) + w + 1) * lanes;
  }
  // One (kd, kh) row of the weight table: three output columns of `lanes` channels.
  int64_t RowFloats() const { return 3 * lanes; }
  int64_t TableFloats() const { return 9 * RowFloats(); }
};

Geometry MakeGeometry(c10::IntArrayRef input_sizes, int64_t channels, std::array<int64_t, 3> pool) {
  Geometry g;
  g.batch = input_sizes[0];
  g.channels = channels;
  g.lanes = (channels + kLanes - 1) / kLanes * kLanes;
  g.depth = input_sizes[2];
  g.height = input_sizes[3];
  g.width = input_sizes[4];
  g.pool = pool;
  g.out_depth = g.depth / pool[0];
  g.out_height = g.height / pool[1];
  g.out_width = g.width / pool[2];
  for (int64_t ed = 0; ed < pool[0]; ++ed) {
    for (int64_t eh = 0; eh < pool[1]; ++eh) {
      for (int64_t ew = 0; ew < pool[2]; ++ew) {
        g.window.push_back(g.TileOffset(ed, eh, ew) - g.TileOffset(0, 0, 0));
      }
    }
  }
  return g;
}

void Validate(const torch::Tensor& input, const torch::Tensor& weight, const torch::Tensor& bias,
              double negative_slope, std::array<int64_t, 3> pool) {
  TORCH_CHECK(input.dim() == 5 && input.size(1) == 1, kOpName,
              "input must be [B, 1, D, H, W], got ", input.sizes());
  TORCH_CHECK(weight.dim() == 5 && weight.size(0) >= 1 && weight.size(1) == 1 &&
                  weight.size(2) == 3 && weight.size(3) == 3 && weight.size(4) == 3,
              kOpName, "weight must be [C, 1, 3, 3, 3] (one input channel, kernel 3), got ",
              weight.sizes());
  TORCH_CHECK(bias.dim() == 1 && bias.size(0) == weight.size(0), kOpName, "bias must be [",
              weight.size(0), "] to match the weight, got ", bias.sizes());
  TORCH_CHECK(input.scalar_type() == torch::kFloat && weight.scalar_type() == torch::kFloat &&
                  bias.scalar_type() == torch::kFloat,
              kOpName, "input, weight and bias must be float32, got ", input.scalar_type(), ", ",
              weight.scalar_type(), " and ", bias.scalar_type());
  TORCH_CHECK(input.device() == weight.device() && input.device() == bias.device(), kOpName,
              "input, weight and bias must be on one device, got ", input.device(), ", ",
              weight.device(), " and ", bias.device());
  TORCH_CHECK(!input.requires_grad(), kOpName,
              "the input must not require grad (gradients flow to weight and bias only); pass "
              "input.detach()");
  TORCH_CHECK(negative_slope >= 0.0 && negative_slope <= 1.0, kOpName,
              "negative_slope must be in [0, 1], got ", negative_slope);
  TORCH_CHECK(
      pool[0] >= 1 && pool[1] >= 1 && pool[2] >= 1 && pool[0] * pool[1] * pool[2] <= kMaxPoolVolume,
      kOpName, "pool must be positive with at most ", kMaxPoolVolume, " elements per window, got ",
      c10::IntArrayRef(pool));
  TORCH_CHECK(input.size(2) >= pool[0] && input.size(3) >= pool[1] && input.size(4) >= pool[2],
              kOpName, "input [D, H, W] = ", input.sizes().slice(2), " is smaller than the pool ",
              c10::IntArrayRef(pool));
}

// Appends the nonzero voxels of row (d, h), columns [w0, w1), to coords and values.
void CollectRow(const float* row, int64_t d, int64_t h, int64_t w0, int64_t w1,
                std::vector<int32_t>* coords, std::vector<float>* values) {
  for (int64_t w = w0; w < w1; ++w) {
    if (row[w] == 0.0f) continue;
    coords->insert(coords->end(),
                   {static_cast<int32_t>(d), static_cast<int32_t>(h), static_cast<int32_t>(w)});
    values->push_back(row[w]);
  }
}

// The nonzero voxels of one sample in (d, h, w) order: coordinates (d, h, w) and values. Runs of
// 16 zeros (all bits clear) are skipped with one test.
void GatherVoxels(const float* x, const Geometry& g, std::vector<int32_t>* coords,
                  std::vector<float>* values) {
  constexpr int64_t kChunk = 16;
  coords->clear();
  values->clear();
  for (int64_t d = 0; d < g.depth; ++d) {
    for (int64_t h = 0; h < g.height; ++h) {
      const float* row = x + (d * g.height + h) * g.width;
      int64_t w0 = 0;
      for (; w0 + kChunk <= g.width; w0 += kChunk) {
        uint32_t bits[kChunk];
        std::memcpy(bits, row + w0, sizeof bits);
        uint32_t any = 0;
        for (int64_t i = 0; i < kChunk; ++i) any |= bits[i];
        if (any != 0) CollectRow(row, d, h, w0, w0 + kChunk, coords, values);
      }
      CollectRow(row, d, h, w0, g.width, coords, values);
    }
  }
}

// Index of the first of `n` depth-sorted voxels with depth >= d.
int64_t FirstAtDepth(const int32_t* coords, int64_t n, int64_t d) {
  int64_t lo = 0;
  int64_t hi = n;
  while (lo < hi) {
    const int64_t mid = (lo + hi) / 2;
    if (coords[3 * mid] < d) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return lo;
}

// Calls fn(value, tile offset, table offset) for every (voxel, kd, kh) that feeds slab `od`: the
// voxel's weights for that (kd, kh) row reach three adjacent conv outputs starting at the tile
// offset, whose weights lie at the table offset.
template <typename Fn>
void ForEachTapRow(const int32_t* coords, const float* values, int64_t n, int64_t od,
                   const Geometry& g, Fn fn) {
  const int64_t d0 = od * g.pool[0];
  const int64_t end = FirstAtDepth(coords, n, d0 + g.pool[0] + 1);
  for (int64_t i = FirstAtDepth(coords, n, d0 - 1); i < end; ++i) {
    const int64_t d = coords[3 * i];
    const int64_t h = coords[3 * i + 1];
    const int64_t w = coords[3 * i + 2];
    for (int64_t kd = 0; kd < 3; ++kd) {
      const int64_t td = d - kd + 1 - d0;
      if (td < 0 || td >= g.pool[0]) continue;
      for (int64_t kh = 0; kh < 3; ++kh) {
        fn(values[i], g.TileOffset(td, h - kh + 1, w - 1), (kd * 3 + kh) * g.RowFloats());
      }
    }
  }
}

// The weights as table[kd][kh][j][lane] for output column w - 1 + j of a voxel at column w
// (kw = 2 - j); padded lanes are zero.
std::vector<float> WeightTable(const torch::Tensor& weight, const Geometry& g) {
  const torch::Tensor w = weight.contiguous();
  const float* src = w.data_ptr<float>();
  std::vector<float> table(g.TableFloats(), 0.0f);
  for (int64_t c = 0; c < g.channels; ++c) {
    for (int64_t k = 0; k < 27; ++k) {
      const int64_t kd = k / 9;
      const int64_t kh = k / 3 % 3;
      const int64_t kw = k % 3;
      table[(kd * 3 + kh) * g.RowFloats() + (2 - kw) * g.lanes + c] = src[c * 27 + k];
    }
  }
  return table;
}

Vec4 Max(Vec4 a, Vec4 b) { return a > b ? a : b; }

// Bias, LeakyReLU and max-pool of the conv outputs of slab `od` in `tile`: writes the pooled
// values and argmax codes of one sample ([C][out_depth][out_height][out_width] each). As in
// max_pool3d the first of equal maxima wins. With 0 <= slope <= 1, LeakyReLU is max(z, slope z)
// and keeps the sign of z, so the winner's sign gives the code's low bit. kVolume is the pool
// window's size when known at compile time, else 0.
template <int64_t kVolume>
void PoolSlab(const float* tile, int64_t od, const float* bias, float slope, const Geometry& g,
              float* out, uint8_t* codes) {
  const int64_t volume = kVolume > 0 ? kVolume : static_cast<int64_t>(g.window.size());
  int64_t window[kMaxPoolVolume];
  std::copy(g.window.begin(), g.window.end(), window);
  const Vec4 zero = {};
  const int64_t plane = g.OutPlane();
  for (int64_t oh = 0; oh < g.out_height; ++oh) {
    for (int64_t ow = 0; ow < g.out_width; ++ow) {
      const float* base = tile + g.TileOffset(0, oh * g.pool[1], ow * g.pool[2]);
      const int64_t o = (od * g.out_height + oh) * g.out_width + ow;
      for (int64_t l = 0; l < g.lanes; l += kLanes) {
        const Vec4 b = Load(bias + l);
        const Vec4 z0 = Load(base + window[0] + l) + b;
        Vec4 best = Max(z0, z0 * slope);
        Vec4 index = zero;  // window element of `best`, as a float
        for (int64_t e = 1; e < volume; ++e) {
          const Vec4 z = Load(base + window[e] + l) + b;
          const Vec4 y = Max(z, z * slope);
          const Mask4 take = y > best;
          best = Max(best, y);
          index = Max(index, take ? zero + static_cast<float>(e) : zero);
        }
        for (int64_t k = 0; k < kLanes && l + k < g.channels; ++k) {
          out[(l + k) * plane + o] = best[k];
          codes[(l + k) * plane + o] =
              static_cast<uint8_t>((static_cast<int>(index[k]) << 1) | (best[k] > 0.0f ? 1 : 0));
        }
      }
    }
  }
}

// Routes the pooled gradients of slab `od` through the argmax codes and the LeakyReLU slope to
// their conv outputs in the (zeroed) `tile`, and adds them to bias_grad [C].
void RouteSlab(const float* grad, const uint8_t* codes, int64_t od, float slope, const Geometry& g,
               float* tile, double* bias_grad) {
  for (int64_t c = 0; c < g.channels; ++c) {
    double sum = 0.0;
    for (int64_t oh = 0; oh < g.out_height; ++oh) {
      float* base = tile + g.TileOffset(0, oh * g.pool[1], 0) + c;
      const int64_t row = (c * g.out_depth + od) * g.out_height * g.out_width + oh * g.out_width;
      for (int64_t ow = 0; ow < g.out_width; ++ow) {
        const uint8_t code = codes[row + ow];
        const float routed = grad[row + ow] * ((code & 1) != 0 ? 1.0f : slope);
        base[ow * g.pool[2] * g.lanes + g.window[code >> 1]] = routed;
        sum += routed;
      }
    }
    bias_grad[c] += sum;
  }
}

// What the forward pass keeps for the backward pass.
struct ForwardResult {
  torch::Tensor output;   // [B, C, out_depth, out_height, out_width] float
  torch::Tensor codes;    // same shape, uint8 argmax codes
  torch::Tensor coords;   // [N, 3] int32 (d, h, w) of the nonzero voxels, by sample
  torch::Tensor values;   // [N] float
  torch::Tensor offsets;  // [B + 1] int64: sample b owns voxels offsets[b] .. offsets[b + 1]
};

ForwardResult ForwardCpu(const torch::Tensor& input, const torch::Tensor& weight,
                         const torch::Tensor& bias, float slope, const Geometry& g) {
  const torch::Tensor x = input.contiguous();
  const std::vector<float> table = WeightTable(weight, g);
  std::vector<float> bias_lanes(g.lanes, 0.0f);
  const torch::Tensor b = bias.contiguous();
  std::copy(b.data_ptr<float>(), b.data_ptr<float>() + g.channels, bias_lanes.begin());

  ForwardResult r;
  const std::vector<int64_t> out_sizes = {g.batch, g.channels, g.out_depth, g.out_height,
                                          g.out_width};
  r.output = torch::empty(out_sizes, x.options());
  r.codes = torch::empty(out_sizes, x.options().dtype(torch::kUInt8));
  const float* x_data = x.data_ptr<float>();
  float* out_data = r.output.data_ptr<float>();
  uint8_t* code_data = r.codes.data_ptr<uint8_t>();
  const int64_t sample_out = g.channels * g.OutPlane();
  std::vector<std::vector<int32_t>> coords(g.batch);
  std::vector<std::vector<float>> values(g.batch);
  at::parallel_for(0, g.batch, 1, [&](int64_t begin, int64_t end) {
    std::vector<float> tile(g.TileFloats(), 0.0f);
    for (int64_t s = begin; s < end; ++s) {
      GatherVoxels(x_data + s * g.InVolume(), g, &coords[s], &values[s]);
      const int64_t n = static_cast<int64_t>(values[s].size());
      for (int64_t od = 0; od < g.out_depth; ++od) {
        ForEachTapRow(coords[s].data(), values[s].data(), n, od, g,
                      [&](float v, int64_t t, int64_t w) {
                        for (int64_t k = 0; k < g.RowFloats(); k += kLanes) {
                          Store(&tile[t + k], Load(&tile[t + k]) + v * Load(&table[w + k]));
                        }
                      });
        if (g.window.size() == 8) {
          PoolSlab<8>(tile.data(), od, bias_lanes.data(), slope, g, out_data + s * sample_out,
                      code_data + s * sample_out);
        } else {
          PoolSlab<0>(tile.data(), od, bias_lanes.data(), slope, g, out_data + s * sample_out,
                      code_data + s * sample_out);
        }
        std::fill(tile.begin(), tile.end(), 0.0f);
      }
    }
  });

  std::vector<int64_t> offsets(g.batch + 1, 0);
  for (int64_t s = 0; s < g.batch; ++s) {
    offsets[s + 1] = offsets[s] + static_cast<int64_t>(values[s].size());
  }
  r.offsets = torch::tensor(offsets, torch::kLong);
  r.coords = torch::empty({offsets.back(), 3}, torch::kInt);
  r.values = torch::empty({offsets.back()}, torch::kFloat);
  int32_t* coord_data = r.coords.data_ptr<int32_t>();
  float* value_data = r.values.data_ptr<float>();
  at::parallel_for(0, g.batch, 1, [&](int64_t begin, int64_t end) {
    for (int64_t s = begin; s < end; ++s) {
      std::copy(coords[s].begin(), coords[s].end(), coord_data + 3 * offsets[s]);
      std::copy(values[s].begin(), values[s].end(), value_data + offsets[s]);
    }
  });
  return r;
}

// Gradients for weight [C, 1, 3, 3, 3] and bias [C]: dW[c, k] is the sum over argmax outputs p
// of routed grad[c, p] * x[p + k - 1], gathered from each nonzero voxel's 27 outputs.
std::pair<torch::Tensor, torch::Tensor> BackwardCpu(const torch::Tensor& grad_output,
                                                    const ForwardResult& saved, float slope,
                                                    const Geometry& g) {
  const torch::Tensor grad = grad_output.contiguous();
  const float* grad_data = grad.data_ptr<float>();
  const uint8_t* code_data = saved.codes.data_ptr<uint8_t>();
  const int32_t* coord_data = saved.coords.data_ptr<int32_t>();
  const float* value_data = saved.values.data_ptr<float>();
  const int64_t* offsets = saved.offsets.data_ptr<int64_t>();
  const int64_t sample_out = g.channels * g.OutPlane();
  // Per-sample partial sums (weight table, then bias), added in sample order at the end so the
  // result does not depend on the thread count.
  const int64_t stride = g.TableFloats() + g.channels;
  std::vector<double> partial(g.batch * stride, 0.0);
  at::parallel_for(0, g.batch, 1, [&](int64_t begin, int64_t end) {
    std::vector<float> tile(g.TileFloats(), 0.0f);
    std::vector<float> acc(g.TableFloats());
    for (int64_t s = begin; s < end; ++s) {
      double* part = partial.data() + s * stride;
      const int64_t first = offsets[s];
      const int64_t n = offsets[s + 1] - first;
      for (int64_t od = 0; od < g.out_depth; ++od) {
        RouteSlab(grad_data + s * sample_out, code_data + s * sample_out, od, slope, g, tile.data(),
                  part + g.TableFloats());
        std::fill(acc.begin(), acc.end(), 0.0f);
        ForEachTapRow(coord_data + 3 * first, value_data + first, n, od, g,
                      [&](float v, int64_t t, int64_t w) {
                        for (int64_t k = 0; k < g.RowFloats(); k += kLanes) {
                          Store(&acc[w + k], Load(&acc[w + k]) + v * Load(&tile[t + k]));
                        }
                      });
        for (int64_t i = 0; i < g.TableFloats(); ++i) part[i] += acc[i];
        std::fill(tile.begin(), tile.end(), 0.0f);
      }
    }
  });

  std::vector<double> total(stride, 0.0);
  for (int64_t s = 0; s < g.batch; ++s) {
    for (int64_t i = 0; i < stride; ++i) total[i] += partial[s * stride + i];
  }
  torch::Tensor grad_weight = torch::empty({g.channels, 1, 3, 3, 3}, torch::kFloat);
  torch::Tensor grad_bias = torch::empty({g.channels}, torch::kFloat);
  float* gw = grad_weight.data_ptr<float>();
  for (int64_t c = 0; c < g.channels; ++c) {
    for (int64_t k = 0; k < 27; ++k) {
      const int64_t kd = k / 9;
      const int64_t kh = k / 3 % 3;
      const int64_t kw = k % 3;
      gw[c * 27 + k] =
          static_cast<float>(total[(kd * 3 + kh) * g.RowFloats() + (2 - kw) * g.lanes + c]);
    }
    grad_bias[c] = static_cast<float>(total[g.TableFloats() + c]);
  }
  return {grad_weight, grad_bias};
}

class SparseConvFunction : public torch::autograd::Function<SparseConvFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& input,
                               const torch::Tensor& weight, const torch::Tensor& bias,
                               double negative_slope, std::array<int64_t, 3> pool) {
    const Geometry g = MakeGeometry(input.sizes(), weight.size(0), pool);
    ForwardResult r = ForwardCpu(input, weight, bias, static_cast<float>(negative_slope), g);
    ctx->save_for_backward({r.codes, r.coords, r.values, r.offsets});
    ctx->saved_data["slope"] = negative_slope;
    ctx->saved_data["input_sizes"] = input.sizes().vec();
    ctx->saved_data["pool"] = std::vector<int64_t>(pool.begin(), pool.end());
    return r.output;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const torch::autograd::variable_list saved = ctx->get_saved_variables();
    ForwardResult r;
    r.codes = saved[0];
    r.coords = saved[1];
    r.values = saved[2];
    r.offsets = saved[3];
    const std::vector<int64_t> pool = ctx->saved_data["pool"].toIntVector();
    const Geometry g = MakeGeometry(ctx->saved_data["input_sizes"].toIntVector(), r.codes.size(1),
                                    {pool[0], pool[1], pool[2]});
    auto [grad_weight, grad_bias] =
        BackwardCpu(grad_outputs[0], r, static_cast<float>(ctx->saved_data["slope"].toDouble()), g);
    return {torch::Tensor(), grad_weight, grad_bias, torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor SparseBinaryConv3dLeakyPool(const torch::Tensor& input, const torch::Tensor& weight,
                                          const torch::Tensor& bias, double negative_slope,
                                          std::array<int64_t, 3> pool) {
  Validate(input, weight, bias, negative_slope, pool);
  if (!input.device().is_cpu()) {
    return torch::max_pool3d(
        torch::leaky_relu(torch::conv3d(input, weight, bias, {1, 1, 1}, {1, 1, 1}), negative_slope),
        pool, pool);
  }
  return SparseConvFunction::apply(input, weight, bias, negative_slope, pool);
}

SparseConvLeakyPool3dImpl::SparseConvLeakyPool3dImpl(SparseConvLeakyPool3dOptions options)
    : options(std::move(options)) {
  reset();
}

void SparseConvLeakyPool3dImpl::reset() {
  conv = register_module(
      "conv", torch::nn::Conv3d(torch::nn::Conv3dOptions(1, options.out_channels(), 3).padding(1)));
}

torch::Tensor SparseConvLeakyPool3dImpl::forward(const torch::Tensor& input) {
  const std::array<int64_t, 3>& pool = *options.pool();
  return SparseBinaryConv3dLeakyPool(input, conv->weight, conv->bias, options.negative_slope(),
                                     pool);
}

void SparseConvLeakyPool3dImpl::pretty_print(std::ostream& stream) const {
  stream << "socnav::common::nn::SparseConvLeakyPool3d(1, " << options.out_channels()
         << ", kernel_size=[3, 3, 3], padding=[1, 1, 1], negative_slope="
         << options.negative_slope() << ", pool=" << options.pool() << ")";
}

}  // namespace socnav::common::nn
