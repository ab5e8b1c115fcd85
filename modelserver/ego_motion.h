#pragma once
// The robot's own motion over one step, computed (not learned) from the action by the sim's
// unicycle kinematics, and the affine warp that moves obstacle maps into the next robot frame.
//
// Warp conventions (they follow sim/encoders.h): pixel (r, c) of a rows x cols map at res m/px
// has its centre at x = (rows - r - 0.5)·res ahead and y = (cols/2 - c - 0.5)·res to the left
// of the robot, so in grid_sample's normalized coordinates (align_corners = false; gx along
// columns, gy along rows, both in [-1, 1]):
//   gx = -y / (cols·res/2),   gy = 1 - x / (rows·res/2).
// With the next robot pose (dx, dy, dθ) in the current frame, an output pixel at p' in the next
// frame samples the current map at p = R(dθ)·p' + (dx, dy). Moving forward therefore moves
// obstacles down (towards row rows-1) by dx/res rows; turning left (dθ > 0) rotates them
// clockwise on the image (to larger columns) about the robot position (bottom-edge middle).
// Space that enters the view is free (zero padding).

#include <torch/torch.h>

#include <cstdint>

#include "idl/config.pb.h"
#include "sim/kinematics.h"

namespace socnav::modelserver {

// What the kinematics say about one batch of steps, all [B, ...] float tensors (on the CPU as
// EgoMotion::Compute makes them).
struct EgoBatch {
  torch::Tensor theta;          // [B, 2, 3] affine_grid matrices, next frame → current frame
  torch::Tensor delta;          // [B, 3] next robot pose (x, y, yaw) in the current frame
  torch::Tensor next_velocity;  // [B, 2] normalized velocity after the velocity limits
  torch::Tensor next_goal;      // [B, 2] normalized goal in the next robot frame
  torch::Tensor goal_distance;  // [B] metres to the goal after the move
  torch::Tensor progress;       // [B] metres the goal came closer (R_g's term before w1)

  // Every tensor moved to `device` (the same tensors when they are there already).
  EgoBatch To(const torch::Device& device) const;
};

class EgoMotion {
 public:
  EgoMotion(const config::SimConfig& sim, const config::MapConfig& map);

  // Motion of each sample for normalized velocity [B,2], normalized goal [B,2] and action
  // [B,2] in [-1, 1], exactly as sim::CrowdWorld::Step moves an unobstructed agent.
  EgoBatch Compute(const torch::Tensor& velocity, const torch::Tensor& goal,
                   const torch::Tensor& action) const;

  // Moves maps [B, C, rows, cols] (float) from the current into the next robot frame by
  // theta from Compute: bilinear (differentiable) or nearest (keeps binary maps binary).
  static torch::Tensor Warp(const torch::Tensor& maps, const torch::Tensor& theta, bool nearest);

  // The kinematic copy, the baseline a learned map must beat: newest maps [B, rows, cols] moved
  // into the robot frame after each of the k actions [B, k, 2] from velocity and goal [B, 2] (one
  // nearest warp by the composed motions, so static obstacles land exactly where they are and
  // moving ones stay frozen): uint8 0/1 maps [B, k, rows, cols]. Throws std::invalid_argument on
  // other shapes.
  torch::Tensor KinematicCopy(const torch::Tensor& newest_map, const torch::Tensor& velocity,
                              const torch::Tensor& goal, const torch::Tensor& actions) const;

  double step_s() const { return step_s_; }

 private:
  sim::VelocityLimits limits_;
  double step_s_;
  double half_height_m_;  // rows·res / 2
  double half_width_m_;   // cols·res / 2
};

}  // namespace socnav::modelserver
