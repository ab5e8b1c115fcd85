#pragma once
// How one TD3 batch splits between the replay's "env" (real) and "model" (imagined) tables.

#include <cstdint>

namespace socnav::learner {

// How many items of one batch come from each table.
struct MixCounts {
  uint32_t real = 0;
  uint32_t imagined = 0;
};

// round(real_ratio * batch_size) real (real_ratio clamped to [0, 1]) and the rest imagined; all
// real when !model_ready.
MixCounts SplitBatch(double real_ratio, uint32_t batch_size, bool model_ready);

}  // namespace socnav::learner
