#include "modelserver/rollout.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace socnav::modelserver {

uint32_t RolloutLength(const config::MbpoConfig& mbpo, uint64_t env_steps) {
  const double lo = std::min(mbpo.rollout_length_min(), mbpo.rollout_length_max());
  const double hi = std::max(mbpo.rollout_length_min(), mbpo.rollout_length_max());
  const double start = static_cast<double>(mbpo.rollout_schedule_start());
  const double end = static_cast<double>(mbpo.rollout_schedule_end());
  const double steps = static_cast<double>(env_steps);
  const double frac = end > start ? (steps - start) / (end - start) : (steps >= start ? 1.0 : 0.0);
  const double length =
      mbpo.rollout_length_min() +
      frac * (static_cast<double>(mbpo.rollout_length_max()) - mbpo.rollout_length_min());
  return static_cast<uint32_t>(std::floor(std::clamp(length, lo, hi)));
}

torch::Tensor NextStack(const torch::Tensor& stack, const torch::Tensor& predicted_map,
                        const torch::Tensor& theta) {
  const int64_t frames = stack.size(1);
  const torch::Tensor history =
      EgoMotion::Warp(stack.narrow(1, 1, frames - 1).to(torch::kFloat), theta, /*nearest=*/true);
  return torch::cat({history.ge(0.5), predicted_map.ge(0.5)}, 1).to(torch::kUInt8);
}

Rollout::Rollout(const Ensemble& model, const config::Config& cfg)
    : model_(model),
      goal_radius_m_(cfg.sim().goal_radius_m()),
      r_collision_(cfg.reward().r_collision()) {}

ImaginedTransitions Rollout::Run(const StartStates& start, uint32_t length, const PolicyFn& policy,
                                 std::mt19937_64& rng, const StopFn& stop) const {
  torch::NoGradGuard no_grad;
  if (start.stack.scalar_type() != torch::kUInt8) {
    throw std::invalid_argument("Rollout: start stacks must be uint8 0/1 maps");
  }
  std::vector<torch::Tensor> stack, velocity, goal, action, reward, next_stack, next_velocity,
      next_goal, arrived, collided, rows, steps;
  torch::Tensor s = start.stack;
  torch::Tensor v = start.velocity.to(torch::kFloat);
  torch::Tensor g = start.goal.to(torch::kFloat);
  torch::Tensor row = torch::arange(s.size(0), torch::kLong);
  for (uint32_t t = 0; t < length && row.size(0) > 0 && !(stop && stop()); ++t) {
    const torch::Tensor a = policy(s, v, g).to(torch::kFloat).clamp(-1.0, 1.0).contiguous();
    if (a.dim() != 2 || a.size(0) != s.size(0) || a.size(1) != 2) {
      throw std::invalid_argument("Rollout: the policy must return [B, 2] actions");
    }
    const EgoBatch ego = model_.ego_motion().Compute(v, g, a);
    const WorldModelOutput out = model_.Predict({s, v, g, a}, ego, rng);
    const torch::Tensor ns = NextStack(s, out.next_map, ego.theta);
    const torch::Tensor arrive = ego.goal_distance.le(goal_radius_m_);
    const torch::Tensor collide =
        r_collision_ < 0.0 ? out.reward.le(0.5 * r_collision_) : torch::zeros_like(arrive);
    stack.push_back(s);
    velocity.push_back(v);
    goal.push_back(g);
    action.push_back(a);
    reward.push_back(out.reward);
    next_stack.push_back(ns);
    next_velocity.push_back(ego.next_velocity);
    next_goal.push_back(ego.next_goal);
    arrived.push_back(arrive);
    collided.push_back(collide);
    rows.push_back(row);
    steps.push_back(torch::full({row.size(0)}, static_cast<int64_t>(t), torch::kLong));

    const torch::Tensor keep = torch::logical_not(arrive.logical_or(collide)).nonzero().squeeze(1);
    s = ns.index_select(0, keep);
    v = ego.next_velocity.index_select(0, keep);
    g = ego.next_goal.index_select(0, keep);
    row = row.index_select(0, keep);
  }
  ImaginedTransitions out;
  if (action.empty()) return out;
  out.stack = torch::cat(stack);
  out.velocity = torch::cat(velocity);
  out.goal = torch::cat(goal);
  out.action = torch::cat(action);
  out.reward = torch::cat(reward);
  out.next_stack = torch::cat(next_stack);
  out.next_velocity = torch::cat(next_velocity);
  out.next_goal = torch::cat(next_goal);
  out.arrived = torch::cat(arrived);
  out.collided = torch::cat(collided);
  out.terminal = out.arrived.logical_or(out.collided);
  out.start = torch::cat(rows);
  out.step = torch::cat(steps);
  return out;
}

torch::Tensor PredictMapSequence(WorldModelImpl& model, const MapSequence& seq) {
  torch::NoGradGuard no_grad;
  torch::Tensor s = seq.stack;
  torch::Tensor v = seq.velocity;
  torch::Tensor g = seq.goal;
  std::vector<torch::Tensor> predictions;
  for (int64_t t = 0; t < seq.actions.size(1); ++t) {
    const torch::Tensor a = seq.actions.select(1, t).contiguous();
    const EgoBatch ego = model.ego_motion().Compute(v, g, a);
    const WorldModelOutput out = model.Predict({s, v, g, a}, ego);
    predictions.push_back(out.next_map.squeeze(1));
    s = NextStack(s, out.next_map, ego.theta);
    v = ego.next_velocity;
    g = ego.next_goal;
  }
  return torch::stack(predictions, 1);
}

torch::Tensor StepwiseMse(const torch::Tensor& predictions, const torch::Tensor& targets) {
  return (predictions.to(torch::kFloat) - targets.to(torch::kFloat))
      .pow(2)
      .flatten(2)
      .mean(2)
      .mean(0);
}

}  // namespace socnav::modelserver
