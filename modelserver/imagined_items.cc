#include "modelserver/imagined_items.h"

#include <algorithm>
#include <array>

namespace socnav::modelserver {
namespace {

std::array<float, 2> Pair(const torch::Tensor& t, int64_t i) {
  const float* p = t.data_ptr<float>() + 2 * i;
  return {p[0], p[1]};
}

}  // namespace

replay::StackShape StackShapeOf(const config::Config& cfg) {
  return {cfg.map().frames(), cfg.map().rows(), cfg.map().cols()};
}

std::vector<replay::ImaginedItem> ToImaginedItems(const ImaginedTransitions& t,
                                                  const replay::StackShape& shape,
                                                  uint64_t model_version, uint64_t policy_version) {
  const int64_t n = t.size();
  std::vector<replay::ImaginedItem> items;
  if (n == 0) return items;
  const torch::Tensor stack = t.stack.to(torch::kUInt8).contiguous().reshape({n, -1});
  const torch::Tensor next_stack = t.next_stack.to(torch::kUInt8).contiguous().reshape({n, -1});
  const auto f32 = [](const torch::Tensor& x) { return x.to(torch::kFloat).contiguous(); };
  const torch::Tensor velocity = f32(t.velocity), goal = f32(t.goal), action = f32(t.action);
  const torch::Tensor reward = f32(t.reward), next_velocity = f32(t.next_velocity);
  const torch::Tensor next_goal = f32(t.next_goal);
  const torch::Tensor terminal = t.terminal.to(torch::kBool).contiguous();
  const int64_t voxels = stack.size(1);
  items.reserve(n);
  replay::ImaginedTransitionData data;
  for (int64_t i = 0; i < n; ++i) {
    const uint8_t* s = stack.data_ptr<uint8_t>() + i * voxels;
    const uint8_t* ns = next_stack.data_ptr<uint8_t>() + i * voxels;
    data.stack.assign(s, s + voxels);
    data.next_stack.assign(ns, ns + voxels);
    data.velocity = Pair(velocity, i);
    data.goal = Pair(goal, i);
    data.action = Pair(action, i);
    data.reward = reward.data_ptr<float>()[i];
    data.next_velocity = Pair(next_velocity, i);
    data.next_goal = Pair(next_goal, i);
    data.terminal = terminal.data_ptr<bool>()[i];
    items.push_back({replay::EncodeImagined(shape, data), model_version, policy_version});
  }
  return items;
}

}  // namespace socnav::modelserver
