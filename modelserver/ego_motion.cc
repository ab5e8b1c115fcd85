#include "modelserver/ego_motion.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "sim/geometry.h"
#include "sim/state_normalization.h"

namespace socnav::modelserver {
namespace {

// Throws unless `t` is a float [B, 2] tensor with B == batch.
void CheckPairs(const char* name, const torch::Tensor& t, int64_t batch) {
  if (t.dim() != 2 || t.size(0) != batch || t.size(1) != 2 || t.scalar_type() != torch::kFloat) {
    throw std::invalid_argument(std::string("EgoMotion: ") + name +
                                " must be a float [B, 2] tensor with the action's batch size");
  }
}

}  // namespace

EgoBatch EgoBatch::To(const torch::Device& device) const {
  return {theta.to(device),     delta.to(device),         next_velocity.to(device),
          next_goal.to(device), goal_distance.to(device), progress.to(device)};
}

EgoMotion::EgoMotion(const config::SimConfig& sim, const config::MapConfig& map)
    : limits_(sim::LimitsFromConfig(sim)),
      step_s_(sim.step_s()),
      half_height_m_(0.5 * map.rows() * map.resolution_m()),
      half_width_m_(0.5 * map.cols() * map.resolution_m()) {}

EgoBatch EgoMotion::Compute(const torch::Tensor& velocity, const torch::Tensor& goal,
                            const torch::Tensor& action) const {
  const int64_t batch = action.size(0);
  CheckPairs("action", action, batch);
  CheckPairs("velocity", velocity, batch);
  CheckPairs("goal", goal, batch);
  const torch::Tensor vel_c = velocity.contiguous();
  const torch::Tensor goal_c = goal.contiguous();
  const torch::Tensor act_c = action.contiguous();
  const auto vel_a = vel_c.accessor<float, 2>();
  const auto goal_a = goal_c.accessor<float, 2>();
  const auto act_a = act_c.accessor<float, 2>();

  EgoBatch out;
  out.theta = torch::empty({batch, 2, 3});
  out.delta = torch::empty({batch, 3});
  out.next_velocity = torch::empty({batch, 2});
  out.next_goal = torch::empty({batch, 2});
  out.goal_distance = torch::empty({batch});
  out.progress = torch::empty({batch});
  auto theta = out.theta.accessor<float, 3>();
  auto delta_a = out.delta.accessor<float, 2>();
  auto next_vel = out.next_velocity.accessor<float, 2>();
  auto next_goal = out.next_goal.accessor<float, 2>();
  auto distance = out.goal_distance.accessor<float, 1>();
  auto progress = out.progress.accessor<float, 1>();
  const double hw = half_height_m_ / half_width_m_;
  for (int64_t i = 0; i < batch; ++i) {
    const sim::Velocity current = sim::DenormalizeVelocity({vel_a[i][0], vel_a[i][1]}, limits_);
    const sim::Velocity command = sim::ActionToCommand(act_a[i][0], act_a[i][1], limits_);
    const sim::Velocity vel = sim::ApplyLimits(current, command, limits_);
    const sim::Pose2 delta = sim::IntegrateUnicycle({}, vel, step_s_);
    delta_a[i][0] = static_cast<float>(delta.x);
    delta_a[i][1] = static_cast<float>(delta.y);
    delta_a[i][2] = static_cast<float>(delta.yaw);
    const double c = std::cos(delta.yaw);
    const double s = std::sin(delta.yaw);
    theta[i][0][0] = static_cast<float>(c);
    theta[i][0][1] = static_cast<float>(s * hw);
    theta[i][0][2] = static_cast<float>(-s * hw - delta.y / half_width_m_);
    theta[i][1][0] = static_cast<float>(-s / hw);
    theta[i][1][1] = static_cast<float>(c);
    theta[i][1][2] = static_cast<float>(1.0 - c - delta.x / half_height_m_);

    const std::array<float, 2> v_norm = sim::NormalizeVelocity(vel, limits_);
    next_vel[i][0] = v_norm[0];
    next_vel[i][1] = v_norm[1];
    const sim::Vec2 g = sim::DenormalizeGoal({goal_a[i][0], goal_a[i][1]});
    const sim::Vec2 g_next = sim::ToLocal(delta, g);
    const std::array<float, 2> g_norm = sim::NormalizeGoal(g_next);
    next_goal[i][0] = g_norm[0];
    next_goal[i][1] = g_norm[1];
    const double d_next = std::hypot(g_next.x, g_next.y);
    distance[i] = static_cast<float>(d_next);
    progress[i] = static_cast<float>(std::hypot(g.x, g.y) - d_next);
  }
  return out;
}

torch::Tensor EgoMotion::Warp(const torch::Tensor& maps, const torch::Tensor& theta, bool nearest) {
  namespace F = torch::nn::functional;
  const torch::Tensor grid =
      F::affine_grid(theta, {maps.size(0), maps.size(1), maps.size(2), maps.size(3)},
                     /*align_corners=*/false);
  F::GridSampleFuncOptions options;
  options.padding_mode(torch::kZeros).align_corners(false);
  if (nearest) {
    options.mode(torch::kNearest);
  } else {
    options.mode(torch::kBilinear);
  }
  return F::grid_sample(maps, grid, options);
}

torch::Tensor EgoMotion::KinematicCopy(const torch::Tensor& newest_map,
                                       const torch::Tensor& velocity, const torch::Tensor& goal,
                                       const torch::Tensor& actions) const {
  if (newest_map.dim() != 3 || actions.dim() != 3 || actions.size(0) != newest_map.size(0) ||
      actions.size(2) != 2) {
    throw std::invalid_argument(
        "EgoMotion::KinematicCopy: needs maps [B, rows, cols] and actions [B, k, 2] of one batch");
  }
  const int64_t batch = newest_map.size(0);
  const torch::Tensor maps = newest_map.to(torch::kFloat).unsqueeze(1);
  const torch::Tensor affine_row =
      torch::tensor({0.0f, 0.0f, 1.0f}).view({1, 1, 3}).expand({batch, 1, 3});
  torch::Tensor composed = torch::eye(3).expand({batch, 3, 3});
  torch::Tensor v = velocity.to(torch::kFloat);
  torch::Tensor g = goal.to(torch::kFloat);
  std::vector<torch::Tensor> copies;
  for (int64_t t = 0; t < actions.size(1); ++t) {
    const EgoBatch ego = Compute(v, g, actions.select(1, t).to(torch::kFloat).contiguous());
    composed = composed.bmm(torch::cat({ego.theta, affine_row}, 1));
    copies.push_back(Warp(maps, composed.narrow(1, 0, 2), /*nearest=*/true).squeeze(1).ge(0.5));
    v = ego.next_velocity;
    g = ego.next_goal;
  }
  return torch::stack(copies, 1).to(torch::kUInt8);
}

}  // namespace socnav::modelserver
