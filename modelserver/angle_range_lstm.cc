#include "modelserver/angle_range_lstm.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "sim/encoders.h"

namespace socnav::modelserver {
namespace {

// The angular binning of sim::AngleRangeEncoder: bins split [lo - m, hi + m], m half a beam
// spacing, so with bins == beams beam i falls in the middle of bin i.
struct AngleBinning {
  double span_lo;  // radians
  double span;     // radians
};

AngleBinning BinningOf(const config::LaserConfig& laser) {
  const double lo = laser.fov_min_deg() * M_PI / 180.0;
  const double hi = laser.fov_max_deg() * M_PI / 180.0;
  const double margin = laser.beams() > 1 ? 0.5 * (hi - lo) / (laser.beams() - 1) : 0.0;
  return {lo - margin, hi - lo + 2.0 * margin};
}

}  // namespace

AngleRangeLstmOptions AngleRangeLstmOptions::FromConfig(const config::Config& cfg) {
  AngleRangeLstmOptions o;
  o.frames = cfg.map().frames();
  o.bins = cfg.encoder().angle_bins();
  return o;
}

AngleRangeLstmImpl::AngleRangeLstmImpl(const AngleRangeLstmOptions& options) : options_(options) {
  lstm_ = register_module(
      "lstm",
      torch::nn::LSTM(torch::nn::LSTMOptions(options.bins, options.hidden).batch_first(true)));
  embed_ = register_module("embed", torch::nn::Linear(6, options.embed));
  head_ = register_module(
      "head",
      torch::nn::Sequential(torch::nn::Linear(options.hidden + options.embed, options.hidden),
                            torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(0.2)),
                            torch::nn::Linear(options.hidden, options.bins)));
}

torch::Tensor AngleRangeLstmImpl::forward(const torch::Tensor& scans, const torch::Tensor& velocity,
                                          const torch::Tensor& goal, const torch::Tensor& action) {
  if (scans.dim() != 3 || scans.size(2) != options_.bins) {
    throw std::invalid_argument("AngleRangeLstm: scans must be [B, frames, " +
                                std::to_string(options_.bins) + "]");
  }
  const torch::Tensor sequence = std::get<0>(lstm_->forward(scans.to(torch::kFloat)));
  const torch::Tensor last = sequence.select(1, sequence.size(1) - 1);
  const torch::Tensor state =
      torch::leaky_relu(embed_->forward(torch::cat({action, velocity, goal}, 1)), 0.2);
  return torch::sigmoid(head_->forward(torch::cat({last, state}, 1)));
}

torch::Tensor MoveAngleRange(const torch::Tensor& scans, const torch::Tensor& delta,
                             const config::LaserConfig& laser) {
  const int64_t batch = scans.size(0);
  const int64_t frames = scans.size(1);
  const int64_t bins = scans.size(2);
  const AngleBinning binning = BinningOf(laser);
  const double range_max = laser.range_max_m();
  const torch::Tensor angle =
      binning.span_lo + (torch::arange(bins, torch::kFloat) + 0.5) * (binning.span / bins);
  const torch::Tensor range = scans.to(torch::kFloat) * range_max;
  const torch::Tensor px = range * angle.cos();
  const torch::Tensor py = range * angle.sin();
  // p' = R(-yaw)·(p - t), per batch row.
  const torch::Tensor dx = delta.select(1, 0).view({batch, 1, 1});
  const torch::Tensor dy = delta.select(1, 1).view({batch, 1, 1});
  const torch::Tensor c = delta.select(1, 2).cos().view({batch, 1, 1});
  const torch::Tensor s = delta.select(1, 2).sin().view({batch, 1, 1});
  const torch::Tensor qx = c * (px - dx) + s * (py - dy);
  const torch::Tensor qy = -s * (px - dx) + c * (py - dy);
  const torch::Tensor bin =
      ((torch::atan2(qy, qx) - binning.span_lo) * (bins / binning.span)).floor();
  const torch::Tensor value = (torch::sqrt(qx * qx + qy * qy) / range_max).clamp_max(1.0);
  const torch::Tensor valid = scans.lt(1.0) & bin.ge(0) & bin.lt(bins);
  const torch::Tensor base =
      (torch::arange(batch * frames, torch::kLong) * bins).view({batch, frames, 1});
  const torch::Tensor index = (base + bin.to(torch::kLong)).masked_select(valid);
  torch::Tensor out = torch::ones({batch * frames * bins});
  out.scatter_reduce_(0, index, value.masked_select(valid), "amin");
  return out.view({batch, frames, bins});
}

torch::Tensor PredictAngleRangeSequence(AngleRangeLstmImpl& model, const AngleRangeSequence& seq,
                                        const EgoMotion& ego, const config::LaserConfig& laser) {
  torch::NoGradGuard no_grad;
  torch::Tensor scans = seq.scans.to(torch::kFloat);
  torch::Tensor v = seq.velocity;
  torch::Tensor g = seq.goal;
  const int64_t frames = scans.size(1);
  std::vector<torch::Tensor> predictions;
  for (int64_t t = 0; t < seq.actions.size(1); ++t) {
    const torch::Tensor a = seq.actions.select(1, t).contiguous();
    const EgoBatch step = ego.Compute(v, g, a);
    const torch::Tensor next = model.forward(scans, v, g, a);
    predictions.push_back(next);
    scans = torch::cat(
        {MoveAngleRange(scans.narrow(1, 1, frames - 1), step.delta, laser), next.unsqueeze(1)}, 1);
    v = step.next_velocity;
    g = step.next_goal;
  }
  return torch::stack(predictions, 1);
}

torch::Tensor RenderAngleRangeMaps(const torch::Tensor& scans, const config::Config& cfg) {
  const int64_t n = scans.size(0);
  const int64_t bins = scans.size(1);
  const AngleBinning binning = BinningOf(cfg.laser());
  // A laser whose beams point at the bin centres, one map frame.
  config::LaserConfig laser = cfg.laser();
  const double bin_width = binning.span / bins;
  const double first = binning.span_lo + 0.5 * bin_width;
  const double last = bins > 1 ? binning.span_lo + (bins - 0.5) * bin_width : first;
  laser.set_beams(static_cast<uint32_t>(bins));
  laser.set_fov_min_deg(first * 180.0 / M_PI);
  laser.set_fov_max_deg(last * 180.0 / M_PI);
  config::MapConfig map = cfg.map();
  map.set_frames(1);
  const sim::ObstacleMapEncoder encoder(map, laser);

  const torch::Tensor values = scans.to(torch::kFloat).contiguous();
  const auto acc = values.accessor<float, 2>();
  torch::Tensor out = torch::zeros({n, map.rows(), map.cols()}, torch::kUInt8);
  const float range_max = static_cast<float>(laser.range_max_m());
  sim::ScanFrame frame;
  frame.ranges.resize(bins);
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t b = 0; b < bins; ++b) {
      frame.ranges[b] = acc[i][b] < 1.0f ? acc[i][b] * range_max : range_max;
    }
    encoder.EncodeBinary({&frame}, out[i].data_ptr<uint8_t>());
  }
  return out;
}

}  // namespace socnav::modelserver
