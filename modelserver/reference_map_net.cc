#include "modelserver/reference_map_net.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace socnav::modelserver {
namespace {

namespace F = torch::nn::functional;
namespace init = torch::nn::init;

constexpr double kReferenceSlope = 0.01;  // nn.LeakyReLU()'s default, which the seed uses
constexpr double kForgetBias = 1.0;       // the seed's ConvLstmCell forget_bias
constexpr double kInitSlope = 0.2;        // the seed's weights_init: kaiming_uniform_(a = 0.2)
constexpr double kInitBias = 0.001;       // and constant_(bias, 0.001)
constexpr int64_t kRewardConvs = 4;  // stride-2 4×4 convs of the reward head: 1→2→4→8→16
constexpr int64_t kRewardChannels = 16;  // channels after the last of them
constexpr int64_t kPredictActivationBytes = int64_t{32} << 20;

torch::nn::Conv2d Conv3x3(int64_t in, int64_t out, bool bias = true) {
  return torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 3).padding(1).bias(bias));
}

torch::nn::LeakyReLU Leaky() {
  return torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(kReferenceSlope));
}

torch::Tensor LeakyRelu(const torch::Tensor& x) {
  return F::leaky_relu(x, F::LeakyReLUFuncOptions().negative_slope(kReferenceSlope));
}

torch::Tensor Pool2(const torch::Tensor& x) { return F::max_pool2d(x, F::MaxPool2dFuncOptions(2)); }

// The seed's Unpooling(x) + skip: its unpooling puts each value of x at the top-left of its 2×2
// cell and zeros elsewhere, so the sum is skip with x added at those pixels (skip's layout kept).
torch::Tensor AddUnpooled(const torch::Tensor& skip, const torch::Tensor& x) {
  torch::Tensor sum = skip.clone();
  sum.slice(2, 0, sum.size(2), 2).slice(3, 0, sum.size(3), 2).add_(x);
  return sum;
}

// Output size of a 4×4, stride-2, padding-1 conv.
int64_t HalfOf(int64_t n) { return (n + 2 - 4) / 2 + 1; }

}  // namespace

torch::nn::Sequential ReferenceMapNet::Convs(const std::vector<int64_t>& widths,
                                             bool activate_last) {
  torch::nn::Sequential s;
  for (std::size_t i = 0; i + 1 < widths.size(); ++i) {
    s->push_back(Conv3x3(widths[i], widths[i + 1]));
    if (activate_last || i + 2 < widths.size()) s->push_back(Leaky());
  }
  return s;
}

ReferenceMapNet::ReferenceMapNet(const WorldModelOptions& options, const MapNetTask& task)
    : options_(options), task_(task) {
  const std::vector<int64_t>& ch = options.encoder_channels;
  const int64_t levels = static_cast<int64_t>(ch.size());
  const int64_t scale = int64_t{1} << levels;
  if (levels < 1 || options.rows % scale != 0 || options.cols % scale != 0 || options.rows < 16 ||
      options.cols < 16) {
    throw std::invalid_argument(
        "WorldModel (seed): needs >= 1 encoder level and map rows/cols of at least 16 and "
        "divisible by " +
        std::to_string(scale) + " (2^levels)");
  }
  const int64_t lstm = options.convlstm_channels;
  const int64_t last = ch.back();
  reward_width_ = 3 * ch[0];

  motion_mask_ = register_module(
      "motion_mask", torch::nn::Sequential(Conv3x3(1, ch[0]), Leaky(), Conv3x3(ch[0], ch[0]),
                                           Leaky(), Conv3x3(ch[0], 1), torch::nn::Sigmoid()));
  for (int64_t i = 0; i < levels; ++i)
    motion_levels_->push_back(Conv3x3(i == 0 ? 1 : ch[i - 1], ch[i]));
  register_module("motion_levels", motion_levels_);

  lstm_mask_ = register_module(
      "lstm_mask", torch::nn::Sequential(Conv3x3(last, last), Leaky(), Conv3x3(last, last),
                                         torch::nn::Sigmoid()));
  lstm_input_ = register_module("lstm_input", Conv3x3(last, 4 * lstm));
  lstm_hidden_ = register_module("lstm_hidden", Conv3x3(lstm, 4 * lstm, /*bias=*/false));

  for (int64_t i = 0; i < levels; ++i) {
    std::vector<int64_t> widths = {i == 0 ? 1 : ch[i - 1], ch[i], ch[i]};
    if (i == levels - 1 && i > 0) widths.push_back(ch[i]);
    content_levels_->push_back(Convs(widths));
  }
  register_module("content_levels", content_levels_);
  const int64_t middle = levels >= 2 ? ch[levels - 2] : last;
  combine_ = register_module("combine", Convs({lstm + last, last, middle, last}));

  for (int64_t i = 0; i < levels; ++i) {
    skips_->push_back(
        torch::nn::Sequential(Conv3x3(2 * ch[i], ch[i]), Leaky(), Conv3x3(ch[i], ch[i])));
  }
  register_module("skips", skips_);
  for (int64_t i = 0; i < levels; ++i) {
    std::vector<int64_t> widths = {ch[i], ch[i]};
    if (i == levels - 1) widths.push_back(ch[i]);
    widths.push_back(i == 0 ? 1 : ch[i - 1]);
    // The finest level ends in tanh instead of a LeakyReLU.
    torch::nn::Sequential level = Convs(widths, /*activate_last=*/i != 0);
    if (i == 0) level->push_back(torch::nn::Tanh());
    decoder_levels_->push_back(level);
  }
  register_module("decoder_levels", decoder_levels_);
  torch::nn::Sequential reward_convs;
  int64_t in = 1, rows = options.rows, cols = options.cols;
  for (int64_t k = 0; k < kRewardConvs; ++k) {
    const int64_t out = kRewardChannels >> (kRewardConvs - 1 - k);
    reward_convs->push_back(
        torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 4).stride(2).padding(1)));
    reward_convs->push_back(Leaky());
    in = out;
    rows = HalfOf(rows);
    cols = HalfOf(cols);
  }
  reward_convs_ = register_module("reward_convs", reward_convs);
  reward_map_ = register_module(
      "reward_map", torch::nn::Linear(kRewardChannels * rows * cols, 2 * reward_width_));
  reward_distance_ = register_module("reward_distance", torch::nn::Linear(1, reward_width_));
  reward_bearing_ = register_module("reward_bearing", torch::nn::Linear(4, reward_width_));
  reward_out_ = register_module(
      "reward_out",
      torch::nn::Sequential(torch::nn::Linear(4 * reward_width_, 2 * reward_width_), Leaky(),
                            torch::nn::Linear(2 * reward_width_, reward_width_), Leaky(),
                            torch::nn::Linear(reward_width_, 1)));

  torch::NoGradGuard no_grad;
  for (const auto& m : modules(/*include_self=*/false)) {
    torch::Tensor weight, bias;
    if (auto* conv = m->as<torch::nn::Conv2d>()) {
      weight = conv->weight;
      bias = conv->bias;
    } else if (auto* fc = m->as<torch::nn::Linear>()) {
      weight = fc->weight;
      bias = fc->bias;
    } else {
      continue;
    }
    init::kaiming_uniform_(weight, kInitSlope, torch::kFanIn, torch::kLeakyReLU);
    if (bias.defined()) init::constant_(bias, kInitBias);
    // Channels-last conv weights make oneDNN run every conv, and so every activation and
    // max-pool after it, channels-last. Measured at 80 × 160, 36 maps, 2 threads: a 16 → 16 conv
    // 9.1 ms instead of 30.7, a 1 → 16 conv 1.9 instead of 12.6, a 2 × 2 max-pool 2.5 instead of
    // 19.6; rollouts 34 -> 38-41 imagined/s, training unchanged. Saved bundles hold tensors in
    // logical order either way.
    if (weight.dim() == 4) weight.set_data(weight.contiguous(torch::MemoryFormat::ChannelsLast));
  }
}

torch::Tensor ReferenceMapNet::Reward(const torch::Tensor& next_map, const WorldModelInput& in,
                                      const EgoBatch& ego) {
  const torch::Tensor map_features =
      LeakyRelu(reward_map_->forward(reward_convs_->forward(next_map).flatten(1)));
  const torch::Tensor distance_change = (-ego.progress / task_.reward_scale).unsqueeze(1);
  const torch::Tensor before = (in.goal.select(1, 1) * 2.0 - 1.0) * M_PI;
  const torch::Tensor after = (ego.next_goal.select(1, 1) * 2.0 - 1.0) * M_PI;
  const torch::Tensor bearings =
      torch::stack({before.sin(), before.cos(), after.sin(), after.cos()}, 1);
  const torch::Tensor features =
      torch::cat({map_features, LeakyRelu(reward_distance_->forward(distance_change)),
                  LeakyRelu(reward_bearing_->forward(bearings))},
                 1);
  return reward_out_->forward(features).squeeze(1);
}

WorldModelOutput ReferenceMapNet::Predict(const torch::Tensor& stack, const WorldModelInput& in,
                                          const EgoBatch& ego) {
  const WorldModelOptions& o = options_;
  const int64_t batch = stack.size(0);
  const int64_t steps = o.frames - 1;
  const std::size_t levels = o.encoder_channels.size();

  // Motion encoder over every difference map at once; the skips come from the newest one.
  const torch::Tensor diffs = (stack.narrow(1, 1, steps) - stack.narrow(1, 0, steps))
                                  .reshape({batch * steps, 1, o.rows, o.cols});
  torch::Tensor x = motion_mask_->forward(diffs) * diffs;
  std::vector<torch::Tensor> motion_skips;
  for (std::size_t i = 0; i < levels; ++i) {
    if (i > 0) x = Pool2(x);
    x = LeakyRelu(motion_levels_[i]->as<torch::nn::Conv2d>()->forward(x));
    motion_skips.push_back(
        x.view({batch, steps, x.size(1), x.size(2), x.size(3)}).select(1, steps - 1));
  }
  const torch::Tensor motion_code = Pool2(x);

  // ConvLSTM over the steps: the input half of the gate conv for all steps in one pass.
  const int64_t lstm = o.convlstm_channels;
  const torch::Tensor masked = lstm_mask_->forward(motion_code) * motion_code;
  const torch::Tensor input_gates = lstm_input_->forward(masked).view(
      {batch, steps, 4 * lstm, motion_code.size(2), motion_code.size(3)});
  torch::Tensor hidden, cell;
  for (int64_t t = 0; t < steps; ++t) {
    const torch::Tensor gates = t == 0 ? input_gates.select(1, 0)
                                       : input_gates.select(1, t) + lstm_hidden_->forward(hidden);
    const std::vector<torch::Tensor> g = gates.chunk(4, 1);  // i, j, f, o as the seed
    const torch::Tensor fresh = torch::sigmoid(g[0]) * torch::tanh(g[1]);
    cell = t == 0 ? fresh : cell * torch::sigmoid(g[2] + kForgetBias) + fresh;
    hidden = torch::tanh(cell) * torch::sigmoid(g[3]);
  }

  // Content encoder over the newest map in [-1, 1].
  torch::Tensor c = stack.narrow(1, o.frames - 1, 1) * 2.0 - 1.0;
  std::vector<torch::Tensor> content_skips;
  for (std::size_t i = 0; i < levels; ++i) {
    if (i > 0) c = Pool2(c);
    c = content_levels_[i]->as<torch::nn::Sequential>()->forward(c);
    content_skips.push_back(c);
  }

  torch::Tensor y = combine_->forward(torch::cat({hidden, Pool2(c)}, 1));
  for (std::size_t i = levels; i-- > 0;) {
    const torch::Tensor skip = skips_[i]->as<torch::nn::Sequential>()->forward(
        torch::cat({motion_skips[i], content_skips[i]}, 1));
    y = decoder_levels_[i]->as<torch::nn::Sequential>()->forward(AddUnpooled(skip, y));
  }

  WorldModelOutput out;
  out.current_map = (y + 1.0) * 0.5;
  out.next_map = EgoMotion::Warp(out.current_map, ego.theta, /*nearest=*/false);
  out.reward = Reward(out.next_map, in, ego);
  return out;
}

int64_t ReferenceMapNet::PredictChunk() const {
  const WorldModelOptions& o = options_;
  const int64_t bytes_per_sample = static_cast<int64_t>(sizeof(float)) * (o.frames - 1) *
                                   o.encoder_channels.front() * o.rows * o.cols;
  return std::max<int64_t>(1, kPredictActivationBytes / bytes_per_sample);
}

double ReferenceMapNet::FlopsPerSample() const {
  const WorldModelOptions& o = options_;
  const std::vector<int64_t>& ch = o.encoder_channels;
  const std::size_t levels = ch.size();
  const auto pixels = [&](std::size_t level) { return (o.rows >> level) * (o.cols >> level); };
  const int64_t steps = o.frames - 1;
  const int64_t lstm = o.convlstm_channels;
  const int64_t last = ch.back();

  double motion = ConvFlops(1, ch[0], 3, pixels(0)) + ConvFlops(ch[0], ch[0], 3, pixels(0)) +
                  ConvFlops(ch[0], 1, 3, pixels(0));
  double content = 0.0, skips = 0.0, decoder = 0.0;
  for (std::size_t i = 0; i < levels; ++i) {
    const int64_t in = i == 0 ? 1 : ch[i - 1];
    const bool coarsest = i == levels - 1;
    motion += ConvFlops(in, ch[i], 3, pixels(i));
    content += ConvFlops(in, ch[i], 3, pixels(i)) +
               ((coarsest && i > 0) ? 2 : 1) * ConvFlops(ch[i], ch[i], 3, pixels(i));
    skips += ConvFlops(2 * ch[i], ch[i], 3, pixels(i)) + ConvFlops(ch[i], ch[i], 3, pixels(i));
    decoder += (coarsest ? 2 : 1) * ConvFlops(ch[i], ch[i], 3, pixels(i)) +
               ConvFlops(ch[i], i == 0 ? 1 : ch[i - 1], 3, pixels(i));
  }
  const int64_t bottom = pixels(levels);
  const double convlstm =
      steps * (2 * ConvFlops(last, last, 3, bottom) + ConvFlops(last, 4 * lstm, 3, bottom)) +
      (steps - 1) * ConvFlops(lstm, 4 * lstm, 3, bottom);
  const int64_t middle = levels >= 2 ? ch[levels - 2] : last;
  const double combine = ConvFlops(lstm + last, last, 3, bottom) +
                         ConvFlops(last, middle, 3, bottom) + ConvFlops(middle, last, 3, bottom);
  double reward = 0.0;
  int64_t in = 1, rows = o.rows, cols = o.cols;
  for (int64_t k = 0; k < kRewardConvs; ++k) {
    const int64_t out = kRewardChannels >> (kRewardConvs - 1 - k);
    rows = HalfOf(rows);
    cols = HalfOf(cols);
    reward += ConvFlops(in, out, 4, rows * cols);
    in = out;
  }
  const int64_t f = reward_width_;
  reward += 2.0 * static_cast<double>(kRewardChannels * rows * cols * 2 * f + f + 4 * f +
                                      4 * f * 2 * f + 2 * f * f + f);
  return steps * motion + convlstm + content + combine + skips + decoder + reward;
}

}  // namespace socnav::modelserver
