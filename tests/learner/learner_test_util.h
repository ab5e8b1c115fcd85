#pragma once
// A tiny config (small map, small networks, short episodes) and hand-made replay items for the
// learner's tests.

#include <cstdint>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "replay/imagined_codec.h"
#include "replay/sample.h"

namespace socnav::learner::testing {

// 4 x 16 x 32 maps at 0.25 m/px, 30 beams, 2 conv blocks, 8-wide heads, 1.5 s episodes.
inline config::Config TinyConfig() {
  config::Config cfg;
  cfg.mutable_map()->set_frames(4);
  cfg.mutable_map()->set_rows(16);
  cfg.mutable_map()->set_cols(32);
  cfg.mutable_map()->set_resolution_m(0.25);
  cfg.mutable_map()->set_dilation_px(1);
  cfg.mutable_laser()->set_beams(30);
  cfg.mutable_policy()->add_conv_channels(2);
  cfg.mutable_policy()->add_conv_channels(4);
  cfg.mutable_policy()->set_trunk_hidden(16);
  cfg.mutable_policy()->set_embed(8);
  cfg.mutable_policy()->set_head_hidden(8);
  cfg.mutable_sim()->set_arena_width_m(6);
  cfg.mutable_sim()->set_arena_height_m(6);
  cfg.mutable_sim()->set_num_obstacles(2);
  cfg.mutable_sim()->set_time_limit_s(1.5);
  cfg.mutable_td3()->set_batch_size(4);
  return cfg;
}

// Transition k of an episode whose scans see one return straight ahead at 1 + 0.25 k m while
// the agent drives forward 0.1 m per step; velocity (0.5, -0.3), goal 3 m ahead, 1 m left.
inline replay::TransitionSample MakeSample(const config::Config& cfg, uint32_t k, bool terminal,
                                           bool truncated) {
  replay::TransitionSample s;
  s.key = 100 + k;
  s.step = k;
  const uint32_t first = k > cfg.map().frames() ? k - cfg.map().frames() : 0;
  const uint32_t beams = cfg.laser().beams();
  for (uint32_t j = first; j <= k; ++j) {
    replay::SampleFrame f;
    f.scan_mm.assign(beams, 0);
    f.scan_mm[beams / 2] = static_cast<uint16_t>(1000 + 250 * j);
    f.pose = {0.1f * static_cast<float>(j), 0.0f, 0.0f};
    s.frames.push_back(f);
  }
  s.obs_velocity = {0.5f, -0.3f};
  s.obs_goal = {3.0f, 1.0f};
  s.next_velocity = {0.55f, -0.2f};
  s.next_goal = {2.9f, 1.0f};
  s.action = {0.25f, -0.75f};
  s.reward = 1.5f + static_cast<float>(k);
  s.terminal = terminal;
  s.truncated = truncated;
  return s;
}

// An imagined item with every `stride`-th voxel set and distinct numbers.
inline replay::ImaginedTransitionData MakeImagined(const config::Config& cfg, std::size_t stride,
                                                   bool terminal) {
  const std::size_t voxels = std::size_t{cfg.map().frames()} * cfg.map().rows() * cfg.map().cols();
  replay::ImaginedTransitionData m;
  m.stack.assign(voxels, 0);
  m.next_stack.assign(voxels, 0);
  for (std::size_t i = 0; i < voxels; i += stride) m.stack[i] = 1;
  for (std::size_t i = 1; i < voxels; i += stride) m.next_stack[i] = 1;
  m.velocity = {0.1f, 0.2f};
  m.goal = {0.3f, 0.4f};
  m.action = {-0.5f, 0.6f};
  m.reward = -2.0f;
  m.next_velocity = {0.7f, 0.8f};
  m.next_goal = {0.9f, 0.95f};
  m.terminal = terminal;
  return m;
}

}  // namespace socnav::learner::testing
