#include "modelserver/world_model.h"

#include <stdexcept>
#include <string>

#include "modelserver/lean_map_net.h"
#include "modelserver/reference_map_net.h"

namespace socnav::modelserver {
namespace {

namespace F = torch::nn::functional;

MapNetTask TaskOf(const config::Config& cfg) {
  MapNetTask task;
  task.goal_radius_m = cfg.sim().goal_radius_m();
  const double full_step = cfg.sim().max_v() * cfg.sim().step_s();
  task.reward_scale = full_step > 0 ? full_step : 1.0;
  return task;
}

}  // namespace

WorldModelOptions WorldModelOptions::FromConfig(const config::Config& cfg) {
  WorldModelOptions o;
  o.architecture = cfg.world_model().architecture();
  o.frames = cfg.map().frames();
  o.rows = cfg.map().rows();
  o.cols = cfg.map().cols();
  if (cfg.world_model().encoder_channels_size() > 0) {
    o.encoder_channels.assign(cfg.world_model().encoder_channels().begin(),
                              cfg.world_model().encoder_channels().end());
  }
  o.convlstm_channels = cfg.world_model().convlstm_channels();
  return o;
}

std::shared_ptr<MapNet> MakeMapNet(const WorldModelOptions& options, const MapNetTask& task) {
  switch (options.architecture) {
    case config::LEAN:
      return std::make_shared<LeanMapNet>(options, task);
    case config::SEED:
      return std::make_shared<ReferenceMapNet>(options, task);
  }
  throw std::invalid_argument("WorldModel: unknown architecture " +
                              std::to_string(static_cast<int>(options.architecture)));
}

WorldModelImpl::WorldModelImpl(const WorldModelOptions& options, const config::Config& cfg)
    : options_(options),
      ego_(cfg.sim(), cfg.map()),
      goal_radius_m_(cfg.sim().goal_radius_m()),
      map_loss_weight_(cfg.world_model().map_loss_weight()),
      reward_loss_weight_(cfg.world_model().reward_loss_weight()) {
  if (options.frames < 2) throw std::invalid_argument("WorldModel: needs >= 2 frames");
  net_ = register_module("net", MakeMapNet(options, TaskOf(cfg)));
}

WorldModelOutput WorldModelImpl::forward(const WorldModelInput& in) {
  // The kinematics run element by element on the CPU; their result joins the stack's device.
  const EgoBatch ego =
      ego_.Compute(in.velocity.to(torch::kCPU), in.goal.to(torch::kCPU), in.action.to(torch::kCPU));
  return Predict(in, ego.To(in.stack.device()));
}

WorldModelOutput WorldModelImpl::Predict(const WorldModelInput& in, const EgoBatch& ego) {
  const WorldModelOptions& o = options_;
  if (in.stack.dim() != 4 || in.stack.size(1) != o.frames || in.stack.size(2) != o.rows ||
      in.stack.size(3) != o.cols) {
    throw std::invalid_argument("WorldModel: stack must be [B, " + std::to_string(o.frames) + ", " +
                                std::to_string(o.rows) + ", " + std::to_string(o.cols) + "]");
  }
  return net_->Predict(in.stack.to(torch::kFloat), in, ego);
}

WorldModelLoss WorldModelImpl::Loss(const WorldModelOutput& out, const torch::Tensor& next_map,
                                    const torch::Tensor& reward) const {
  WorldModelLoss loss;
  loss.map = F::smooth_l1_loss(out.next_map.squeeze(1), next_map.to(torch::kFloat));
  loss.reward = F::mse_loss(out.reward, reward.to(torch::kFloat));
  loss.total = map_loss_weight_ * loss.map + reward_loss_weight_ * loss.reward;
  return loss;
}

}  // namespace socnav::modelserver
