#pragma once
// The seam between the world model (ego motion, input checks, loss) and the network that
// predicts the next obstacle map and the reward. Two networks implement it: LeanMapNet (ours)
// and ReferenceMapNet (the seed's Generator); config world_model.architecture picks one.

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "idl/config.pb.h"
#include "modelserver/ego_motion.h"

namespace socnav::modelserver {

struct WorldModelOptions {
  config::WorldModelArchitecture architecture = config::LEAN;
  int64_t frames = 10;
  int64_t rows = 80;
  int64_t cols = 160;
  std::vector<int64_t> encoder_channels = {16, 32, 64};
  int64_t convlstm_channels = 64;
  int64_t embed = 32;          // LEAN: action/velocity/goal embedding width
  int64_t reward_hidden = 64;  // LEAN: reward head hidden width
  double leaky_slope = 0.2;

  // The sizes configured in cfg.map and cfg.world_model.
  static WorldModelOptions FromConfig(const config::Config& cfg);
};

// One batch of model inputs. stack: [B, frames, rows, cols] uint8 or float 0/1, frame
// frames-1 newest; velocity, goal: [B, 2] normalized (sim/state_normalization.h); action:
// [B, 2] in [-1, 1].
struct WorldModelInput {
  torch::Tensor stack;
  torch::Tensor velocity;
  torch::Tensor goal;
  torch::Tensor action;
};

struct WorldModelOutput {
  torch::Tensor next_map;     // [B, 1, rows, cols] occupancy probability, next robot frame
  torch::Tensor current_map;  // [B, 1, rows, cols] the same before the warp (current frame)
  torch::Tensor reward;       // [B]
};

// What the networks need to know about the task besides their sizes.
struct MapNetTask {
  double goal_radius_m = 0.5;
  double reward_scale = 1.0;  // metres of progress at full speed for one step
};

class MapNet : public torch::nn::Module {
 public:
  // Predicts for `in` whose stack has been checked and converted to float 0/1 (`stack`), with
  // `ego` = EgoMotion::Compute of the same batch.
  virtual WorldModelOutput Predict(const torch::Tensor& stack, const WorldModelInput& in,
                                   const EgoBatch& ego) = 0;
  // Forward multiply-adds ×2 per sample (analytic count of the conv/FC layers).
  virtual double FlopsPerSample() const = 0;
  // Samples per gradient-free forward pass that run fastest (Ensemble::Predict splits larger
  // batches into chunks of this size; the results do not depend on it).
  virtual int64_t PredictChunk() const = 0;
};

// The network of options.architecture; throws std::invalid_argument for sizes it cannot take.
std::shared_ptr<MapNet> MakeMapNet(const WorldModelOptions& options, const MapNetTask& task);

// 2·in·out·k²·pixels: the multiply-adds of one conv layer counted as two FLOPs.
inline double ConvFlops(int64_t in, int64_t out, int64_t k, int64_t pixels) {
  return 2.0 * static_cast<double>(in * out * k * k * pixels);
}

}  // namespace socnav::modelserver
