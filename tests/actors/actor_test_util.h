#pragma once
// Shared fixtures of the actor tests: a small config and a sink that keeps what it is given.

#include <string>
#include <vector>

#include "actors/actor_loop.h"
#include "common/config_loader.h"
#include "common/step_record.h"

namespace socnav::actors::testing {

// The smoke preset with small maps and a small network, no exploration noise, no warm-up.
inline config::Config SmallConfig() {
  config::Config cfg =
      common::LoadConfig(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/smoke.textproto");
  cfg.mutable_map()->set_rows(32);
  cfg.mutable_map()->set_cols(64);
  cfg.mutable_map()->set_frames(4);
  cfg.mutable_policy()->set_trunk_hidden(32);
  cfg.mutable_policy()->set_head_hidden(16);
  cfg.mutable_td3()->set_exploration_noise_start(0.0);
  cfg.mutable_td3()->set_exploration_noise_end(0.0);
  cfg.mutable_mbpo()->set_warmup_steps(0);
  return cfg;
}

class CollectingSink : public ActorSink {
 public:
  void OnBatch(std::vector<common::StepRecord> records) override {
    batches.push_back(std::move(records));
  }
  void OnEpisode(const EpisodeReport& report) override { episodes.push_back(report); }

  // Every record of every batch, in order.
  std::vector<common::StepRecord> Records() const {
    std::vector<common::StepRecord> out;
    for (const auto& b : batches) out.insert(out.end(), b.begin(), b.end());
    return out;
  }

  std::vector<std::vector<common::StepRecord>> batches;
  std::vector<EpisodeReport> episodes;
};

}  // namespace socnav::actors::testing
