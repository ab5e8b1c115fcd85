#include "common/nn/conv_leaky_pool3d.h"

#include <ATen/Parallel.h>
#include <torch/autograd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace socnav::common::nn {
namespace {

constexpr const char* kOpName = "ConvLeakyPool122: ";
// An argmax code is (window element: row bit << 1 | column bit) | kPositive when max > 0.
constexpr uint8_t kPositive = 4;
constexpr int64_t kTapRows = 9;   // (kd, kh) rows of a 3 x 3 x 3 kernel
constexpr int64_t kWideRow = 32;  // pooled rows at least this wide are pooled in place
constexpr int64_t kLanes = 16;    // floats per Vec16

// The sizes of one call. Backward works on one sample and group at a time in a zero-padded,
// channels-last copy [D + 2][H + 2][W + 2][group_in] of its input, where the input voxels one
// (kd, kh) kernel row reads for a conv output are 3 * group_in consecutive floats.
struct Dims {
  int64_t batch, in_channels, out_channels, groups, group_in, group_out;
  int64_t depth, height, width, out_height, out_width;

  // Floats of a padded copy, with one vector of slack for loads past the last voxel.
  int64_t PaddedFloats() const {
    return (depth + 2) * (height + 2) * (width + 2) * group_in + kLanes;
  }
  int64_t InPlane() const { return depth * height * width; }
  int64_t OutPlane() const { return depth * out_height * out_width; }
  int64_t Segment() const { return 3 * group_in; }
  // One kernel row (kd, kh) of a channel's weights: Segment() floats, zero-padded to vectors.
  int64_t RowFloats() const { return (Segment() + kLanes - 1) / kLanes * kLanes; }
  // Offset from a conv output's first kernel tap to the first tap of kernel row r = 3 kd + kh.
  int64_t TapRow(int64_t r) const {
    return ((r / 3) * (height + 2) + r % 3) * (width + 2) * group_in;
  }
  // Offset in the padded copy of input voxel (d, h, w) (each may be -1 or the size).
  int64_t Padded(int64_t d, int64_t h, int64_t w) const {
    return (((d + 1) * (height + 2) + h + 1) * (width + 2) + w + 1) * group_in;
  }
};

Dims MakeDims(c10::IntArrayRef input_sizes, int64_t out_channels, int64_t groups) {
  Dims m;
  m.batch = input_sizes[0];
  m.in_channels = input_sizes[1];
  m.out_channels = out_channels;
  m.groups = groups;
  m.group_in = m.in_channels / groups;
  m.group_out = out_channels / groups;
  m.depth = input_sizes[2];
  m.height = input_sizes[3];
  m.width = input_sizes[4];
  m.out_height = m.height / 2;
  m.out_width = m.width / 2;
  return m;
}

void Validate(const torch::Tensor& input, const torch::Tensor& weight, const torch::Tensor& bias,
              double negative_slope, int64_t groups) {
  TORCH_CHECK(groups >= 1, kOpName, "groups must be >= 1, got ", groups);
  TORCH_CHECK(input.dim() == 5 && input.size(1) % groups == 0 && input.size(1) >= 1, kOpName,
              "input must be [B, C_in, D, H, W] with C_in a multiple of groups = ", groups,
              ", got ", input.sizes());
  TORCH_CHECK(weight.dim() == 5 && weight.size(0) >= 1 && weight.size(0) % groups == 0 &&
                  weight.size(1) == input.size(1) / groups && weight.size(2) == 3 &&
                  weight.size(3) == 3 && weight.size(4) == 3,
              kOpName, "weight must be [C_out, C_in / groups = ", input.size(1) / groups,
              ", 3, 3, 3] with C_out a multiple of groups, got ", weight.sizes());
  TORCH_CHECK(bias.dim() == 1 && bias.size(0) == weight.size(0), kOpName, "bias must be [",
              weight.size(0), "] to match the weight, got ", bias.sizes());
  TORCH_CHECK(input.scalar_type() == torch::kFloat && weight.scalar_type() == torch::kFloat &&
                  bias.scalar_type() == torch::kFloat,
              kOpName, "input, weight and bias must be float32");
  TORCH_CHECK(input.size(3) >= 2 && input.size(4) >= 2, kOpName,
              "input H and W must be >= 2 for the (1, 2, 2) pool, got ", input.sizes());
  TORCH_CHECK(negative_slope >= 0.0 && negative_slope <= 1.0, kOpName,
              "negative_slope must be in [0, 1], got ", negative_slope);
}

// One output row of PoolForward from conv rows row0 and row1: as max_pool3d, a later element
// wins only if greater or NaN. Branch-free so that the compiler vectorizes it, built for
// AVX-512, AVX2 and baseline x86-64 and chosen at load time.
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void PoolRow(
    const float* __restrict row0, const float* __restrict row1, int64_t width, float slope,
    float* __restrict out, uint8_t* __restrict codes) {
  for (int64_t i = 0; i < width; ++i) {
    const float v1 = row0[2 * i + 1], v2 = row1[2 * i], v3 = row1[2 * i + 1];
    float m = row0[2 * i];
    int32_t k = 0;
    const bool take1 = v1 > m || v1 != v1;
    m = take1 ? v1 : m;
    k = take1 ? 1 : k;
    const bool take2 = v2 > m || v2 != v2;
    m = take2 ? v2 : m;
    k = take2 ? 2 : k;
    const bool take3 = v3 > m || v3 != v3;
    m = take3 ? v3 : m;
    k = take3 ? 3 : k;
    out[i] = m > 0 ? m : m * slope;
    codes[i] = static_cast<uint8_t>(m > 0 ? k | kPositive : k);
  }
}

// Max-pools conv outputs y [B, C, D, H, W] over (1, 2, 2) windows and applies LeakyReLU:
// {pooled values, argmax codes}, both [B, C, D, H / 2, W / 2].
std::array<torch::Tensor, 2> PoolForward(const torch::Tensor& y, float slope) {
  const int64_t h = y.size(3), w = y.size(4), oh = h / 2, ow = w / 2;
  const int64_t planes = y.size(0) * y.size(1) * y.size(2);
  torch::Tensor out = torch::empty({y.size(0), y.size(1), y.size(2), oh, ow}, y.options());
  torch::Tensor codes = torch::empty(out.sizes(), y.options().dtype(torch::kUInt8));
  const float* src = y.data_ptr<float>();
  float* dst = out.data_ptr<float>();
  uint8_t* code = codes.data_ptr<uint8_t>();
  at::parallel_for(0, planes, 1, [&](int64_t begin, int64_t end) {
    if (ow >= kWideRow) {
      for (int64_t p = begin; p < end; ++p) {
        for (int64_t r = 0; r < oh; ++r) {
          const float* row0 = src + (p * h + 2 * r) * w;
          PoolRow(row0, row0 + w, ow, slope, dst + (p * oh + r) * ow, code + (p * oh + r) * ow);
        }
      }
      return;
    }
    // Narrow rows would leave PoolRow mostly in its scalar tail, whose compares mispredict on
    // binary-map activations: gather a plane's even and odd rows into two contiguous blocks and
    // pool the whole plane as one row (output j = r * ow + i reads column 2j of both blocks).
    std::vector<float> even(oh * 2 * ow), odd(oh * 2 * ow);
    for (int64_t p = begin; p < end; ++p) {
      for (int64_t r = 0; r < oh; ++r) {
        const float* row0 = src + (p * h + 2 * r) * w;
        std::copy(row0, row0 + 2 * ow, even.begin() + r * 2 * ow);
        std::copy(row0 + w, row0 + w + 2 * ow, odd.begin() + r * 2 * ow);
      }
      PoolRow(even.data(), odd.data(), oh * ow, slope, dst + p * oh * ow, code + p * oh * ow);
    }
  });
  return {out, codes};
}

// Sixteen floats; GCC/Clang vector extensions lower to one AVX-512 register, two AVX or four SSE.
using Vec16 = float __attribute__((vector_size(64)));
using Mask16 = int32_t __attribute__((vector_size(64)));

// Vectors pass by reference: by value their ABI would differ between the target clones below.
__attribute__((always_inline)) inline void Load(const float* p, Vec16& v) {
  std::memcpy(&v, p, sizeof v);
}

__attribute__((always_inline)) inline void Store(float* p, const Vec16& v) {
  std::memcpy(p, &v, sizeof v);
}

// What one output channel's backward reads and writes, for one sample. Kernel rows are
// Dims::RowFloats() apart in `weight` and `weight_grad`, zero beyond the row's 3 * group_in.
struct ChannelWork {
  const float* grad;    // pooled gradients of the channel [D][H / 2][W / 2]
  const uint8_t* code;  // their argmax codes
  const float* input;   // the sample's padded channels-last input of the channel's group
  const float* weight;  // the channel's weights [kd][kh][row: kw][group_in]
  float* input_grad;    // padded channels-last input gradient of the group, or null
  float* weight_grad;   // [kd][kh][row: kw][group_in], overwritten
  double bias_grad;     // overwritten
  float slope;
  const Dims* dims;
};

// Calls fn(g, offset) for every pooled gradient of `work`: g is the gradient routed through its
// code and the activation slope to one conv output, offset the padded-input offset of that
// output's first kernel tap. Each row visits every third column, then the next third: the input
// floats (4 columns at most) that two consecutive calls touch never overlap, so one call's stores
// never stall the next call's loads.
template <typename Fn>
__attribute__((always_inline)) inline void ForEachRouted(const ChannelWork& work, Fn fn) {
  const Dims& m = *work.dims;
  for (int64_t d = 0; d < m.depth; ++d) {
    for (int64_t oh = 0; oh < m.out_height; ++oh) {
      const int64_t first = (d * m.out_height + oh) * m.out_width;
      for (int64_t phase = 0; phase < 3; ++phase) {
        for (int64_t ow = phase; ow < m.out_width; ow += 3) {
          const uint8_t code = work.code[first + ow];
          const float g = work.grad[first + ow] * ((code & kPositive) != 0 ? 1.0f : work.slope);
          fn(g, m.Padded(d - 1, 2 * oh + (code >> 1 & 1) - 1, 2 * ow + (code & 1) - 1));
        }
      }
    }
  }
}

// ChannelWork for group_in = kIn, in registers: every routed gradient's 9 kernel rows gather
// 3 * kIn input floats each into the weight gradient and scatter the weights into the input
// gradient.
template <int64_t kIn>
__attribute__((always_inline)) inline void RouteChannel(ChannelWork& work) {
  constexpr int64_t kVecs = (3 * kIn + kLanes - 1) / kLanes;
  constexpr int64_t kTail = 3 * kIn - (kVecs - 1) * kLanes;  // live lanes of a row's last vector
  const Dims& m = *work.dims;
  Mask16 tail;
  for (int64_t i = 0; i < kLanes; ++i) tail[i] = i < kTail ? -1 : 0;
  int64_t rows[kTapRows];
  for (int64_t r = 0; r < kTapRows; ++r) rows[r] = m.TapRow(r);
  Vec16 acc[kTapRows * kVecs] = {};
  const Vec16 zero = {};
  const float* __restrict input = work.input;
  const float* __restrict weight = work.weight;
  float* __restrict input_grad = work.input_grad;
  const int64_t row_floats = m.RowFloats();
  double bias_sum = 0.0;
  ForEachRouted(work, [&](float g, int64_t at) {
    bias_sum += g;
    for (int64_t r = 0; r < kTapRows; ++r) {
      for (int64_t v = 0; v < kVecs; ++v) {
        Vec16 x;
        Load(input + at + rows[r] + v * kLanes, x);
        acc[r * kVecs + v] += g * x;
      }
    }
    if (input_grad == nullptr) return;
    for (int64_t r = 0; r < kTapRows; ++r) {
      for (int64_t v = 0; v < kVecs; ++v) {
        float* gx = input_grad + at + rows[r] + v * kLanes;
        Vec16 w, sum;
        Load(weight + r * row_floats + v * kLanes, w);
        Load(gx, sum);
        const Vec16 add = g * w;
        sum += v + 1 < kVecs ? add : (tail ? add : zero);
        Store(gx, sum);
      }
    }
  });
  for (int64_t r = 0; r < kTapRows; ++r) {
    for (int64_t v = 0; v < kVecs; ++v) {
      const Vec16 a = v + 1 < kVecs ? acc[r * kVecs + v] : (tail ? acc[r * kVecs + v] : zero);
      Store(work.weight_grad + r * m.RowFloats() + v * kLanes, a);
    }
  }
  work.bias_grad = bias_sum;
}

// RouteChannel for any group_in, one float at a time.
void RouteChannelScalar(ChannelWork& work) {
  const Dims& m = *work.dims;
  const int64_t seg = m.Segment();
  std::fill(work.weight_grad, work.weight_grad + kTapRows * m.RowFloats(), 0.0f);
  double bias_sum = 0.0;
  ForEachRouted(work, [&](float g, int64_t at) {
    bias_sum += g;
    for (int64_t r = 0; r < kTapRows; ++r) {
      const int64_t row = at + m.TapRow(r);
      for (int64_t i = 0; i < seg; ++i) {
        work.weight_grad[r * m.RowFloats() + i] += g * work.input[row + i];
        if (work.input_grad != nullptr) {
          work.input_grad[row + i] += g * work.weight[r * m.RowFloats() + i];
        }
      }
    }
  });
  work.bias_grad = bias_sum;
}

// RouteChannel specialized for the common group widths, built for AVX-512, AVX2 and baseline
// x86-64 and chosen at load time.
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void
RouteChannelAnyWidth(ChannelWork& work) {
  switch (work.dims->group_in) {
    case 4:
      return RouteChannel<4>(work);
    case 8:
      return RouteChannel<8>(work);
    case 16:
      return RouteChannel<16>(work);
    default:
      return RouteChannelScalar(work);
  }
}

// Copies group `group` of one sample's input [C_in][D][H][W] into the zeroed padded copy.
void PadChannelsLast(const float* x, int64_t group, const Dims& m, float* padded) {
  std::fill(padded, padded + m.PaddedFloats(), 0.0f);
  for (int64_t c = 0; c < m.group_in; ++c) {
    const float* src = x + (group * m.group_in + c) * m.InPlane();
    for (int64_t d = 0; d < m.depth; ++d) {
      for (int64_t h = 0; h < m.height; ++h) {
        float* dst = padded + m.Padded(d, h, 0) + c;
        const float* row = src + (d * m.height + h) * m.width;
        for (int64_t w = 0; w < m.width; ++w) dst[w * m.group_in] = row[w];
      }
    }
  }
}

// Writes a padded channels-last input gradient of `group` into one sample's [C_in][D][H][W].
void UnpadChannelsLast(const float* padded, int64_t group, const Dims& m, float* x) {
  for (int64_t c = 0; c < m.group_in; ++c) {
    float* dst = x + (group * m.group_in + c) * m.InPlane();
    for (int64_t d = 0; d < m.depth; ++d) {
      for (int64_t h = 0; h < m.height; ++h) {
        const float* src = padded + m.Padded(d, h, 0) + c;
        float* row = dst + (d * m.height + h) * m.width;
        for (int64_t w = 0; w < m.width; ++w) row[w] = src[w * m.group_in];
      }
    }
  }
}

struct Gradients {
  torch::Tensor input, weight, bias;
};

// Input (if `input_grad`), weight and bias gradients from the pooled gradients and codes. Weight
// and bias sums are kept per sample and added in sample order, so they do not depend on the
// thread count.
Gradients BackwardCpu(const torch::Tensor& grad_output, const torch::Tensor& codes,
                      const torch::Tensor& input, const torch::Tensor& weight, float slope,
                      int64_t groups, bool input_grad) {
  const Dims m = MakeDims(input.sizes(), weight.size(0), groups);
  const torch::Tensor grad = grad_output.contiguous();
  const torch::Tensor x = input.contiguous();
  // [C_out][kd][kh][RowFloats: kw, group_in]: one kernel row's weights for one output channel
  // are contiguous and in the order of the padded input's floats.
  const int64_t row_floats = m.RowFloats();
  const int64_t table = kTapRows * row_floats;
  const torch::Tensor w_rows = torch::constant_pad_nd(
      weight.permute({0, 2, 3, 4, 1}).reshape({m.out_channels, kTapRows, m.Segment()}),
      {0, row_floats - m.Segment()});
  const int64_t stride = m.out_channels * (table + 1);
  std::vector<double> partial(m.batch * stride, 0.0);
  Gradients out;
  if (input_grad) out.input = torch::empty(x.sizes(), x.options());
  const float* grad_data = grad.data_ptr<float>();
  const uint8_t* code_data = codes.data_ptr<uint8_t>();
  const float* x_data = x.data_ptr<float>();
  const float* w_data = w_rows.data_ptr<float>();
  float* gx_data = input_grad ? out.input.data_ptr<float>() : nullptr;
  at::parallel_for(0, m.batch, 1, [&](int64_t begin, int64_t end) {
    std::vector<float> padded(m.PaddedFloats());
    std::vector<float> padded_grad(input_grad ? m.PaddedFloats() : 0);
    std::vector<float> weight_grad(table);
    for (int64_t s = begin; s < end; ++s) {
      double* part = partial.data() + s * stride;
      for (int64_t group = 0; group < groups; ++group) {
        PadChannelsLast(x_data + s * m.in_channels * m.InPlane(), group, m, padded.data());
        if (input_grad) std::fill(padded_grad.begin(), padded_grad.end(), 0.0f);
        for (int64_t k = 0; k < m.group_out; ++k) {
          const int64_t c = group * m.group_out + k;
          const int64_t at = (s * m.out_channels + c) * m.OutPlane();
          ChannelWork work{grad_data + at,
                           code_data + at,
                           padded.data(),
                           w_data + c * table,
                           input_grad ? padded_grad.data() : nullptr,
                           weight_grad.data(),
                           0.0,
                           slope,
                           &m};
          RouteChannelAnyWidth(work);
          for (int64_t i = 0; i < table; ++i) part[c * table + i] += weight_grad[i];
          part[m.out_channels * table + c] += work.bias_grad;
        }
        if (input_grad) {
          UnpadChannelsLast(padded_grad.data(), group, m,
                            gx_data + s * m.in_channels * m.InPlane());
        }
      }
    }
  });
  std::vector<double> total(stride, 0.0);
  for (int64_t s = 0; s < m.batch; ++s) {
    for (int64_t i = 0; i < stride; ++i) total[i] += partial[s * stride + i];
  }
  torch::Tensor gw = torch::empty({m.out_channels, kTapRows, row_floats}, weight.options());
  out.bias = torch::empty({m.out_channels}, weight.options());
  std::copy(total.begin(), total.begin() + m.out_channels * table, gw.data_ptr<float>());
  std::copy(total.begin() + m.out_channels * table, total.end(), out.bias.data_ptr<float>());
  out.weight = gw.narrow(2, 0, m.Segment())
                   .reshape({m.out_channels, 3, 3, 3, m.group_in})
                   .permute({0, 4, 1, 2, 3})
                   .contiguous();
  return out;
}

class ConvLeakyPoolFunction : public torch::autograd::Function<ConvLeakyPoolFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& input,
                               const torch::Tensor& weight, const torch::Tensor& bias,
                               double negative_slope, int64_t groups) {
    const torch::Tensor y = torch::conv3d(input, weight, bias, 1, 1, 1, groups).contiguous();
    auto [out, codes] = PoolForward(y, static_cast<float>(negative_slope));
    ctx->save_for_backward({input, weight, codes});
    ctx->saved_data["slope"] = negative_slope;
    ctx->saved_data["groups"] = groups;
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const torch::autograd::variable_list saved = ctx->get_saved_variables();
    Gradients g = BackwardCpu(grad_outputs[0], saved[2], saved[0], saved[1],
                              static_cast<float>(ctx->saved_data["slope"].toDouble()),
                              ctx->saved_data["groups"].toInt(), ctx->needs_input_grad(0));
    return {g.input, g.weight, g.bias, torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor ConvLeakyPool122(const torch::Tensor& input, const torch::Tensor& weight,
                               const torch::Tensor& bias, double negative_slope, int64_t groups) {
  Validate(input, weight, bias, negative_slope, groups);
  if (!input.device().is_cpu()) {
    return torch::leaky_relu(torch::max_pool3d(torch::conv3d(input, weight, bias, 1, 1, 1, groups),
                                               {1, 2, 2}, {1, 2, 2}),
                             negative_slope);
  }
  return ConvLeakyPoolFunction::apply(input, weight, bias, negative_slope, groups);
}

}  // namespace socnav::common::nn
