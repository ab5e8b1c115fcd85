#pragma once
// The cluster config of multi-process tests: deploy/configs/smoke.textproto (the world) plus
// network, model and schedule sizes small enough that every process of Algorithm 1 runs in seconds
// on two cores under AddressSanitizer.

#include <fstream>
#include <sstream>
#include <string>

namespace socnav::test_support {

// The smoke preset's text followed by the cluster's small settings.
inline std::string SmokeClusterConfigText(const std::string& source_dir) {
  std::ifstream in(source_dir + "/deploy/configs/smoke.textproto");
  std::stringstream text;
  text << in.rdbuf();
  text << R"(
map { rows: 20 cols: 40 resolution_m: 0.2 frames: 4 dilation_px: 1 }
policy { conv_channels: [4, 8] trunk_hidden: 32 embed: 8 head_hidden: 16 }
td3 { batch_size: 8 exploration_decay_steps: 1000 }
world_model { ensemble_size: 2 elites: 1 convlstm_channels: 4 encoder_channels: [4, 8]
              batch_size: 4 }
mbpo { warmup_steps: 40 model_train_every: 60 rollout_length_min: 1 rollout_length_max: 2
       rollout_schedule_end: 400 rollout_batch: 8 }
replay { min_size_to_sample: 16 model_min_size_to_sample: 1 fsync: false segment_bytes: 65536 }
learner { publish_every: 4 checkpoint_every: 20 eval_every: 0 eval_rounds: 1 }
modelserver { dataset_size: 32 train_max_epochs: 1 train_max_steps: 4 items_per_sample: 8
              figure_every: 1 }
robot { rate_hz: 10 }
dds { receive_buffer_mb: 2 }
)";
  return text.str();
}

}  // namespace socnav::test_support
