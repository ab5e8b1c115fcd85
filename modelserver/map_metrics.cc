#include "modelserver/map_metrics.h"

#include <limits>
#include <stdexcept>

namespace socnav::modelserver {
namespace {

// numerator / denominator, NaN when the denominator counts nothing.
double Ratio(const torch::Tensor& numerator, const torch::Tensor& denominator) {
  const double d = denominator.item<double>();
  return d > 0.0 ? numerator.item<double>() / d : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

std::vector<MapMetrics> StepwiseMapMetrics(const torch::Tensor& predicted,
                                           const torch::Tensor& truth, const torch::Tensor& copy) {
  if (predicted.dim() != 4 || !predicted.sizes().equals(truth.sizes()) ||
      !predicted.sizes().equals(copy.sizes())) {
    throw std::invalid_argument(
        "StepwiseMapMetrics: predictions, true maps and copies must be [B, K, rows, cols] alike");
  }
  torch::NoGradGuard no_grad;
  const torch::Tensor p = predicted.to(torch::kFloat);
  const torch::Tensor t = truth.to(torch::kFloat);
  const torch::Tensor p_occupied = p.ge(0.5);
  const torch::Tensor t_occupied = t.ge(0.5);
  const torch::Tensor moving = copy.to(torch::kFloat).ge(0.5).ne(t_occupied);
  const torch::Tensor squared = (p - t).pow(2);
  std::vector<MapMetrics> out;
  for (int64_t k = 0; k < p.size(1); ++k) {
    const torch::Tensor pk = p_occupied.select(1, k);
    const torch::Tensor tk = t_occupied.select(1, k);
    const torch::Tensor mk = moving.select(1, k);
    const torch::Tensor sk = squared.select(1, k);
    const torch::Tensor both = (pk & tk).sum();
    MapMetrics m;
    m.mse = sk.mean().item<double>();
    m.precision = Ratio(both, pk.sum());
    m.recall = Ratio(both, tk.sum());
    m.iou = Ratio(both, (pk | tk).sum());
    m.moving_mse = Ratio(sk.masked_select(mk).sum(), mk.sum());
    m.moving_fraction = mk.to(torch::kDouble).mean().item<double>();
    out.push_back(m);
  }
  return out;
}

}  // namespace socnav::modelserver
