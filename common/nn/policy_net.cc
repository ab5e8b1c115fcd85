#include "common/nn/policy_net.h"

#include <sstream>
#include <stdexcept>
#include <utility>

#include "common/nn/conv_leaky_pool3d.h"
#include "common/nn/sparse_conv3d.h"

namespace socnav::common::nn {
namespace {

constexpr int64_t kActionDim = 2;
constexpr int64_t kFuseWidth = 256;  // the FC after the concatenation (DESIGN §5)

namespace nn = torch::nn;

std::vector<int64_t> ConvChannels(const config::PolicyNetConfig& policy) {
  if (policy.conv_channels().empty()) return {4, 8, 16, 32};
  return {policy.conv_channels().begin(), policy.conv_channels().end()};
}

torch::Tensor Leaky(const torch::Tensor& x, double slope) { return torch::leaky_relu(x, slope); }

// Conv3d(k3, pad 1, groups) -> LeakyReLU -> MaxPool3d(pool, pool), by ConvLeakyPool122 for the
// (1, 2, 2) pool, else with LeakyReLU after the pool (equal: it is monotone for slope >= 0).
torch::Tensor ConvPoolLeaky(const torch::Tensor& x, const torch::Tensor& weight,
                            const torch::Tensor& bias, const std::vector<int64_t>& pool,
                            double slope, int64_t groups) {
  if (pool == std::vector<int64_t>{1, 2, 2} && x.scalar_type() == torch::kFloat) {
    return ConvLeakyPool122(x, weight, bias, slope, groups);
  }
  return Leaky(torch::max_pool3d(torch::conv3d(x, weight, bias, 1, 1, 1, groups), pool, pool),
               slope);
}

// Output length of a convolution along one axis; throws if the input is too small.
int64_t ConvOut(int64_t in, int64_t kernel, int64_t stride, int64_t pad, const char* what) {
  const int64_t out = (in + 2 * pad - kernel) / stride + 1;
  if (in + 2 * pad < kernel || out < 1) {
    throw std::invalid_argument(std::string("policy network: the laser input is too small for ") +
                                what + " (input " + std::to_string(in) + ")");
  }
  return out;
}

// The FC part every trunk ends with: flat -> hidden -> hidden, LeakyReLU after each.
class FcHead {
 public:
  FcHead(nn::Module& owner, int64_t in, int64_t hidden, double slope)
      : fc1_(owner.register_module("fc1", nn::Linear(in, hidden))),
        fc2_(owner.register_module("fc2", nn::Linear(hidden, hidden))),
        slope_(slope) {}
  torch::Tensor operator()(const torch::Tensor& x) {
    return Leaky(fc2_(Leaky(fc1_(x.flatten(1)), slope_)), slope_);
  }
  int64_t out_features() const { return fc2_->options.out_features(); }

 private:
  nn::Linear fc1_, fc2_;
  double slope_;
};

// The first block of the 3D-CNN: with policy.sparse_first_layer, the fused sparse op over the
// binary maps (common/nn/sparse_conv3d.h: same function, same parameter names), else dense layers.
nn::AnyModule MakeFirstBlock(int64_t in, int64_t out, double slope, std::vector<int64_t> pool,
                             bool sparse) {
  if (sparse && in == 1) {
    return nn::AnyModule(SparseConvLeakyPool3d(
        SparseConvLeakyPool3dOptions(out).negative_slope(slope).pool({pool[0], pool[1], pool[2]})));
  }
  return nn::AnyModule(ConvLeakyPool3d(in, out, slope, std::move(pool)));
}

// The paper's 3D-CNN over [B, frames, rows, cols] obstacle maps: Conv3d blocks with pooling
// (2,2,2) for the first policy.depth_pooled_blocks and (1,2,2) after, flatten, FC trunk_hidden,
// FC trunk_hidden.
class ObstacleMapTrunk : public LaserTrunk {
 public:
  explicit ObstacleMapTrunk(const config::Config& cfg)
      : slope_(cfg.policy().leaky_slope()), sparse_first_(cfg.policy().sparse_first_layer()) {
    const auto& p = cfg.policy();
    const std::vector<int64_t> channels = ConvChannels(p);
    int64_t d = cfg.map().frames(), h = cfg.map().rows(), w = cfg.map().cols();
    int64_t in = 1;
    for (std::size_t i = 0; i < channels.size(); ++i) {
      std::vector<int64_t> pool = i < p.depth_pooled_blocks() ? std::vector<int64_t>{2, 2, 2}
                                                              : std::vector<int64_t>{1, 2, 2};
      d /= pool[0];
      h /= pool[1];
      w /= pool[2];
      if (d < 1 || h < 1 || w < 1) {
        throw std::invalid_argument(
            "policy network: the obstacle map is too small for " + std::to_string(channels.size()) +
            " pooled Conv3d blocks; use fewer policy.conv_channels or a larger map");
      }
      const std::string name = "block" + std::to_string(i + 1);
      if (i == 0) {
        first_pool_ = pool;
        first_ = MakeFirstBlock(in, channels[i], p.leaky_slope(), pool, sparse_first_);
        register_module(name, first_.ptr());
      } else {
        rest_.push_back(register_module(
            name, ConvLeakyPool3d(in, channels[i], p.leaky_slope(), std::move(pool))));
      }
      in = channels[i];
    }
    head_ = std::make_unique<FcHead>(*this, in * d * h * w, p.trunk_hidden(), p.leaky_slope());
  }
  torch::Tensor forward(const torch::Tensor& laser) override {
    torch::Tensor x = first_.forward(laser.unsqueeze(1));
    for (auto& block : rest_) x = block(x);
    return (*head_)(x);
  }
  int64_t out_features() const override { return head_->out_features(); }

  // Both trunks as one network of twice the channels: the first block with the stacked weights
  // of both (they share the input), every later block as one two-group convolution.
  std::array<torch::Tensor, 2> ForwardTwin(LaserTrunk& other, const torch::Tensor& laser) override {
    auto* twin = dynamic_cast<ObstacleMapTrunk*>(&other);
    if (twin == nullptr || twin->sparse_first_ != sparse_first_ ||
        twin->rest_.size() != rest_.size()) {
      return LaserTrunk::ForwardTwin(other, laser);
    }
    auto params = first_.ptr()->named_parameters();
    auto twin_params = twin->first_.ptr()->named_parameters();
    const torch::Tensor weight = torch::cat({params["conv.weight"], twin_params["conv.weight"]});
    const torch::Tensor bias = torch::cat({params["conv.bias"], twin_params["conv.bias"]});
    const torch::Tensor in = laser.unsqueeze(1);
    torch::Tensor x;
    if (sparse_first_) {
      x = SparseBinaryConv3dLeakyPool(in, weight, bias, slope_,
                                      {first_pool_[0], first_pool_[1], first_pool_[2]});
    } else {
      x = torch::max_pool3d(torch::conv3d(in, weight, bias, 1, 1), first_pool_, first_pool_);
      x = Leaky(x, slope_);
    }
    for (std::size_t i = 0; i < rest_.size(); ++i) x = TwinBlock(rest_[i], twin->rest_[i], x);
    const std::vector<torch::Tensor> halves = x.chunk(2, 1);
    return {(*head_)(halves[0]), (*twin->head_)(halves[1])};
  }

 private:
  // Blocks `a` and `b` on x = [B, in_a ++ in_b, ...] as one convolution: [B, out_a ++ out_b, ...].
  static torch::Tensor TwinBlock(const ConvLeakyPool3d& a, const ConvLeakyPool3d& b,
                                 const torch::Tensor& x) {
    const torch::Tensor weight = torch::cat({a->conv->weight, b->conv->weight});
    const torch::Tensor bias = torch::cat({a->conv->bias, b->conv->bias});
    return ConvPoolLeaky(x, weight, bias, a->pool(), a->slope(), 2);
  }

  double slope_;
  bool sparse_first_;
  std::vector<int64_t> first_pool_;
  nn::AnyModule first_;
  std::vector<ConvLeakyPool3d> rest_;
  std::unique_ptr<FcHead> head_;
};

// FDMCA: Conv1d over [B, raw_frames, beams] (frames as channels): 32 ch k5 s2, 32 ch k3 s2.
class RawScanTrunk : public LaserTrunk {
 public:
  explicit RawScanTrunk(const config::Config& cfg) : slope_(cfg.policy().leaky_slope()) {
    const int64_t frames = cfg.encoder().raw_frames();
    int64_t len = cfg.laser().beams();
    conv1_ = register_module("conv1", nn::Conv1d(nn::Conv1dOptions(frames, 32, 5).stride(2)));
    len = ConvOut(len, 5, 2, 0, "RAW_SCANS conv1");
    conv2_ = register_module("conv2", nn::Conv1d(nn::Conv1dOptions(32, 32, 3).stride(2)));
    len = ConvOut(len, 3, 2, 0, "RAW_SCANS conv2");
    head_ = std::make_unique<FcHead>(*this, 32 * len, cfg.policy().trunk_hidden(), slope_);
  }
  torch::Tensor forward(const torch::Tensor& laser) override {
    return (*head_)(Leaky(conv2_(Leaky(conv1_(laser), slope_)), slope_));
  }
  int64_t out_features() const override { return head_->out_features(); }

 private:
  double slope_;
  nn::Conv1d conv1_{nullptr}, conv2_{nullptr};
  std::unique_ptr<FcHead> head_;
};

// MNDS: Conv2d over [B, 1, frames, bins]: 32 ch k(3,5) s2, 32 ch k3 s2, then a 32 ch conv that
// spans the remaining frames, so the flat width matches RAW_SCANS (32 x 88 at 10 x 360).
class AngleRangeTrunk : public LaserTrunk {
 public:
  explicit AngleRangeTrunk(const config::Config& cfg) : slope_(cfg.policy().leaky_slope()) {
    int64_t h = cfg.map().frames(), w = cfg.encoder().angle_bins();
    conv1_ = register_module(
        "conv1", nn::Conv2d(nn::Conv2dOptions(1, 32, {3, 5}).stride(2).padding({1, 0})));
    h = ConvOut(h, 3, 2, 1, "ANGLE_RANGE conv1");
    w = ConvOut(w, 5, 2, 0, "ANGLE_RANGE conv1");
    // Short histories (map.frames < 5 leave fewer than 3 rows here) get one row of padding, so
    // that the small presets' 4 frames work; the default 10 frames keep the unpadded layer.
    const int64_t pad_h = h < 3 ? 1 : 0;
    conv2_ = register_module(
        "conv2", nn::Conv2d(nn::Conv2dOptions(32, 32, 3).stride(2).padding({pad_h, 0})));
    h = ConvOut(h, 3, 2, pad_h, "ANGLE_RANGE conv2");
    w = ConvOut(w, 3, 2, 0, "ANGLE_RANGE conv2");
    conv3_ = register_module("conv3", nn::Conv2d(nn::Conv2dOptions(32, 32, {h, 1})));
    head_ = std::make_unique<FcHead>(*this, 32 * w, cfg.policy().trunk_hidden(), slope_);
  }
  torch::Tensor forward(const torch::Tensor& laser) override {
    torch::Tensor x = Leaky(conv1_(laser.unsqueeze(1)), slope_);
    x = Leaky(conv3_(Leaky(conv2_(x), slope_)), slope_);
    return (*head_)(x);
  }
  int64_t out_features() const override { return head_->out_features(); }

 private:
  double slope_;
  nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, conv3_{nullptr};
  std::unique_ptr<FcHead> head_;
};

const char* KindName(config::EncoderKind kind) {
  switch (kind) {
    case config::OBSTACLE_MAP:
      return "obstacle_map";
    case config::ANGLE_RANGE:
      return "angle_range";
    case config::RAW_SCANS:
      return "raw_scans";
  }
  throw std::invalid_argument("policy network: unknown encoder kind " +
                              std::to_string(static_cast<int>(kind)));
}

void CheckState(const PolicyInput& s) {
  if (!s.laser.defined() || !s.velocity.defined() || !s.goal.defined()) {
    throw std::invalid_argument("PolicyInput: laser, velocity and goal must all be set");
  }
  const int64_t b = s.laser.size(0);
  if (s.velocity.sizes() != torch::IntArrayRef{b, 2} ||
      s.goal.sizes() != torch::IntArrayRef{b, 2}) {
    throw std::invalid_argument("PolicyInput: velocity and goal must be [B, 2] with B = " +
                                std::to_string(b));
  }
}

}  // namespace

std::array<torch::Tensor, 2> LaserTrunk::ForwardTwin(LaserTrunk& other,
                                                     const torch::Tensor& laser) {
  return {forward(laser), other.forward(laser)};
}

std::array<torch::Tensor, 2> CriticNet::ForwardTwin(CriticNet& other, const PolicyInput& state,
                                                    const torch::Tensor& action) {
  return {forward(state, action), other.forward(state, action)};
}

PolicyInput PolicyInput::To(const torch::Device& device) const {
  return {laser.to(device), velocity.to(device), goal.to(device)};
}

std::vector<int64_t> LaserShape(const config::Config& cfg) {
  switch (cfg.encoder().kind()) {
    case config::OBSTACLE_MAP:
      return {cfg.map().frames(), cfg.map().rows(), cfg.map().cols()};
    case config::ANGLE_RANGE:
      return {cfg.map().frames(), cfg.encoder().angle_bins()};
    case config::RAW_SCANS:
      return {cfg.encoder().raw_frames(), cfg.laser().beams()};
  }
  throw std::invalid_argument(std::string("LaserShape: ") + KindName(cfg.encoder().kind()));
}

std::string ArchitectureId(const config::Config& cfg) {
  const auto& p = cfg.policy();
  std::ostringstream id;
  id << KindName(cfg.encoder().kind()) << ":in";
  for (int64_t d : LaserShape(cfg)) id << '-' << d;
  if (cfg.encoder().kind() == config::OBSTACLE_MAP) {
    id << ":conv3d";
    for (int64_t c : ConvChannels(p)) id << '-' << c;
    if (p.depth_pooled_blocks() != 1) id << ":depthpool-" << p.depth_pooled_blocks();
  }
  id << ":trunk-" << p.trunk_hidden() << ":embed-" << p.embed() << ":head-" << p.head_hidden()
     << ":slope-" << p.leaky_slope() << ":act-" << kActionDim;
  return id.str();
}

std::shared_ptr<LaserTrunk> MakeLaserTrunk(const config::Config& cfg) {
  switch (cfg.encoder().kind()) {
    case config::OBSTACLE_MAP:
      return std::make_shared<ObstacleMapTrunk>(cfg);
    case config::ANGLE_RANGE:
      return std::make_shared<AngleRangeTrunk>(cfg);
    case config::RAW_SCANS:
      return std::make_shared<RawScanTrunk>(cfg);
  }
  throw std::invalid_argument(std::string("MakeLaserTrunk: ") + KindName(cfg.encoder().kind()));
}

ConvLeakyPool3dImpl::ConvLeakyPool3dImpl(int64_t in_channels, int64_t out_channels,
                                         double leaky_slope, std::vector<int64_t> pool)
    : slope_(leaky_slope), pool_(std::move(pool)) {
  conv = register_module("conv",
                         nn::Conv3d(nn::Conv3dOptions(in_channels, out_channels, 3).padding(1)));
}

// LeakyReLU (slope >= 0) is monotone, so it commutes with max-pooling: pooling first gives the
// same values and gradients and applies the activation to 1/8 (1/4) of the voxels.
torch::Tensor ConvLeakyPool3dImpl::forward(const torch::Tensor& x) {
  return ConvPoolLeaky(x, conv->weight, conv->bias, pool_, slope_, 1);
}

PolicyActor::PolicyActor(const config::Config& cfg)
    : trunk_(register_module("trunk", MakeLaserTrunk(cfg))), slope_(cfg.policy().leaky_slope()) {
  const auto& p = cfg.policy();
  velocity_ = register_module("velocity", nn::Linear(2, p.embed()));
  goal_ = register_module("goal", nn::Linear(2, p.embed()));
  fc1_ = register_module("fc1", nn::Linear(trunk_->out_features() + 2 * p.embed(), kFuseWidth));
  fc2_ = register_module("fc2", nn::Linear(kFuseWidth, p.head_hidden()));
  out_ = register_module("out", nn::Linear(p.head_hidden(), kActionDim));
}

torch::Tensor PolicyActor::Preactivation(const PolicyInput& s) {
  CheckState(s);
  torch::Tensor x = torch::cat({trunk_->forward(s.laser), Leaky(velocity_(s.velocity), slope_),
                                Leaky(goal_(s.goal), slope_)},
                               1);
  x = Leaky(fc2_(Leaky(fc1_(x), slope_)), slope_);
  return out_(x);
}

PolicyCritic::PolicyCritic(const config::Config& cfg)
    : trunk_(register_module("trunk", MakeLaserTrunk(cfg))), slope_(cfg.policy().leaky_slope()) {
  const auto& p = cfg.policy();
  velocity_ = register_module("velocity", nn::Linear(2, p.embed()));
  goal_ = register_module("goal", nn::Linear(2, p.embed()));
  action_ = register_module("action", nn::Linear(kActionDim, p.embed()));
  fc1_ = register_module("fc1", nn::Linear(trunk_->out_features() + 3 * p.embed(), kFuseWidth));
  fc2_ = register_module("fc2", nn::Linear(kFuseWidth, p.head_hidden()));
  out_ = register_module("out", nn::Linear(p.head_hidden(), 1));
}

torch::Tensor PolicyCritic::forward(const PolicyInput& s, const torch::Tensor& action) {
  CheckState(s);
  return Head(trunk_->forward(s.laser), s, action);
}

std::array<torch::Tensor, 2> PolicyCritic::ForwardTwin(CriticNet& other, const PolicyInput& s,
                                                       const torch::Tensor& action) {
  auto* twin = dynamic_cast<PolicyCritic*>(&other);
  if (twin == nullptr) return CriticNet::ForwardTwin(other, s, action);
  CheckState(s);
  const std::array<torch::Tensor, 2> features = trunk_->ForwardTwin(*twin->trunk_, s.laser);
  return {Head(features[0], s, action), twin->Head(features[1], s, action)};
}

torch::Tensor PolicyCritic::Head(const torch::Tensor& features, const PolicyInput& s,
                                 const torch::Tensor& action) {
  torch::Tensor x = torch::cat({features, Leaky(velocity_(s.velocity), slope_),
                                Leaky(goal_(s.goal), slope_), Leaky(action_(action), slope_)},
                               1);
  x = Leaky(fc2_(Leaky(fc1_(x), slope_)), slope_);
  return out_(x);
}

int64_t ParameterCount(const torch::nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

}  // namespace socnav::common::nn
