#pragma once
// The paper's world transition model: from a stack of ego-motion-disentangled obstacle maps,
// the normalized velocity and goal and an action, it predicts the next obstacle map (in the
// next robot frame) and the reward. The robot's own motion is computed (ego_motion.h), not
// learned; the network that predicts the map and the reward is world_model.architecture's
// (lean_map_net.h: ours, the default; reference_map_net.h: the seed's).

#include <torch/torch.h>

#include <memory>

#include "idl/config.pb.h"
#include "modelserver/ego_motion.h"
#include "modelserver/map_net.h"

namespace socnav::modelserver {

struct WorldModelLoss {
  torch::Tensor total;   // map_loss_weight·map + reward_loss_weight·reward
  torch::Tensor map;     // SmoothL1 between next_map and the target map
  torch::Tensor reward;  // MSE of the reward
};

class WorldModelImpl : public torch::nn::Module {
 public:
  // Throws std::invalid_argument for sizes the chosen network cannot take.
  WorldModelImpl(const WorldModelOptions& options, const config::Config& cfg);

  // Predicts with the ego motion computed here from the input (on the CPU, then moved to the
  // device of in.stack, where the model and the rest of `in` must be).
  WorldModelOutput forward(const WorldModelInput& in);
  // Predicts with `ego` = ego_motion().Compute(in.velocity, in.goal, in.action) given, on the
  // device of the model and `in`.
  WorldModelOutput Predict(const WorldModelInput& in, const EgoBatch& ego);

  // The weighted training loss against next maps [B, rows, cols] (0/1, next frame) and
  // rewards [B].
  WorldModelLoss Loss(const WorldModelOutput& out, const torch::Tensor& next_map,
                      const torch::Tensor& reward) const;

  // Forward multiply-adds ×2 per sample (analytic count of the conv/FC layers).
  double FlopsPerSample() const { return net_->FlopsPerSample(); }
  // Samples per gradient-free forward pass that run fastest (MapNet::PredictChunk).
  int64_t PredictChunk() const { return net_->PredictChunk(); }

  const WorldModelOptions& options() const { return options_; }
  const EgoMotion& ego_motion() const { return ego_; }
  double goal_radius_m() const { return goal_radius_m_; }

 private:
  WorldModelOptions options_;
  EgoMotion ego_;
  double goal_radius_m_;
  double map_loss_weight_;
  double reward_loss_weight_;
  std::shared_ptr<MapNet> net_;
};
TORCH_MODULE(WorldModel);

}  // namespace socnav::modelserver
