#include "modelserver/lean_map_net.h"

#include <stdexcept>
#include <string>

namespace socnav::modelserver {
namespace {

namespace F = torch::nn::functional;

constexpr int64_t kPoolRows = 2;  // reward head pooling grid over the bottleneck
constexpr int64_t kPoolCols = 4;
constexpr int64_t kEgoFeatures = 8;  // progress, next goal (2), next velocity (2), arrived, action
// Initial logit of the newest map's own pixels (±4: the untrained model copies the map).
constexpr double kInitialCopyGain = 4.0;

torch::nn::Conv2d Conv3x3(int64_t in, int64_t out, int64_t stride, bool bias = true) {
  return torch::nn::Conv2d(
      torch::nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(bias));
}

torch::Tensor Upsample2(const torch::Tensor& x) {
  return F::interpolate(x, F::InterpolateFuncOptions()
                               .scale_factor(std::vector<double>{2.0, 2.0})
                               .mode(torch::kNearest));
}

}  // namespace

ConvLstmImpl::ConvLstmImpl(int64_t in_channels, int64_t hidden_channels)
    : hidden_(hidden_channels) {
  input_conv_ = register_module("input_conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(
                                                  in_channels, 4 * hidden_channels, 1)));
  hidden_conv_ =
      register_module("hidden_conv", Conv3x3(hidden_channels, 4 * hidden_channels, 1, false));
}

torch::Tensor ConvLstmImpl::forward(const torch::Tensor& sequence) {
  const int64_t steps = sequence.size(0);
  const int64_t batch = sequence.size(1);
  const int64_t h = sequence.size(3);
  const int64_t w = sequence.size(4);
  const torch::Tensor x_gates =
      input_conv_->forward(sequence.flatten(0, 1)).view({steps, batch, 4 * hidden_, h, w});
  torch::Tensor hidden;
  torch::Tensor cell;
  for (int64_t t = 0; t < steps; ++t) {
    const torch::Tensor gates = t == 0 ? x_gates[t] : x_gates[t] + hidden_conv_->forward(hidden);
    const std::vector<torch::Tensor> g = gates.chunk(4, 1);
    const torch::Tensor in_gate = torch::sigmoid(g[0]);
    const torch::Tensor candidate = torch::tanh(g[2]);
    cell = t == 0 ? in_gate * candidate : torch::sigmoid(g[1]) * cell + in_gate * candidate;
    hidden = torch::sigmoid(g[3]) * torch::tanh(cell);
  }
  return hidden;
}

MapEncoderImpl::MapEncoderImpl(const std::vector<int64_t>& channels, double leaky_slope)
    : slope_(leaky_slope) {
  int64_t in = 4;  // space-to-depth ×2 of one map
  for (std::size_t i = 0; i < channels.size(); ++i) {
    convs_->push_back(Conv3x3(in, channels[i], i == 0 ? 1 : 2));
    in = channels[i];
  }
  register_module("convs", convs_);
}

std::vector<torch::Tensor> MapEncoderImpl::forward(const torch::Tensor& maps) {
  std::vector<torch::Tensor> levels;
  torch::Tensor x = torch::pixel_unshuffle(maps, 2);
  for (const auto& conv : *convs_) {
    x = F::leaky_relu(conv->as<torch::nn::Conv2d>()->forward(x),
                      F::LeakyReLUFuncOptions().negative_slope(slope_));
    levels.push_back(x);
  }
  return levels;
}

LeanMapNet::LeanMapNet(const WorldModelOptions& options, const MapNetTask& task)
    : options_(options), task_(task) {
  const std::vector<int64_t>& ch = options.encoder_channels;
  const int64_t levels = static_cast<int64_t>(ch.size());
  const int64_t scale = int64_t{2} << (levels - 1);
  if (levels < 1 || options.rows % scale != 0 || options.cols % scale != 0) {
    throw std::invalid_argument(
        "WorldModel (lean): needs >= 1 encoder level and map rows/cols divisible by " +
        std::to_string(scale) + " (2^levels)");
  }
  motion_encoder_ = register_module("motion_encoder", MapEncoder(ch, options.leaky_slope));
  content_encoder_ = register_module("content_encoder", MapEncoder(ch, options.leaky_slope));
  convlstm_ = register_module("convlstm", ConvLstm(ch.back(), options.convlstm_channels));
  embed_ = register_module("embed", torch::nn::Linear(6, options.embed));
  decoder_->push_back(Conv3x3(ch.back() + options.convlstm_channels + options.embed, ch.back(), 1));
  for (int64_t i = levels - 2; i >= 0; --i)
    decoder_->push_back(Conv3x3(ch[i + 1] + ch[i], ch[i], 1));
  register_module("decoder", decoder_);
  output_conv_ = register_module("output_conv", Conv3x3(ch[0] + 4, 4, 1));
  copy_gain_ = register_parameter("copy_gain", torch::full({1}, kInitialCopyGain));
  reward_head_ = register_module(
      "reward_head",
      torch::nn::Sequential(
          torch::nn::Linear(ch.back() * kPoolRows * kPoolCols + kEgoFeatures,
                            options.reward_hidden),
          torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(options.leaky_slope)),
          torch::nn::Linear(options.reward_hidden, 1)));
}

torch::Tensor LeanMapNet::RewardFeatures(const EgoBatch& ego, const torch::Tensor& action) const {
  const torch::Tensor arrived = (ego.goal_distance <= task_.goal_radius_m).to(torch::kFloat);
  return torch::cat({(ego.progress / task_.reward_scale).unsqueeze(1), ego.next_goal,
                     ego.next_velocity, arrived.unsqueeze(1), action},
                    1);
}

WorldModelOutput LeanMapNet::Predict(const torch::Tensor& stack, const WorldModelInput& in,
                                     const EgoBatch& ego) {
  const WorldModelOptions& o = options_;
  const int64_t batch = stack.size(0);
  const auto slope = F::LeakyReLUFuncOptions().negative_slope(o.leaky_slope);
  const torch::Tensor newest = stack.narrow(1, o.frames - 1, 1);

  // Motion: all frame differences through the encoder in one pass, then the ConvLSTM.
  const int64_t steps = o.frames - 1;
  const torch::Tensor diffs = (stack.narrow(1, 1, steps) - stack.narrow(1, 0, steps))
                                  .reshape({batch * steps, 1, o.rows, o.cols});
  const torch::Tensor motion_features = motion_encoder_->forward(diffs).back();
  const torch::Tensor sequence = motion_features
                                     .view({batch, steps, motion_features.size(1),
                                            motion_features.size(2), motion_features.size(3)})
                                     .transpose(0, 1);
  const torch::Tensor motion = convlstm_->forward(sequence);

  // Content, the state embedding broadcast over space, and the decoder with skips.
  const std::vector<torch::Tensor> content = content_encoder_->forward(newest);
  const torch::Tensor bottom = content.back();
  const torch::Tensor embed =
      F::leaky_relu(embed_->forward(torch::cat({in.action, in.velocity, in.goal}, 1)), slope)
          .view({batch, o.embed, 1, 1})
          .expand({batch, o.embed, bottom.size(2), bottom.size(3)});
  torch::Tensor x = F::leaky_relu(
      decoder_[0]->as<torch::nn::Conv2d>()->forward(torch::cat({bottom, motion, embed}, 1)), slope);
  const torch::Tensor bottleneck = x;
  for (std::size_t k = 1; k < decoder_->size(); ++k) {
    const torch::Tensor& skip = content[content.size() - 1 - k];
    x = F::leaky_relu(
        decoder_[k]->as<torch::nn::Conv2d>()->forward(torch::cat({Upsample2(x), skip}, 1)), slope);
  }
  const torch::Tensor logits =
      torch::pixel_shuffle(
          output_conv_->forward(torch::cat({x, torch::pixel_unshuffle(newest, 2)}, 1)), 2) +
      copy_gain_ * (2.0 * newest - 1.0);

  WorldModelOutput out;
  out.current_map = torch::sigmoid(logits);
  out.next_map = EgoMotion::Warp(out.current_map, ego.theta, /*nearest=*/false);
  const torch::Tensor pooled =
      F::adaptive_max_pool2d(bottleneck, F::AdaptiveMaxPool2dFuncOptions({kPoolRows, kPoolCols}))
          .flatten(1);
  out.reward =
      reward_head_->forward(torch::cat({pooled, RewardFeatures(ego, in.action)}, 1)).squeeze(1);
  return out;
}

double LeanMapNet::FlopsPerSample() const {
  const WorldModelOptions& o = options_;
  const std::vector<int64_t>& ch = o.encoder_channels;
  const std::size_t levels = ch.size();
  std::vector<int64_t> pixels(levels);
  double encoder = 0.0;
  int64_t in = 4;
  for (std::size_t i = 0; i < levels; ++i) {
    pixels[i] = (o.rows / (int64_t{2} << i)) * (o.cols / (int64_t{2} << i));
    encoder += ConvFlops(in, ch[i], 3, pixels[i]);
    in = ch[i];
  }
  const int64_t steps = o.frames - 1;
  const int64_t lstm = o.convlstm_channels;
  const double convlstm = steps * ConvFlops(ch.back(), 4 * lstm, 1, pixels.back()) +
                          (steps - 1) * ConvFlops(lstm, 4 * lstm, 3, pixels.back());
  double decoder = ConvFlops(ch.back() + lstm + o.embed, ch.back(), 3, pixels.back());
  for (std::size_t i = levels - 1; i-- > 0;)
    decoder += ConvFlops(ch[i + 1] + ch[i], ch[i], 3, pixels[i]);
  decoder += ConvFlops(ch[0] + 4, 4, 3, pixels[0]);
  const double heads =
      2.0 * (6 * o.embed + (ch.back() * kPoolRows * kPoolCols + kEgoFeatures) * o.reward_hidden +
             o.reward_hidden);
  return (steps + 1) * encoder + convlstm + decoder + heads;
}

}  // namespace socnav::modelserver
