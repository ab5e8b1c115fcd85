#include "modelserver/ensemble.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "modelserver/early_stop.h"

namespace socnav::modelserver {
namespace {

torch::Tensor ToIndexTensor(const std::vector<int64_t>& indices) {
  return torch::tensor(indices, torch::kLong);
}

WorldModelInput InputOf(const TransitionDataset& d) {
  return {d.stack, d.velocity, d.goal, d.action};
}

EgoBatch SelectEgo(const EgoBatch& ego, const torch::Tensor& idx) {
  return {ego.theta.index_select(0, idx),         ego.delta.index_select(0, idx),
          ego.next_velocity.index_select(0, idx), ego.next_goal.index_select(0, idx),
          ego.goal_distance.index_select(0, idx), ego.progress.index_select(0, idx)};
}

// The rows `idx` of `in`, on `device`.
WorldModelInput SelectInput(const WorldModelInput& in, const torch::Tensor& idx,
                            const torch::Device& device) {
  return {in.stack.index_select(0, idx).to(device), in.velocity.index_select(0, idx).to(device),
          in.goal.index_select(0, idx).to(device), in.action.index_select(0, idx).to(device)};
}

// `d` on `device` (the same tensors when it is there already).
TransitionDataset OnDevice(const TransitionDataset& d, const torch::Device& device) {
  return {d.stack.to(device),  d.velocity.to(device), d.goal.to(device),
          d.action.to(device), d.reward.to(device),   d.next_map.to(device)};
}

// `model`'s output for the rows `cpu`, moved to the device as `on_device`: the ego motion comes
// from the CPU rows, so nothing is read back from the device on the way (WorldModel::forward
// would).
WorldModelOutput ForwardOnDevice(WorldModelImpl& model, const TransitionDataset& cpu,
                                 const TransitionDataset& on_device) {
  const EgoBatch ego = model.ego_motion().Compute(cpu.velocity, cpu.goal, cpu.action);
  return model.Predict(InputOf(on_device), ego.To(on_device.stack.device()));
}

}  // namespace

TransitionDataset TransitionDataset::Select(const torch::Tensor& indices) const {
  return {stack.index_select(0, indices),  velocity.index_select(0, indices),
          goal.index_select(0, indices),   action.index_select(0, indices),
          reward.index_select(0, indices), next_map.index_select(0, indices)};
}

Ensemble::Ensemble(const config::Config& cfg, uint64_t seed, torch::Device device)
    : Ensemble(cfg, WorldModelOptions::FromConfig(cfg), seed, device) {}

Ensemble::Ensemble(const config::Config& cfg, const WorldModelOptions& options, uint64_t seed,
                   torch::Device device)
    : device_(device),
      batch_size_(cfg.world_model().batch_size()),
      holdout_fraction_(cfg.world_model().holdout_fraction()),
      num_elites_(std::min(cfg.world_model().elites(), cfg.world_model().ensemble_size())) {
  std::seed_seq split_seq{seed, uint64_t{0}};
  split_rng_.seed(split_seq);
  const std::size_t n = cfg.world_model().ensemble_size();
  for (std::size_t m = 0; m < n; ++m) {
    std::seed_seq seq{seed, uint64_t{m + 1}};
    member_rngs_.emplace_back(seq);
    members_.emplace_back(options, cfg);
    members_.back()->to(device_);
    optimizers_.push_back(std::make_unique<torch::optim::Adam>(
        members_.back()->parameters(), torch::optim::AdamOptions(cfg.world_model().lr())));
  }
  bootstrap_.resize(n);
  elites_.resize(num_elites_);
  std::iota(elites_.begin(), elites_.end(), 0);
}

std::vector<std::shared_ptr<torch::nn::Module>> Ensemble::modules() const {
  std::vector<std::shared_ptr<torch::nn::Module>> out;
  for (const WorldModel& m : members_) out.push_back(m.ptr());
  return out;
}

void Ensemble::set_elites(const std::vector<int64_t>& elites) {
  if (elites.empty()) throw std::invalid_argument("Ensemble: the elite list is empty");
  for (const int64_t e : elites) {
    if (e < 0 || e >= static_cast<int64_t>(members_.size())) {
      throw std::invalid_argument("Ensemble: elite " + std::to_string(e) + " is not a member of " +
                                  std::to_string(members_.size()));
    }
  }
  elites_ = elites;
}

TrainReport Ensemble::Train(const TransitionDataset& data, const TrainLimits& limits,
                            const StopFn& stop) {
  const int64_t n = data.size();
  if (n < 1 || limits.max_epochs < 1 || limits.max_steps < 1 || limits.patience < 0) {
    throw std::invalid_argument(
        "Ensemble::Train: needs a non-empty dataset, positive max_epochs and max_steps and a "
        "patience of at least 0");
  }
  std::vector<int64_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), split_rng_);
  int64_t held = 0;
  if (holdout_fraction_ > 0.0 && n >= 2) {
    held = std::clamp<int64_t>(std::llround(holdout_fraction_ * n), 1, n - 1);
  }
  holdout_indices_.assign(order.begin(), order.begin() + held);
  train_indices_.assign(order.begin() + held, order.end());

  TrainReport report;
  const TransitionDataset scored =
      data.Select(ToIndexTensor(held > 0 ? holdout_indices_ : train_indices_));
  for (std::size_t m = 0; m < members_.size(); ++m) {
    std::uniform_int_distribution<std::size_t> pick(0, train_indices_.size() - 1);
    bootstrap_[m].resize(train_indices_.size());
    for (int64_t& i : bootstrap_[m]) i = train_indices_[pick(member_rngs_[m])];
    TrainMember(m, data, scored, limits, stop, &report);
    if (report.stopped || (stop && stop())) {
      report.stopped = true;
      report.elites = elites_;
      return report;
    }
    report.holdout_loss.push_back(Evaluate(m, scored));
  }
  std::vector<int64_t> ranked(members_.size());
  std::iota(ranked.begin(), ranked.end(), 0);
  std::stable_sort(ranked.begin(), ranked.end(), [&](int64_t a, int64_t b) {
    return report.holdout_loss[a] < report.holdout_loss[b];
  });
  elites_.assign(ranked.begin(), ranked.begin() + num_elites_);
  report.elites = elites_;
  return report;
}

void Ensemble::TrainMember(std::size_t m, const TransitionDataset& data,
                           const TransitionDataset& scored, const TrainLimits& limits,
                           const StopFn& stop, TrainReport* report) {
  WorldModelImpl& model = *members_[m];
  const bool early_stop = limits.patience > 0;
  double best_loss = early_stop ? Evaluate(m, scored) : 0.0;
  std::vector<torch::Tensor> best_state;  // the weights of best_epoch (0: those at the start)
  if (early_stop) best_state = CloneState(model);
  int64_t best_epoch = 0;
  int64_t stale_epochs = 0;
  std::vector<int64_t> order = bootstrap_[m];
  int64_t steps = 0;
  int64_t epoch = 0;
  bool patience_ran_out = false;
  while (epoch < limits.max_epochs && steps < limits.max_steps) {
    std::shuffle(order.begin(), order.end(), member_rngs_[m]);
    model.train();
    const bool finished = TrainEpoch(m, data, order, limits, stop, &steps);
    if (!finished) {
      report->steps += steps;
      report->stopped = true;
      return;
    }
    ++epoch;
    if (!early_stop) continue;
    const double loss = Evaluate(m, scored);
    stale_epochs = loss < best_loss * (1.0 - kMinRelativeImprovement) ? 0 : stale_epochs + 1;
    if (loss < best_loss) {
      best_loss = loss;
      best_state = CloneState(model);
      best_epoch = epoch;
    }
    if (stale_epochs >= limits.patience) {
      patience_ran_out = epoch < limits.max_epochs && steps < limits.max_steps;
      break;
    }
  }
  if (early_stop && best_epoch != epoch) LoadState(model, best_state);
  report->steps += steps;
  report->epochs.push_back(epoch);
  report->best_epoch.push_back(early_stop ? best_epoch : epoch);
  if (patience_ran_out) ++report->early_stopped;
}

bool Ensemble::TrainEpoch(std::size_t m, const TransitionDataset& data,
                          const std::vector<int64_t>& order, const TrainLimits& limits,
                          const StopFn& stop, int64_t* steps) {
  WorldModelImpl& model = *members_[m];
  torch::optim::Adam& optimizer = *optimizers_[m];
  for (std::size_t start = 0; start < order.size() && *steps < limits.max_steps;
       start += batch_size_) {
    if (stop && stop()) return false;
    const std::size_t end = std::min(order.size(), start + static_cast<std::size_t>(batch_size_));
    const TransitionDataset cpu_batch = data.Select(
        ToIndexTensor(std::vector<int64_t>(order.begin() + start, order.begin() + end)));
    const TransitionDataset batch = OnDevice(cpu_batch, device_);
    optimizer.zero_grad();
    const WorldModelOutput out = ForwardOnDevice(model, cpu_batch, batch);
    model.Loss(out, batch.next_map, batch.reward).total.backward();
    optimizer.step();
    ++*steps;
  }
  return true;
}

double Ensemble::Evaluate(std::size_t m, const TransitionDataset& data) const {
  torch::NoGradGuard no_grad;
  WorldModelImpl& model = *members_[m].ptr();
  double total = 0.0;
  const int64_t n = data.size();
  const int64_t chunk = model.PredictChunk();
  for (int64_t start = 0; start < n; start += chunk) {
    const int64_t len = std::min(chunk, n - start);
    const TransitionDataset cpu_batch =
        data.Select(torch::arange(start, start + len, torch::kLong));
    const TransitionDataset batch = OnDevice(cpu_batch, device_);
    const WorldModelOutput out = ForwardOnDevice(model, cpu_batch, batch);
    total += model.Loss(out, batch.next_map, batch.reward).total.item<double>() * len;
  }
  return n > 0 ? total / n : 0.0;
}

WorldModelOutput Ensemble::Predict(const WorldModelInput& in, const EgoBatch& ego,
                                   std::mt19937_64& rng) const {
  torch::NoGradGuard no_grad;
  const int64_t batch = in.action.size(0);
  std::uniform_int_distribution<std::size_t> pick(0, elites_.size() - 1);
  std::vector<std::vector<int64_t>> rows(elites_.size());
  for (int64_t i = 0; i < batch; ++i) rows[pick(rng)].push_back(i);

  WorldModelOutput out;
  for (std::size_t e = 0; e < elites_.size(); ++e) {
    WorldModelImpl& model = *members_[elites_[e]].ptr();
    const auto chunk = static_cast<std::size_t>(model.PredictChunk());
    for (std::size_t start = 0; start < rows[e].size(); start += chunk) {
      const std::size_t end = std::min(rows[e].size(), start + chunk);
      const torch::Tensor idx =
          ToIndexTensor(std::vector<int64_t>(rows[e].begin() + start, rows[e].begin() + end));
      const WorldModelOutput part =
          model.Predict(SelectInput(in, idx, device_), SelectEgo(ego, idx).To(device_));
      if (!out.next_map.defined()) {
        out.next_map = torch::empty({batch, 1, part.next_map.size(2), part.next_map.size(3)});
        out.current_map = torch::empty_like(out.next_map);
        out.reward = torch::empty({batch});
      }
      out.next_map.index_copy_(0, idx, part.next_map.to(torch::kCPU));
      out.current_map.index_copy_(0, idx, part.current_map.to(torch::kCPU));
      out.reward.index_copy_(0, idx, part.reward.to(torch::kCPU));
    }
  }
  return out;
}

}  // namespace socnav::modelserver
